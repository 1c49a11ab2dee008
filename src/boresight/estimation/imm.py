"""Interacting multiple models for a manoeuvring target (Blom & Bar-Shalom's IMM, beyond the
paper's §VI single constant-velocity model).

A car or a boat drives straight, turns and stops; one model with enough process noise for the
turns is too loose on the straights and too tight in the turns (the NEES of a single filter is
inside its bounds on average but not step by step). The IMM runs one filter per motion mode
(:mod:`boresight.estimation.modes`: straight, manoeuvring, stopped), each a UKF (or EKF) on
the shared state ``(pn, pe, v, psi, kappa, a)`` plus any pose-bias states, and a Markov chain
over the modes. Every frame:

1. *mixing* -- the mode switch probabilities over the interval, ``Pi(dt) = expm(L dt)`` with
   the chain's generator ``L`` (mean time in each mode ``sojourn_s``, where it goes next
   ``jumps``), give each mode's start as the moment-matched mixture of all modes' estimates,
   ``mu_{i|j} = Pi_ij mu_i / c_j``, ``c_j = sum_i Pi_ij mu_i``;
2. *prediction* -- each mode's filter predicts with its own model;
3. *update* -- each mode's filter takes the pixel; the mode probabilities become
   ``mu_j ~ c_j N(y_j; 0, S_j)``. A pixel is gated on the moment-matched innovation over the
   modes (``NIS = y^T S^-1 y`` of ``z_bar = sum c_j z_j``,
   ``S = sum c_j (S_j + (z_j - z_bar)(z_j - z_bar)^T)``) and, if rejected, no mode takes it;
4. *output* -- the estimate is the moment-matched Gaussian of the mixture on the paper's four
   states (heading averaged on the circle).

Its estimates forecast with the same machinery (:class:`MixtureForecaster`): mixing, the
modes' unscented predictions and the chain, moment-matched at each requested time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from boresight.estimation.base import (
    MEAS_DIM,
    STATE_DIM,
    Estimate,
    FloatArray,
    KalmanEstimator,
    Pose,
    canonical_speed,
    gate_threshold,
    make_pd,
    residual_x,
    state_add,
    state_mean,
)
from boresight.estimation.ekf import EKF
from boresight.estimation.forecast import Forecast, forecast_times, gaussian_forecast
from boresight.estimation.models import PixelMeasurementModel
from boresight.estimation.modes import (
    MODE_DIM,
    ConstantVelocityMode,
    ManoeuvreMode,
    StoppedMode,
)
from boresight.estimation.sigma_points import (
    MerweSigmaPoints,
    cap_heading_spread,
    unscented_transform,
)
from boresight.estimation.ukf import UKF

__all__ = ["IMM", "ModeChain", "MixtureForecaster", "moment_match", "default_modes"]


def moment_match(weights: ArrayLike, means: ArrayLike, covs: ArrayLike
                 ) -> tuple[FloatArray, FloatArray]:
    """The Gaussian with the mean and covariance of the mixture ``sum w_j N(m_j, P_j)``;
    heading averaged on the circle and its spread taken about that mean."""
    w = np.asarray(weights, dtype=float)
    m = np.asarray(means, dtype=float)
    P = np.asarray(covs, dtype=float)
    mean = state_mean(m, w)
    d = residual_x(m, mean)
    return mean, np.einsum("j,jab->ab", w, P) + (d.T * w) @ d


@dataclass(frozen=True)
class ModeChain:
    """The continuous-time Markov chain of the motion modes.

    Parameters
    ----------
    sojourn_s : sequence of float
        Mean time [s] the target stays in each mode.
    jumps : (M, M) array_like
        Where a target leaving mode ``i`` goes: row ``i`` (zero diagonal) sums to 1.
    """

    sojourn_s: tuple[float, ...]
    jumps: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        J = np.asarray(self.jumps, dtype=float)
        M = len(self.sojourn_s)
        if J.shape != (M, M) or np.any(J < 0) or np.any(np.diag(J) != 0) \
                or not np.allclose(J.sum(axis=1), 1.0) or min(self.sojourn_s) <= 0:
            raise ValueError("jumps must be (M, M), non-negative, zero on the diagonal, rows "
                             "summing to 1, and the sojourn times > 0")

    @property
    def generator(self) -> FloatArray:
        """``L``: ``L_ij = jumps_ij / sojourn_i``, ``L_ii = -1 / sojourn_i``."""
        rate = 1.0 / np.asarray(self.sojourn_s, dtype=float)
        return np.asarray(self.jumps, dtype=float) * rate[:, None] - np.diag(rate)

    def transition(self, dt: float) -> FloatArray:
        """``Pi(dt) = expm(L dt)``: ``Pi_ij`` = P(mode j after ``dt`` | mode i now)."""
        return _expm(self.generator.tobytes(), len(self.sojourn_s), round(float(dt), 9))

    def stationary(self) -> FloatArray:
        """The chain's stationary mode probabilities."""
        w, V = np.linalg.eig(self.generator.T)
        p = np.real(V[:, np.argmin(np.abs(w))])
        return p / p.sum()


