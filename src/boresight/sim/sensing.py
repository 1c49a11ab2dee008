"""Sensing in the closed loop: camera frames -> detections -> target estimator (paper §VI).

Every camera frame the detector looks at the true target from the true pose (no detection out
of view, under cover, or on a miss; sometimes clutter), and the estimator predicts to the frame
time and updates with whatever was reported. The planner is given the estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from boresight.estimation import Estimate, Estimator, TruthEstimator
from boresight.estimation.models import DetectionModel
from boresight.target import TargetState

__all__ = ["Occlusion", "Sensing", "FrameLog", "DETECTION_KINDS"]

DETECTION_KINDS = ("not_in_view", "target", "missed", "clutter", "occluded")


@dataclass(frozen=True)
class Occlusion:
    """Ground cover (a disc): a target inside it cannot be detected although in view."""

    north: float
    east: float
    radius: float

    def covers(self, north: float, east: float) -> bool:
        return math.hypot(north - self.north, east - self.east) <= self.radius


@dataclass
class FrameLog:
    """Per-frame records, as arrays after :meth:`Sensing.log`."""

    t: np.ndarray        # (F,)
    mean: np.ndarray     # (F, 4)
    cov: np.ndarray      # (F, 4, 4)
    truth: np.ndarray    # (F, 4)  pn, pe, v, psi
    kind: np.ndarray     # (F,) index into DETECTION_KINDS
    accepted: np.ndarray  # (F,) 1 used, 0 gated/invalid, -1 no measurement
    nis: np.ndarray      # (F,)


@dataclass(frozen=True)
class Reinit:
    """Track re-initialisation: after the filter has gated out ``count`` consecutive detections
    that agree with one another (their ground back-projections lie within ``spread_m`` plus
    ``max_speed_mps`` per second apart, within ``window_s``), the filter is lost, not the
    detections: restart it at the newest back-projection, with the velocity the detections
    imply. Clutter (random pixels) does not agree with itself and never triggers it."""

    count: int = 4
    window_s: float = 1.5
    spread_m: float = 8.0
    max_speed_mps: float = 30.0
    sigma_pos_m: float = 8.0
    sigma_speed_mps: float = 4.0
    sigma_heading_rad: float = math.radians(45.0)


class Sensing:
    """Detector + estimator driven frame by frame.

    Parameters
    ----------
    detection : the detector (camera, pixel noise, misses, clutter, pose noise).
    estimator : the filter, already initialised; a :class:`TruthEstimator` reports the truth.
    period : camera frame period [s].
    occlusions : ground cover.
    rng : the run's generator (detection noise).
    """

    def __init__(self, detection: DetectionModel, estimator: Estimator, period: float,
                 occlusions: tuple[Occlusion, ...], rng: np.random.Generator,
                 reinit: Reinit | None = Reinit()) -> None:
        self.detection = detection
        self.estimator = estimator
        self.period = period
        self.occlusions = occlusions
        self.rng = rng
        self.reinit = reinit
        self.reinit_times: list[float] = []
        self._rejected: list[tuple[float, np.ndarray]] = []
        self._rows: list[tuple] = []

    @property
    def is_truth(self) -> bool:
        return isinstance(self.estimator, TruthEstimator)

    def frame(self, t: float, x: np.ndarray, target: TargetState) -> Estimate:
        """Process one camera frame at time ``t`` and return the updated estimate."""
        est = self.estimator
        truth_x = target.x
        if self.is_truth:
            est.set_truth(truth_x, t)
        det = self.detection.detect(x[0:3], x[6:9], target.p_ned, self.rng)
        kind, z = det.kind, det.z
        if kind in ("target", "clutter") and any(o.covers(target.north, target.east)
                                                 for o in self.occlusions):
            kind, z = "occluded", None
        e = est.estimate
        if t > e.t:
            est.predict(t - e.t)
        e = est.update(z, det.pose) if not self.is_truth else est.estimate
        if z is not None and e.accepted is False and self.reinit is not None:
            e = self._maybe_reinit(t, z, det.pose, e)
        elif e.accepted:
            self._rejected.clear()
        acc = -1 if e.accepted is None else int(bool(e.accepted))
        self._rows.append((t, np.array(e.mean), np.array(e.cov), truth_x,
                           DETECTION_KINDS.index(kind), acc, e.nis))
        return e

    def _maybe_reinit(self, t: float, z: np.ndarray, pose, e: Estimate) -> Estimate:
        r = self.reinit
        bp = self.estimator.measurement.back_project(z, pose)
        if bp is None:
            return e
        self._rejected = [(tr, p) for tr, p in self._rejected if t - tr <= r.window_s]
        self._rejected.append((t, np.asarray(bp, dtype=float)))
        if len(self._rejected) < r.count:
            return e
        pts = self._rejected[-r.count:]
        for (ta, pa), (tb, pb) in zip(pts[:-1], pts[1:], strict=True):
            if np.hypot(*(pb - pa)) > r.spread_m + r.max_speed_mps * (tb - ta):
                return e
        (t0, p0), (t1, p1) = pts[0], pts[-1]
        v = (p1 - p0) / max(t1 - t0, 1e-6)
        speed = float(np.hypot(*v))
        heading = float(np.arctan2(v[1], v[0])) if speed > 0.5 else float(e.mean[3])
        cov = np.diag([r.sigma_pos_m**2, r.sigma_pos_m**2, r.sigma_speed_mps**2,
                       r.sigma_heading_rad**2])
        self._rejected.clear()
        self.reinit_times.append(t)
        est = self.estimator.reset(np.array([p1[0], p1[1], speed, heading]), cov, t)
        return Estimate(est.t, est.mean, est.cov, math.nan, True)

    def log(self) -> FrameLog:
        if not self._rows:
            z = np.zeros((0,))
            return FrameLog(z, np.zeros((0, 4)), np.zeros((0, 4, 4)), np.zeros((0, 4)),
                            z.astype(int), z.astype(int), z)
        t, mean, cov, truth, kind, acc, nis = zip(*self._rows, strict=True)
        return FrameLog(np.array(t), np.array(mean), np.array(cov), np.array(truth),
                        np.array(kind), np.array(acc), np.array(nis, dtype=float))
