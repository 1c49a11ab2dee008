"""Van der Merwe's scaled sigma points and the unscented transform of state sigma points,
shared by the UKF, the IMM's mode filters and the forecast (Sun & Pack §VI)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from boresight.estimation.base import HEADING, STATE_DIM, FloatArray, make_pd
from boresight.target.model import wrap_angle

__all__ = ["MerweSigmaPoints", "unscented_transform", "cap_heading_spread"]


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
        U, info = _potrf((self.n + self.lam) * P)
        if info != 0:
            U, info = _potrf((self.n + self.lam) * make_pd(P, floor=1e-9))
            if info != 0:
                raise np.linalg.LinAlgError("the covariance is not positive definite")
        return np.vstack([x, x + U, x - U])


def _potrf(A: FloatArray) -> tuple[FloatArray, int]:
    """Upper Cholesky factor (LAPACK ``dpotrf``, what ``scipy.linalg.cholesky`` calls, without
    its per-call checks: the sigma points are drawn thousands of times per run) and LAPACK's
    ``info`` (0: done; a NaN covariance is refused like scipy does)."""
    if not np.all(np.isfinite(A)):
        raise ValueError("the covariance contains infs or NaNs")
    return scipy.linalg.lapack.dpotrf(A, lower=0, clean=1, overwrite_a=0)


def unscented_transform(sigmas: FloatArray, Wm: FloatArray, Wc: FloatArray,
                        noise: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Weighted state mean and covariance of state sigma points propagated from
    :meth:`MerweSigmaPoints.points`; the mean's heading wrapped to ``(-pi, pi]``.

    The points' headings must be continuous: drawn as ``x +- U_k`` (never wrapped) and moved
    by a process model that does not wrap them either. Mean and spread are then those of the
    real line. Wrapping each point's heading residual instead folds points more than ``pi``
    from the mean back onto it, and a heading spread wider than ``pi / sqrt(n + lambda)``
    (52 deg for an IMM mode's 6 states with 6 pose biases) collapses to a few degrees.
    """
    mean = Wm @ sigmas
    r = sigmas - mean
    mean[..., HEADING] = wrap_angle(mean[..., HEADING])
    return mean, (r.T * Wc) @ r + noise


def cap_heading_spread(cov: FloatArray, sd_max: float) -> FloatArray:
    """``cov`` with the heading's standard deviation at most ``sd_max`` [rad]: its row and
    column scaled, so the correlations are kept and the matrix stays positive definite.

    A filter's sigma points lie ``sqrt(n + lambda)`` standard deviations out; past
    ``sd_max = pi / sqrt(n + lambda)`` the outer points pass the opposite heading, and a
    Gaussian in (speed, heading) no longer describes the velocity it stands for -- e.g. a
    stopped target, whose heading the pixels cannot see, with speed sigma points either side
    of zero. The filters and their forecasts hold the heading's spread there."""
    sd = math.sqrt(max(float(cov[HEADING, HEADING]), 0.0))
    if sd <= sd_max:
        return cov
    d = np.ones(len(cov))
    d[HEADING] = sd_max / sd
    return cov * d[:, None] * d[None, :]