_EXPM_CACHE: dict[tuple[bytes, int, float], FloatArray] = {}


def _expm(gen: bytes, M: int, dt: float) -> FloatArray:
    key = (gen, M, dt)
    if key not in _EXPM_CACHE:
        if len(_EXPM_CACHE) > 256:
            _EXPM_CACHE.clear()
        L = np.frombuffer(gen, dtype=float).reshape(M, M)
        _EXPM_CACHE[key] = scipy.linalg.expm(L * dt)
    return _EXPM_CACHE[key]


def default_modes() -> tuple[Any, ...]:
    """Straight, manoeuvring and stopped (:mod:`~boresight.estimation.modes` defaults)."""
    return (ConstantVelocityMode(), ManoeuvreMode(), StoppedMode())


#: mean times straight / manoeuvring / stopped [s] and where a target goes from each
DEFAULT_CHAIN = ModeChain((20.0, 5.0, 10.0), ((0.0, 0.95, 0.05), (0.7, 0.0, 0.3),
                                              (0.05, 0.95, 0.0)))


@dataclass(frozen=True)
class MixtureForecaster:
    """The IMM's predictor at one instant: its modes' models, the chain and the modes'
    probabilities, means and covariances of ``(pn, pe, v, psi, kappa, a)`` then (module doc);
    each mode's heading spread held at ``heading_sd_max`` [rad] as its filter holds it."""

    manoeuvres = True
    modes: tuple[Any, ...]
    chain: ModeChain
    mu: FloatArray
    means: FloatArray
    covs: FloatArray
    points: MerweSigmaPoints = field(default_factory=MerweSigmaPoints)
    heading_sd_max: float = math.inf

    def forecast(self, estimate: Estimate, times: ArrayLike) -> Forecast:
        ts = forecast_times(estimate, times)
        pts = MerweSigmaPoints(self.points.alpha, self.points.beta, self.points.kappa,
                               MODE_DIM)
        Wm, Wc = pts.weights()
        mu, x, P, t = self.mu.copy(), self.means.copy(), self.covs.copy(), estimate.t
        means, covs, probs = [], [], []
        for tk in ts:
            dt = tk - t
            if dt > 0.0:
                x0, P0, mu = _mix(self.chain.transition(dt), mu, x, P)
                for j, mode in enumerate(self.modes):
                    sig = np.asarray(mode.f(pts.points(x0[j], P0[j]).T, dt), dtype=float).T
                    x[j], P[j] = unscented_transform(sig, Wm, Wc, mode.Q(x0[j], dt))
                    P[j] = make_pd(cap_heading_spread(P[j], self.heading_sd_max), floor=1e-12)
                t = tk
            m, C = moment_match(mu, x[:, :STATE_DIM], P[:, :STATE_DIM, :STATE_DIM])
            means.append(m)
            covs.append(make_pd(C, floor=1e-12))
            probs.append(mu.copy())
        return gaussian_forecast(ts, means, covs, self.points,
                                 modes=tuple(m.name for m in self.modes),
                                 mode_probabilities=np.array(probs))


