"""Covariance conditioning and chi-square gates, shared by every filter (Sun & Pack §VI).

Called every frame, so written for speed: LAPACK's ``dpotrf`` directly for the
positive-definiteness check, two-block diagonal assembly without ``scipy.linalg.block_diag``'s
generality, and the chi-square quantile from ``scipy.special`` (importing ``scipy.stats`` costs
a second).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray
from scipy.special import gammaincinv

__all__ = ["make_pd", "block_diag2", "chi2_ppf", "gate_threshold", "MEAS_DIM"]

MEAS_DIM = 2  #: pixel (u, v)
FloatArray = NDArray[np.float64]


def make_pd(P: ArrayLike, floor: float = 1e-12) -> FloatArray:
    """Symmetrise ``P`` and, only if needed (its Cholesky factorisation fails: LAPACK
    ``dpotrf`` called directly, as often as a filter runs), lift eigenvalues below ``floor``
    up to it."""
    P = np.asarray(P, dtype=float)
    P = 0.5 * (P + P.T)
    if scipy.linalg.lapack.dpotrf(P, lower=1, clean=0, overwrite_a=0)[1] == 0:
        return P
    w, V = np.linalg.eigh(P)
    return (V * np.maximum(w, floor)) @ V.T


def block_diag2(A: ArrayLike, B: ArrayLike) -> FloatArray:
    """``scipy.linalg.block_diag(A, B)`` of two square blocks (the same array, without its
    generality's cost: a filter builds one every frame)."""
    A, B = np.atleast_2d(np.asarray(A, dtype=float)), np.atleast_2d(np.asarray(B, dtype=float))
    n = A.shape[0]
    out = np.zeros((n + B.shape[0], n + B.shape[0]))
    out[:n, :n], out[n:, n:] = A, B
    return out


def chi2_ppf(probability: Any, dof: float) -> Any:
    """The chi-square quantile, ``scipy.stats.chi2.ppf(probability, dof)`` -- the same
    function (``2 gammaincinv(dof / 2, p)``), without importing ``scipy.stats`` (~1 s)."""
    return 2.0 * gammaincinv(dof / 2.0, probability)


@functools.lru_cache(maxsize=64)
def gate_threshold(probability: float | None, dof: int = MEAS_DIM) -> float:
    """Chi-square NIS gate: ``chi2.ppf(probability, dof)``; ``inf`` (no gating) for None/1."""
    if probability is None or probability >= 1.0:
        return math.inf
    if not 0.0 < probability < 1.0:
        raise ValueError(f"gate probability must be in (0, 1], got {probability!r}")
    return float(chi2_ppf(probability, dof))
