"""Unscented (sigma-point) Kalman filter and the sigma-point forecast for recapture
(Sun & Pack §VI).

The paper estimates the target with a Sigma Point Kalman filter while it is seen and, once it
is lost, lets the planner use the sigma points of the growing prediction to steer towards
where the target probably is. :class:`UKF` is the filter; :func:`sigma_point_forecast`
produces the predicted target distribution over a planning horizon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from boresight.estimation.base import (
    HEADING,
    STATE_DIM,
    Estimate,
    FloatArray,
    KalmanEstimator,
    Pose,
    _Innovation,
    make_pd,
    residual_x,
    state_mean,
)
from boresight.estimation.models import PixelMeasurementModel, ProcessModel

__all__ = ["MerweSigmaPoints", "UKF", "SigmaPointForecast", "sigma_point_forecast"]


@dataclass(frozen=True)
class MerweSigmaPoints:
    """Van der Merwe's scaled sigma points.

    ``lambda = alpha^2 (n + kappa) - n``; points ``x``, ``x + U_k``, ``x - U_k`` with ``U_k``
    the rows of the upper Cholesky factor of ``(n + lambda) P``; weights
    ``Wm_0 = lambda / (n + lambda)``, ``Wc_0 = Wm_0 + 1 - alpha^2 + beta``,
    ``Wm_i = Wc_i = 1 / (2 (n + lambda))``. Same layout as FilterPy's
    ``MerweScaledSigmaPoints``.

    Parameters
    ----------
    alpha : float, default 1.0
        Spread; with ``kappa = 0`` the default gives ``lambda = 0`` (points at ``+-2 sigma``
        for ``n = 4``) and non-negative weights.
    beta : float, default 2.0
        Prior-knowledge term (2 is optimal for Gaussians).
    kappa : float, default 0.0
        Secondary scaling.
    n : int, default 4
        State dimension.
    """

    alpha: float = 1.0
    beta: float = 2.0
    kappa: float = 0.0
    n: int = STATE_DIM

    @property
    def lam(self) -> float:
        return self.alpha ** 2 * (self.n + self.kappa) - self.n

    def weights(self) -> tuple[FloatArray, FloatArray]:
        """``(Wm, Wc)``, each shape ``(2n + 1,)``."""
        n, lam = self.n, self.lam
        Wm = np.full(2 * n + 1, 0.5 / (n + lam))
        Wc = Wm.copy()
        Wm[0] = lam / (n + lam)
        Wc[0] = lam / (n + lam) + (1.0 - self.alpha ** 2 + self.beta)
        return Wm, Wc

    def points(self, mean: ArrayLike, cov: ArrayLike) -> FloatArray:
        """Sigma points, shape ``(2n + 1, n)``."""
        x = np.asarray(mean, dtype=float)
        P = np.asarray(cov, dtype=float)
        try:
            U = scipy.linalg.cholesky((self.n + self.lam) * P)
        except np.linalg.LinAlgError:
            U = scipy.linalg.cholesky((self.n + self.lam) * make_pd(P, floor=1e-9))
        return np.vstack([x, x + U, x - U])


def _unscented_transform(sigmas: FloatArray, Wm: FloatArray, Wc: FloatArray,
                         noise: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Weighted state mean (circular for psi) and covariance of state sigma points."""
    mean = state_mean(sigmas, Wm)
    r = residual_x(sigmas, mean)
    return mean, (r.T * Wc) @ r + noise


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
        self.Wm, self.Wc = self.points.weights()
        super().__init__(process, measurement, gate_probability=gate_probability, mean=mean,
                         cov=cov, t=t)

    def _predict(self, mean: FloatArray, cov: FloatArray, dt: float
                 ) -> tuple[FloatArray, FloatArray]:
        sig = self.points.points(mean, cov)
        sig_f = np.asarray(self.process.f(sig.T, dt), dtype=float).T
        return _unscented_transform(sig_f, self.Wm, self.Wc, self.process.Q(mean, dt))

    def _innovation(self, mean: FloatArray, cov: FloatArray, pose: Pose) -> _Innovation | None:
        sig = self.points.points(mean, cov)
        sig_h = np.asarray(self.measurement.h(sig.T, pose), dtype=float).T  # (2n+1, 2)
        if not np.all(np.isfinite(sig_h)):  # a sigma point projects behind the camera
            return None
        z_pred = self.Wm @ sig_h
        dz = sig_h - z_pred
        dx = residual_x(sig, mean)
        S = (dz.T * self.Wc) @ dz + self.measurement.R(mean, pose)
        Pxz = (dx.T * self.Wc) @ dz
        return _Innovation(z_pred, S, Pxz)