def _mix(Pi: FloatArray, mu: FloatArray, x: FloatArray, P: FloatArray
         ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """IMM mixing: each mode's start (moment-matched) and the predicted mode probabilities."""
    c = mu @ Pi
    w = (Pi * mu[:, None]) / np.maximum(c, 1e-300)[None, :]   # w[i, j] = mu_{i|j}
    x0, P0 = np.empty_like(x), np.empty_like(P)
    for j in range(len(mu)):
        x0[j], P0[j] = moment_match(w[:, j], x, P)
    return x0, P0, c


class IMM:
    """Interacting multiple models (module doc); an
    :class:`~boresight.estimation.base.Estimator`.

    Parameters
    ----------
    measurement : PixelMeasurementModel
        Shared by all modes (with any pose-bias states it carries).
    modes : sequence of mode process models, default straight, turning, stopped
    chain : ModeChain, default :data:`DEFAULT_CHAIN`
    mode_filter : {"ukf", "ekf"}, default "ukf"
        The filter each mode runs (the EKF needs modes with Jacobians ``F``; the default modes
        have none, and are refused with it).
    points : MerweSigmaPoints, optional
        Sigma-point settings of the UKF modes and of the forecast.
    gate_probability, mean, cov, t :
        As :class:`~boresight.estimation.base.KalmanEstimator`; the start is given to every mode
        with the chain's stationary mode probabilities.
    """

    def __init__(self, measurement: PixelMeasurementModel, modes: Sequence[Any] | None = None,
                 *, chain: ModeChain = DEFAULT_CHAIN, mode_filter: str = "ukf",
                 points: MerweSigmaPoints | None = None,
                 gate_probability: float | None = 0.997, mean: ArrayLike | None = None,
                 cov: ArrayLike | None = None, t: float = 0.0) -> None:
        self.modes = tuple(default_modes() if modes is None else modes)
        if len(chain.sojourn_s) != len(self.modes):
            raise ValueError("the chain needs one sojourn time per mode")
        if mode_filter not in ("ukf", "ekf"):
            raise ValueError(f"mode_filter must be 'ukf' or 'ekf', got {mode_filter!r}")
        if mode_filter == "ekf" and not all(hasattr(m, "F") for m in self.modes):
            raise ValueError("mode_filter 'ekf' needs modes with Jacobians F; "
                             + ", ".join(m.name for m in self.modes if not hasattr(m, "F"))
                             + " have none (the default modes run as UKFs)")
        self.chain = chain
        self.points = points or MerweSigmaPoints()
        self.measurement = measurement
        gate_threshold(gate_probability)
        self.gate_probability = gate_probability
        self.filters: list[KalmanEstimator] = [
            UKF(m, measurement, points=self.points, gate_probability=None) if mode_filter == "ukf"
            else EKF(m, measurement, gate_probability=None) for m in self.modes]
        self.reset(np.zeros(STATE_DIM) if mean is None else mean,
                   np.diag([100.0, 100.0, 25.0, math.pi ** 2]) if cov is None else cov, t)

    @property
    def gate(self) -> float:
        return gate_threshold(self.gate_probability)

    @property
    def estimate(self) -> Estimate:
        return self._est

    @property
    def mode_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.modes)

    def reset(self, mean: ArrayLike, cov: ArrayLike, t: float = 0.0,
              t_measured: float = -math.inf, keep_pose_bias: bool = False) -> Estimate:
        """Every mode restarts from ``(mean, cov)`` (pose biases at their prior, or kept:
        :meth:`KalmanEstimator.reset`), the mode probabilities at the chain's stationary
        ones."""
        for f in self.filters:
            f.x, f.P = f.initial_state(mean, cov, keep_pose_bias)
        self.mu = self.chain.stationary()
        self.n_accepted = self.n_rejected = self.n_invalid = 0
        self._est = self._output(t, t_measured=t_measured)
        return self._est

    def _stack(self) -> tuple[FloatArray, FloatArray]:
        return np.array([f.x for f in self.filters]), np.array([f.P for f in self.filters])

    def _output(self, t: float, nis: float = math.nan, accepted: bool | None = None,
                t_measured: float = -math.inf) -> Estimate:
        x, P = self._stack()
        mean, cov = moment_match(self.mu, x[:, :STATE_DIM], P[:, :STATE_DIM, :STATE_DIM])
        pred = MixtureForecaster(self.modes, self.chain, self.mu.copy(), x[:, :MODE_DIM].copy(),
                                 P[:, :MODE_DIM, :MODE_DIM].copy(), self.points,
                                 getattr(self.filters[0], "heading_sd_max", math.inf))
        return Estimate(t, mean, make_pd(cov), nis, accepted, t_measured, pred)

    def predict(self, dt: float) -> Estimate:
        """Mix over ``dt`` and predict every mode (steps 1-2 of the module doc)."""
        if dt < 0.0:
            raise ValueError(f"dt must be >= 0, got {dt!r}")
        e = self._est
        if dt > 0.0:
            x, P = self._stack()
            x0, P0, self.mu = _mix(self.chain.transition(dt), self.mu, x, P)
            for j, f in enumerate(self.filters):
                xj, Pj = f._predict(x0[j], P0[j], float(dt))
                f.x, f.P = canonical_speed(state_add(xj, 0.0), make_pd(Pj), f.nk)
        self._est = self._output(e.t + dt, t_measured=e.t_measured)
        return self._est

    def update(self, z: ArrayLike | None, pose: Pose | None) -> Estimate:
        """Every mode takes the pixel ``z`` and the mode probabilities follow (step 3)."""
        e = self._est
        if z is None:
            self._est = self._output(e.t, t_measured=e.t_measured)
            return self._est
        if pose is None:
            raise ValueError("a measurement needs the pose it was taken from")
        z = np.asarray(z, dtype=float).reshape(MEAS_DIM)
        inns = [f._innovation(f.x, f.P, pose) for f in self.filters]
        if any(i is None or not np.all(np.isfinite(i.S)) for i in inns):
            self.n_invalid += 1
            self._est = self._output(e.t, math.nan, False, e.t_measured)
            return self._est
        zs = np.array([i.z_pred for i in inns])
        z_bar = self.mu @ zs
        dz = zs - z_bar
        S_bar = np.einsum("j,jab->ab", self.mu, np.array([i.S for i in inns])) \
            + (dz.T * self.mu) @ dz
        y_bar = z - z_bar
        nis = float(y_bar @ np.linalg.solve(S_bar, y_bar))
        if not nis <= self.gate:
            self.n_rejected += 1
            self._est = self._output(e.t, nis, False, e.t_measured)
            return self._est
        logl = np.empty(len(self.filters))
        for j, (f, inn) in enumerate(zip(self.filters, inns, strict=True)):
            y = z - inn.z_pred
            _, logdet = np.linalg.slogdet(inn.S)
            logl[j] = -0.5 * (y @ np.linalg.solve(inn.S, y) + logdet) - math.log(2 * math.pi)
            f.x, f.P = canonical_speed(*f._correct(f.x, f.P, inn, y), f.nk)
        w = np.log(np.maximum(self.mu, 1e-300)) + logl
        w = np.exp(w - w.max())
        self.mu = w / w.sum()
        self.n_accepted += 1
        self._est = self._output(e.t, nis, True, e.t)
        return self._est
