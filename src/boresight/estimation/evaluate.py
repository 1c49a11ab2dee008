"""Estimation error statistics: the columns of the paper's Table 1 (§VI) and NEES
consistency bounds.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from boresight.estimation.base import HEADING, STATE_DIM, FloatArray, residual_x
from boresight.estimation.linalg import chi2_ppf

__all__ = ["as_state_series", "nees", "estimation_errors", "average_nees_bounds",
           "MOTION_PHASES", "motion_phases", "nees_by_phase"]

#: what the true target does at a frame (:func:`motion_phases`)
MOTION_PHASES = ("cruise", "turning", "speed change", "stopped")


def as_state_series(truth: Any) -> FloatArray:
    """Truth as an ``(N, 4)`` array of ``(north, east, speed, heading)``.

    Accepts an ``(N, 4)`` array or anything with ``north``, ``east``, ``speed`` and ``heading``
    arrays (e.g. :class:`~boresight.target.state.TargetTrack`).
    """
    if all(hasattr(truth, k) for k in ("north", "east", "speed", "heading")):
        return np.column_stack([np.asarray(getattr(truth, k), float)
                                for k in ("north", "east", "speed", "heading")])
    x = np.asarray(truth, dtype=float)
    if x.ndim != 2 or x.shape[1] != STATE_DIM:
        raise ValueError(f"truth must have shape (N, 4), got {x.shape}")
    return x


def nees(truth: Any, means: ArrayLike, covs: ArrayLike) -> FloatArray:
    """Normalised estimation error squared ``e^T P^-1 e`` per time, shape ``(N,)``
    (heading error wrapped). NaN where the estimate is missing (NaN mean)."""
    e = residual_x(as_state_series(truth), np.asarray(means, dtype=float))
    P = np.asarray(covs, dtype=float)
    out = np.full(e.shape[0], np.nan)
    ok = np.all(np.isfinite(e), axis=1) & np.all(np.isfinite(P), axis=(1, 2))
    if np.any(ok):
        sol = np.linalg.solve(P[ok], e[ok][..., None])[..., 0]
        out[ok] = np.sum(e[ok] * sol, axis=1)
    return out


def estimation_errors(truth: Any, means: ArrayLike, covs: ArrayLike | None = None
                      ) -> dict[str, Any]:
    """Table 1 of §VI: mean and standard deviation of the absolute estimation errors.

    Parameters
    ----------
    truth : (N, 4) array or TargetTrack
        True ``(north, east, speed, heading)`` at the estimate times.
    means : array_like, shape (N, 4)
        Estimated ``(pn, pe, v, psi)``; rows with NaN (no estimate yet) are skipped.
    covs : array_like, shape (N, 4, 4), optional
        Estimated covariances; when given, ``nees_mean`` is their average NEES.

    Returns
    -------
    dict
        ``north_error_m``, ``east_error_m``, ``speed_error_mps``, ``heading_error_deg``, each
        ``{"mean": ..., "std": ...}`` of the absolute error (heading wrapped to
        ``(-180, 180]`` first), plus ``nees_mean`` (NaN without covariances) and ``n``.
    """
    e = residual_x(as_state_series(truth), np.asarray(means, dtype=float))
    ok = np.all(np.isfinite(e), axis=1)
    a = np.abs(e[ok])
    a[:, HEADING] = np.degrees(a[:, HEADING])
    out: dict[str, Any] = {}
    for i, key in enumerate(("north_error_m", "east_error_m", "speed_error_mps",
                             "heading_error_deg")):
        col = a[:, i]
        out[key] = {"mean": float(col.mean()) if col.size else math.nan,
                    "std": float(col.std()) if col.size else math.nan}
    out["nees_mean"] = math.nan
    if covs is not None:
        n = nees(truth, means, covs)
        out["nees_mean"] = float(np.nanmean(n)) if np.any(np.isfinite(n)) else math.nan
    out["n"] = int(ok.sum())
    return out


def average_nees_bounds(n_runs: int, dof: int = STATE_DIM, probability: float = 0.95
                        ) -> tuple[float, float]:
    """Two-sided ``probability`` bounds of the NEES averaged over ``n_runs`` independent runs.

    ``n_runs * ANEES ~ chi2(n_runs * dof)`` for a consistent filter, so the bounds are
    ``chi2.ppf((1 -+ probability) / 2, n_runs dof) / n_runs``; e.g. ``(2.86, 5.33)`` for 20
    runs of the 4-state target model.
    """
    if n_runs < 1:
        raise ValueError("n_runs must be >= 1")
    lo, hi = chi2_ppf(np.array([(1.0 - probability) / 2.0, (1.0 + probability) / 2.0]),
                      n_runs * dof)
    return float(lo / n_runs), float(hi / n_runs)


def motion_phases(t: ArrayLike, truth: Any, stopped_mps: float = 0.3,
                  turn_rate_rad_s: float = 0.05, accel_mps2: float = 0.2) -> np.ndarray:
    """What the true target does at each time, an index into :data:`MOTION_PHASES`:
    ``stopped`` below ``stopped_mps``; else ``turning`` while its heading changes faster than
    ``turn_rate_rad_s``; else ``speed change`` while its speed changes faster than
    ``accel_mps2``; else ``cruise``. Rates are central differences of the truth over ``t``."""
    x = as_state_series(truth)
    tt = np.asarray(t, dtype=float)
    if x.shape[0] != tt.size:
        raise ValueError(f"t has {tt.size} times for {x.shape[0]} states")
    cruise, turning, speed_change, stopped = range(len(MOTION_PHASES))
    if tt.size < 2:
        return np.where(x[:, 2] < stopped_mps, stopped, cruise)
    turn = np.abs(np.gradient(np.unwrap(x[:, HEADING]), tt))
    accel = np.abs(np.gradient(x[:, 2], tt))
    return np.select([x[:, 2] < stopped_mps, turn > turn_rate_rad_s, accel > accel_mps2],
                     [stopped, turning, speed_change], default=cruise)


def nees_by_phase(phases: ArrayLike, values: ArrayLike) -> dict[str, dict[str, float]]:
    """The NEES ``values`` grouped by the motion ``phases`` (:func:`motion_phases`): for each
    phase that occurs, its ``share`` of the finite values, their ``mean`` and ``median`` --
    where a filter is over-confident (mean above the state dimension) or under-confident."""
    ph, v = np.asarray(phases), np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    out: dict[str, dict[str, float]] = {}
    for i, name in enumerate(MOTION_PHASES):
        m = ok & (ph == i)
        if np.any(m):
            out[name] = {"share": float(m.sum() / ok.sum()), "mean": float(v[m].mean()),
                         "median": float(np.median(v[m]))}
    return out