@dataclass(frozen=True)
class SigmaPointForecast:
    """Predicted target distribution over a planning horizon (§VI recapture).

    Attributes
    ----------
    times : numpy.ndarray
        ``t_0 .. t_N`` [s], shape ``(N + 1,)``.
    positions : numpy.ndarray
        Ground positions ``(pn, pe)`` of the sigma points, shape ``(2n + 1, N + 1, 2)``.
    weights : numpy.ndarray
        Mean weights ``Wm`` of the points, shape ``(2n + 1,)``, summing to 1; the expected
        value of any function ``g`` of the target position at ``t_k`` is approximated by
        ``sum_i weights[i] g(positions[i, k])``.
    means, covs : numpy.ndarray
        Predicted state mean ``(N + 1, 4)`` and covariance ``(N + 1, 4, 4)``.
    """

    times: FloatArray
    positions: FloatArray
    weights: FloatArray
    means: FloatArray
    covs: FloatArray


def sigma_point_forecast(estimate: Estimate, times: ArrayLike, process: ProcessModel,
                         points: MerweSigmaPoints | None = None) -> SigmaPointForecast:
    """Propagate an estimate's sigma points over a horizon for recapture planning (§VI).

    The estimate is predicted with the unscented transform of the process model from
    ``estimate.t`` to each ``times[k]`` in turn, adding the process noise ``Q`` of each
    interval, so the covariance grows while the target is unobserved; at every ``t_k`` the
    sigma points are drawn from the predicted ``(mean_k, P_k)``. A planner maximises the
    expected visibility ``sum_i w_i s(positions[i, k])`` over the predicted distribution.

    Parameters
    ----------
    estimate : Estimate
        Starting estimate (any estimator's, including a zero-covariance truth).
    times : array_like
        Non-decreasing times ``t_0 .. t_N`` [s], ``t_0 >= estimate.t``.
    process : ProcessModel
        Motion model and process noise.
    points : MerweSigmaPoints, optional
        Sigma-point settings (default ``alpha=1, beta=2, kappa=0``).
    """
    pts = MerweSigmaPoints() if points is None else points
    Wm, Wc = pts.weights()
    ts = np.asarray(times, dtype=float).reshape(-1)
    if ts.size == 0 or ts[0] < estimate.t - 1e-12 or np.any(np.diff(ts) < 0):
        raise ValueError("times must be non-empty, non-decreasing and start at/after estimate.t")
    mean, cov, t = np.array(estimate.mean), make_pd(estimate.cov, floor=1e-12), estimate.t
    means, covs, positions = [], [], []
    for tk in ts:
        dt = tk - t
        if dt > 0.0:
            sig = pts.points(mean, cov)
            sig_f = np.asarray(process.f(sig.T, dt), dtype=float).T
            mean, cov = _unscented_transform(sig_f, Wm, Wc, process.Q(mean, dt))
            cov = make_pd(cov, floor=1e-12)
            t = tk
        means.append(mean)
        covs.append(cov)
        positions.append(pts.points(mean, cov)[:, :2])
    pos = np.stack(positions, axis=1)
    means_a = np.array(means)
    means_a[:, HEADING] = np.arctan2(np.sin(means_a[:, HEADING]), np.cos(means_a[:, HEADING]))
    return SigmaPointForecast(ts, pos, Wm, means_a, np.array(covs))
