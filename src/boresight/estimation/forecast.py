"""The forecast: where the target will probably be over a planning horizon, predicted with the
filter's own motion model(s) (Sun & Pack §VI recapture).

The one interface a planner uses::

    fc = estimate.forecast(times)        # Estimate.forecast(times: ArrayLike) -> Forecast
    fc.times        # (N,)       the requested times [s], t_0 >= estimate.t
    fc.means        # (N, 4)     predicted (pn, pe, v, psi), heading in (-pi, pi]
    fc.covs         # (N, 4, 4)  predicted covariance
    fc.positions    # (9, N, 2)  ground positions (pn, pe) of the 9 sigma points of the
                    #            Gaussian N(means[k], covs[k]) at each time
    fc.weights      # (9,)       their weights (sum 1): E[g(p(t_k))] ~ sum_i w_i g(positions[i, k])
    fc.modes, fc.mode_probabilities   # the IMM's mode names and (N, M) probabilities, else
                                      # () and None

Every estimate carries the predictor of the filter that made it: the EKF's and the UKF's is
:class:`UnscentedForecaster`, the unscented transform of their own
:class:`~boresight.estimation.models.ProcessModel` from ``estimate.t`` to each time in turn,
adding the process noise of each interval (so the spread grows while the target is unseen);
the IMM's predicts its mode mixture with its own mode models and Markov chain
(:mod:`boresight.estimation.imm`) and moment-matches it at each time. An estimate without a
predictor of its own (built by hand) is forecast with the paper's model at its default noise.
The 9 points are Van der Merwe's (``alpha = 1, beta = 2, kappa = 0`` unless the filter's
settings differ), drawn from the moment-matched Gaussian at each ``t_k``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from boresight.estimation.base import HEADING, STATE_DIM, FloatArray, make_pd
from boresight.estimation.sigma_points import (
    MerweSigmaPoints,
    cap_heading_spread,
    unscented_transform,
)

if TYPE_CHECKING:
    from boresight.estimation.base import Estimate

__all__ = ["Forecast", "Forecaster", "UnscentedForecaster", "forecast_times",
           "gaussian_forecast", "sigma_point_forecast"]


@dataclass(frozen=True)
class Forecast:
    """Predicted target distribution over a planning horizon (module doc)."""

    times: FloatArray
    positions: FloatArray
    weights: FloatArray
    means: FloatArray
    covs: FloatArray
    modes: tuple[str, ...] = ()
    mode_probabilities: FloatArray | None = field(default=None)


class Forecaster(Protocol):
    """What an estimate's predictor does: forecast that estimate at the given times.

    ``manoeuvres`` says whether its model predicts manoeuvres (the IMM's turns and stops): the
    planner then flies against the forecast's mean path and spread node by node. The paper's
    4-state filters predict constant speed and heading: for them the planner uses the §V
    prediction of the estimate's mean (:func:`boresight.target.model.predict_constant_velocity`,
    the very function their process model steps with) and widens its reward at the rate of the
    estimate's spread, as the paper's figures were flown.
    """

    manoeuvres: bool

    def forecast(self, estimate: Estimate, times: ArrayLike) -> Forecast: ...


def forecast_times(estimate: Estimate, times: ArrayLike) -> FloatArray:
    """``times`` as a checked 1-D array: non-empty, non-decreasing, from ``estimate.t`` on."""
    ts = np.asarray(times, dtype=float).reshape(-1)
    if ts.size == 0 or ts[0] < estimate.t - 1e-12 or np.any(np.diff(ts) < 0):
        raise ValueError("times must be non-empty, non-decreasing and start at/after estimate.t")
    return ts


def gaussian_forecast(times: FloatArray, means: list[FloatArray], covs: list[FloatArray],
                      points: MerweSigmaPoints, **extra: Any) -> Forecast:
    """A :class:`Forecast` from predicted 4-state means and covariances: the sigma points of
    each Gaussian, heading wrapped."""
    if points.n != STATE_DIM:
        raise ValueError(f"forecast sigma points must be for n = {STATE_DIM}")
    m = np.array(means, dtype=float)
    m[:, HEADING] = np.arctan2(np.sin(m[:, HEADING]), np.cos(m[:, HEADING]))
    P = np.array(covs, dtype=float)
    pos = np.stack([points.points(mk, Pk)[:, :2] for mk, Pk in zip(m, P, strict=True)], axis=1)
    return Forecast(times, pos, points.weights()[0], m, P, **extra)


@dataclass(frozen=True)
class UnscentedForecaster:
    """The EKF's and UKF's predictor: the unscented transform of ``process`` (module doc),
    the heading's spread held at ``heading_sd_max`` [rad] as the filter holds it
    (:func:`~boresight.estimation.sigma_points.cap_heading_spread`; the EKF: never)."""

    manoeuvres = False
    process: Any
    points: MerweSigmaPoints = field(default_factory=MerweSigmaPoints)
    heading_sd_max: float = math.inf

    def forecast(self, estimate: Estimate, times: ArrayLike) -> Forecast:
        ts = forecast_times(estimate, times)
        Wm, Wc = self.points.weights()
        mean, cov, t = np.array(estimate.mean), make_pd(estimate.cov, floor=1e-12), estimate.t
        means, covs = [], []
        for tk in ts:
            dt = tk - t
            if dt > 0.0:
                sig = self.points.points(mean, cov)
                sig_f = np.asarray(self.process.f(sig.T, dt), dtype=float).T
                mean, cov = unscented_transform(sig_f, Wm, Wc, self.process.Q(mean, dt))
                cov = make_pd(cap_heading_spread(cov, self.heading_sd_max), floor=1e-12)
                t = tk
            means.append(mean)
            covs.append(cov)
        return gaussian_forecast(ts, means, covs, self.points)


def sigma_point_forecast(estimate: Estimate, times: ArrayLike, process: Any,
                         points: MerweSigmaPoints | None = None) -> Forecast:
    """The forecast of ``estimate`` with a given process model (the UT of ``process``), whatever
    filter made the estimate; :meth:`Estimate.forecast` uses the filter's own model instead."""
    return UnscentedForecaster(process, points or MerweSigmaPoints()).forecast(estimate, times)
