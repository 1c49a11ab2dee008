"""The on-board wind estimate: what an autopilot does with GNSS and air data -- the wind is the
ground velocity minus the air velocity, measured noisily every step and low-pass filtered
(first order), so the planner's air-relative model gets the steady wind and not the gusts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from boresight.frames import R_bv

__all__ = ["WindEstimator"]


@dataclass
class WindEstimator:
    """``w_hat += (dt / tau) (v_g,ned - R_bv v_air,meas - w_hat)``; the air velocity is
    measured with ``sigma_mps`` white noise per body axis (air-data sensors), the ground
    velocity exactly (GNSS is far better than the air data at these speeds)."""

    tau_s: float = 5.0
    sigma_mps: float = 0.5
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    estimate: np.ndarray = field(default_factory=lambda: np.zeros(3))
    #: the body air velocity measured in the last step (None before the first)
    air_velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not (self.tau_s > 0 and self.sigma_mps >= 0):
            raise ValueError("need tau_s > 0 and sigma_mps >= 0")
        self._started = False

    def reset(self, rng: np.random.Generator) -> None:
        self.rng, self.estimate, self._started = rng, np.zeros(3), False
        self.air_velocity = None

    def update(self, x_ground: np.ndarray, x_air: np.ndarray, dt: float) -> np.ndarray:
        """One step: ``x_ground`` the true state (inertial body velocity), ``x_air`` the same
        with the air-relative body velocity. Returns the estimate [m/s, NED]."""
        R = R_bv(x_ground[6], x_ground[7], x_ground[8])
        v_air = x_air[3:6] + self.sigma_mps * self.rng.standard_normal(3)
        self.air_velocity = v_air
        meas = R @ (x_ground[3:6] - v_air)
        if not self._started:
            self.estimate, self._started = meas, True
        else:
            self.estimate = self.estimate + min(dt / self.tau_s, 1.0) * (meas - self.estimate)
        self.estimate[2] = 0.0          # the planner's wind is horizontal (steady)
        return self.estimate.copy()
