"""The on-board tracker: a filter fed frame by frame with the detector's reports, and track
re-initialisation when the filter, not the detections, is lost (Sun & Pack §VI).

It sees only what the aircraft sees: the reported pixel (or nothing) and the reported pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from boresight.estimation.base import Estimate, KalmanEstimator, Pose

__all__ = ["Reinit", "Tracker"]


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


class Tracker:
    """A Kalman filter driven by camera frames, with re-initialisation.

    Parameters
    ----------
    filter : the EKF or UKF (any :class:`~boresight.estimation.base.KalmanEstimator`).
    mean0, cov0 : the cue the track starts from at t = 0 (:meth:`reset` returns to it).
    kind : the filter's name for the run record (``"ekf"``, ``"ukf"``).
    reinit : re-initialisation rule, or None to never restart.
    """

    def __init__(self, filter: KalmanEstimator, mean0: ArrayLike, cov0: ArrayLike, kind: str,
                 reinit: Reinit | None = Reinit()) -> None:
        self.filter = filter
        self.kind = kind
        self.reinit = reinit
        self._mean0 = np.array(mean0, dtype=float)
        self._cov0 = np.array(cov0, dtype=float)
        self.reset()

    @property
    def estimate(self) -> Estimate:
        return self.filter.estimate

    @property
    def plane_down(self) -> float:
        """Down coordinate of the plane the filter assumes the target on."""
        return float(self.filter.measurement.down)

    def reset(self) -> Estimate:
        """Back to the starting cue: a tracker can fly the same run again."""
        self.reinit_times: list[float] = []
        self._rejected: list[tuple[float, NDArray[np.float64]]] = []
        return self.filter.reset(self._mean0, self._cov0, 0.0)

    def step(self, t: float, z: NDArray[np.float64] | None, pose: Pose) -> Estimate:
        """Predict to the frame time ``t`` and update with the report ``z`` (or nothing)."""
        f = self.filter
        if t > f.estimate.t:
            f.predict(t - f.estimate.t)
        e = f.update(z, pose)
        if z is not None and e.accepted is False and self.reinit is not None:
            e = self._maybe_reinit(t, z, pose, e)
        elif e.accepted:
            self._rejected.clear()
        return e

    def _maybe_reinit(self, t: float, z: NDArray[np.float64], pose: Pose,
                      e: Estimate) -> Estimate:
        r = self.reinit
        assert r is not None
        bp = self.filter.measurement.back_project(z, pose)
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
        est = self.filter.reset(np.array([p1[0], p1[1], speed, heading]), cov, t, t_measured=t,
                                keep_pose_bias=True)
        return replace(est, nis=math.nan, accepted=True, t_measured=t)   # keeps its predictor
