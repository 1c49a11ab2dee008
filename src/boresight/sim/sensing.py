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
                 occlusions: tuple[Occlusion, ...], rng: np.random.Generator) -> None:
        self.detection = detection
        self.estimator = estimator
        self.period = period
        self.occlusions = occlusions
        self.rng = rng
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
        acc = -1 if e.accepted is None else int(bool(e.accepted))
        self._rows.append((t, np.array(e.mean), np.array(e.cov), truth_x,
                           DETECTION_KINDS.index(kind), acc, e.nis))
        return e

    def log(self) -> FrameLog:
        if not self._rows:
            z = np.zeros((0,))
            return FrameLog(z, np.zeros((0, 4)), np.zeros((0, 4, 4)), np.zeros((0, 4)),
                            z.astype(int), z.astype(int), z)
        t, mean, cov, truth, kind, acc, nis = zip(*self._rows, strict=True)
        return FrameLog(np.array(t), np.array(mean), np.array(cov), np.array(truth),
                        np.array(kind), np.array(acc), np.array(nis, dtype=float))
