"""Unscented (sigma-point) Kalman filter (Sun & Pack §VI).

The paper estimates the target with a Sigma Point Kalman filter while it is seen and, once it
is lost, lets the planner use the sigma points of the growing prediction to steer towards
where the target probably is. :class:`UKF` is the filter; the prediction over a planning
horizon is its estimates' :meth:`~boresight.estimation.base.Estimate.forecast`
(:mod:`boresight.estimation.forecast`; :func:`sigma_point_forecast` forecasts any estimate
with a given process model).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from numpy.typing import ArrayLike

from boresight.estimation.base import (
    STATE_DIM,
    FloatArray,
    KalmanEstimator,
    Pose,
    _Innovation,
)
from boresight.estimation.forecast import Forecast, UnscentedForecaster, sigma_point_forecast
from boresight.estimation.models import PixelMeasurementModel, ProcessModel
from boresight.estimation.sigma_points import (
    MerweSigmaPoints,
    cap_heading_spread,
    unscented_transform,
)

__all__ = ["MerweSigmaPoints", "UKF", "SigmaPointForecast", "sigma_point_forecast"]

#: the forecast of :func:`sigma_point_forecast` (the planner's name for it)
SigmaPointForecast = Forecast


class UKF(KalmanEstimator):
    """Unscented Kalman filter (the paper's Sigma Point Kalman filter, §VI).

    Parameters
    ----------
    process : ProcessModel
        Target motion and process noise; ``Q`` is evaluated at the mean before each step.
    measurement : PixelMeasurementModel
        Pixel measurement model.
    points : MerweSigmaPoints, optional
        Sigma-point settings (default ``alpha=1, beta=2, kappa=0``).
    gate_probability, mean, cov, t :
        See :class:`~boresight.estimation.base.KalmanEstimator`.

    Notes
    -----
    Heading handling: state residuals wrap ``psi``; the sigma-point mean of ``psi`` is the
    circular weighted mean; the corrected heading is wrapped to ``(-pi, pi]``. The update
    redraws sigma points from the predicted ``(x, P)``, as FilterPy does.
    """

    def __init__(self, process: ProcessModel, measurement: PixelMeasurementModel, *,
                 points: MerweSigmaPoints | None = None,
                 gate_probability: float | None = 0.997, mean: ArrayLike | None = None,
                 cov: ArrayLike | None = None, t: float = 0.0) -> None:
        self.points = MerweSigmaPoints() if points is None else points
        if self.points.n != STATE_DIM:
            raise ValueError(f"sigma points must be for n = {STATE_DIM}")
        super().__init__(process, measurement, gate_probability=gate_probability, mean=mean,
                         cov=cov, t=t)
        # the same settings over the full state (the target's and any pose-bias states)
        self.points_full = dataclasses.replace(self.points, n=self.n)
        self.Wm, self.Wc = self.points_full.weights()

    @property
    def predictor(self) -> UnscentedForecaster:
        """The unscented transform of this filter's process model, with its sigma points."""
        return UnscentedForecaster(self.process, self.points, self.heading_sd_max)

    @functools.cached_property
    def heading_sd_max(self) -> float:
        """The widest heading spread [rad] the state's sigma points represent, ``pi /
        sqrt(n + lambda)`` over the full state: the filter holds it there
        (:func:`~boresight.estimation.sigma_points.cap_heading_spread`)."""
        # the full state's points, built here: the base class's set-up asks for the predictor
        # before ``points_full`` exists
        pts = dataclasses.replace(self.points, n=self.n)
        return math.pi / math.sqrt(pts.n + pts.lam)

    def _predict(self, mean: FloatArray, cov: FloatArray, dt: float
                 ) -> tuple[FloatArray, FloatArray]:
        sig = self.points_full.points(mean, cov)
        sig_f = self.f_full(sig.T, dt).T
        m, P = unscented_transform(sig_f, self.Wm, self.Wc, self.Q_full(mean, dt))
        return m, cap_heading_spread(P, self.heading_sd_max)

    def _innovation(self, mean: FloatArray, cov: FloatArray, pose: Pose) -> _Innovation | None:
        m = self.measurement
        sig = self.points_full.points(mean, cov)
        sig_h = np.asarray(m.h_full(sig.T, pose, self.nk, self.bias), dtype=float).T
        if not np.all(np.isfinite(sig_h)):  # a sigma point projects behind the camera
            return None
        z_pred = self.Wm @ sig_h
        dz = sig_h - z_pred
        dx = sig - mean     # the points' own offsets +-U_k (module doc of sigma_points)
        R = m.R(mean[:STATE_DIM], m.corrected(pose, mean, self.nk, self.bias))
        S = (dz.T * self.Wc) @ dz + R
        Pxz = (dx.T * self.Wc) @ dz
        return _Innovation(z_pred, S, Pxz)


