"""Estimator interface and the shared Kalman-filter bookkeeping (Sun & Pack §VI).

Data types (:class:`Pose`, :class:`Estimate`) live apart from the algorithms; the EKF and the
UKF (:mod:`boresight.estimation.ekf`, :mod:`boresight.estimation.ukf`) override two small
hooks of :class:`KalmanEstimator` (the prediction and the innovation statistics) and share
everything else: time keeping, chi-square (NIS) gating with counters, heading wrapping and
covariance conditioning.

The state is the paper's target state ``x = (pn, pe, v, psi)`` [m, m, m/s, rad]; ``psi`` is an
angle and is kept in ``(-pi, pi]``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from boresight.camera import Pose
from boresight.estimation.linalg import MEAS_DIM, block_diag2, chi2_ppf, gate_threshold, make_pd
from boresight.target.model import wrap_angle
from boresight.target.state import TargetState

__all__ = [
    "STATE_DIM", "MEAS_DIM", "HEADING", "Pose", "Estimate", "Estimator", "KalmanEstimator",
    "residual_x", "state_add", "state_mean", "make_pd", "gate_threshold", "canonical_speed",
    "block_diag2", "chi2_ppf",
]

FloatArray = NDArray[np.float64]

STATE_DIM = 4  #: (pn, pe, v, psi)
HEADING = 3  #: index of the heading angle psi in the state


@dataclass(frozen=True)
class Estimate:
    """A target-state estimate at one instant.

    Attributes
    ----------
    t : float
        Time [s].
    mean : numpy.ndarray
        ``(pn, pe, v, psi)``, shape ``(4,)``, heading in ``(-pi, pi]``.
    cov : numpy.ndarray
        Covariance, shape ``(4, 4)``, symmetric positive (semi-)definite.
    nis : float
        Normalised innovation squared ``y^T S^-1 y`` of the last measurement, NaN when the
        estimate did not come from an update with a measurement.
    accepted : bool or None
        ``True``/``False`` when a measurement was used/gated out, ``None`` without one.
    t_measured : float
        Time [s] of the last measurement the estimate took in (an accepted update or a track
        re-initialisation from detections); ``-inf`` before the first. The "target lost" rule
        of recapture reads it, so a loss is judged from every frame, not one per replan.
    predictor : Forecaster or None
        What :meth:`forecast` predicts with: the filter's own motion model(s), set by the
        filter that made the estimate (:mod:`boresight.estimation.forecast`).
    """

    t: float
    mean: FloatArray
    cov: FloatArray
    nis: float = math.nan
    accepted: bool | None = None
    t_measured: float = -math.inf
    predictor: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        mean = np.array(self.mean, dtype=float).reshape(STATE_DIM)
        cov = np.array(self.cov, dtype=float).reshape(STATE_DIM, STATE_DIM)
        mean.flags.writeable = False
        cov.flags.writeable = False
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "cov", cov)
        object.__setattr__(self, "t", float(self.t))
        object.__setattr__(self, "nis", float(self.nis))
        object.__setattr__(self, "t_measured", float(self.t_measured))

    def forecast(self, times: ArrayLike) -> Any:
        """The predicted target distribution at ``times`` (non-decreasing, from ``t`` on), with
        the model(s) of the filter that made this estimate:
        ``Estimate.forecast(times) -> Forecast`` (:mod:`boresight.estimation.forecast`)."""
        from boresight.estimation.forecast import UnscentedForecaster
        from boresight.estimation.models import ProcessModel

        predictor = self.predictor or UnscentedForecaster(ProcessModel())
        return predictor.forecast(self, times)

    def with_(self, **changes: Any) -> Estimate:
        """A copy with some fields changed (the predictor kept)."""
        return dataclasses.replace(self, **changes)

    def to_target_state(self, down: float = 0.0) -> TargetState:
        """The mean as a :class:`~boresight.target.state.TargetState` (what planners take);
        ``down`` is the plane the estimator assumes the target on (its measurement model's),
        never the truth's."""
        pn, pe, v, psi = (float(c) for c in self.mean)
        return TargetState(t=self.t, north=pn, east=pe, down=down, speed=v,
                           heading=float(wrap_angle(psi)))


@runtime_checkable
class Estimator(Protocol):
    """What the closed loop needs from a target estimator (DESIGN.md, Interfaces)."""

    @property
    def estimate(self) -> Estimate: ...

    def predict(self, dt: float) -> Estimate: ...

    def update(self, z: ArrayLike | None, pose: Pose | None) -> Estimate: ...

    def reset(self, mean: ArrayLike, cov: ArrayLike, t: float = 0.0,
              t_measured: float = -math.inf, keep_pose_bias: bool = False) -> Estimate: ...


# --------------------------------------------------------------------------- state algebra
def residual_x(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """State difference ``a - b`` with the heading component wrapped to ``(-pi, pi]``.

    Works on ``(4,)`` or ``(..., 4)`` arrays (last axis is the state).
    """
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d[..., HEADING] = wrap_angle(d[..., HEADING])
    return d


def state_add(x: ArrayLike, dx: ArrayLike) -> FloatArray:
    """``x + dx`` with the heading wrapped to ``(-pi, pi]``."""
    y = np.asarray(x, dtype=float) + np.asarray(dx, dtype=float)
    y[..., HEADING] = wrap_angle(y[..., HEADING])
    return y


def state_mean(sigmas: ArrayLike, weights: ArrayLike) -> FloatArray:
    """Weighted mean of state sigma points, shape ``(2n+1, 4)`` -> ``(4,)``.

    Position and speed are averaged linearly; the heading is the circular weighted mean
    ``atan2(sum w sin psi, sum w cos psi)`` so that points straddling ``+-pi`` average to
    ``pi`` rather than 0.
    """
    s = np.asarray(sigmas, dtype=float)
    w = np.asarray(weights, dtype=float)
    m = w @ s
    m[HEADING] = math.atan2(float(w @ np.sin(s[:, HEADING])), float(w @ np.cos(s[:, HEADING])))
    return m


SPEED = 2  #: index of the speed v in the state
#: indices of the curvature and the acceleration in the IMM modes' state
#: (pn, pe, v, psi, kappa, a)
KAPPA, ACCEL = 4, 5


def canonical_speed(x: FloatArray, P: FloatArray, nk: int = STATE_DIM
                    ) -> tuple[FloatArray, FloatArray]:
    """``(v, psi)`` and ``(-v, psi + pi)`` are the same motion; a filter whose speed went
    clearly negative (through a stop, where the heading is lost: ``v < -0.5`` m/s and below
    twice its standard deviation) is moved to ``v > 0``: ``v -> -v``, ``psi -> psi + pi`` (and
    the curvature and acceleration of a 6-state target change sign), the covariance transformed
    alike
    (``J P J^T``, ``J`` the diagonal of signs). A speed near 0 is left alone, so that a
    stopped target's heading does not flap by pi."""
    if x[SPEED] >= -0.5 or x[SPEED] ** 2 < 4.0 * P[SPEED, SPEED]:
        return x, P
    sign = np.ones(x.size)
    sign[SPEED] = -1.0
    if nk > ACCEL:
        sign[KAPPA] = sign[ACCEL] = -1.0
    y = x * sign
    y[HEADING] = wrap_angle(y[HEADING] + math.pi)
    return y, P * np.outer(sign, sign)


@dataclass
class _Innovation:
    """Predicted measurement statistics of one update."""

    z_pred: FloatArray
    S: FloatArray  # innovation covariance
    Pxz: FloatArray  # state/measurement cross covariance
    extra: dict[str, Any] = field(default_factory=dict)


class KalmanEstimator:
    """Shared machinery of the EKF and UKF of §VI (not used directly).

    Parameters
    ----------
    process : ProcessModel
        Target motion with process noise (:mod:`boresight.estimation.models`).
    measurement : PixelMeasurementModel
        Pixel measurement model; when it carries the navigation error's biases as states
        (``pose_bias="states"``), the filter's state is the target's followed by those biases.
    gate_probability : float or None, default 0.997
        Probability mass of the chi-square (2 dof) NIS gate; a measurement with
        ``NIS > chi2.ppf(gate_probability, 2)`` is rejected and counted in
        :attr:`n_rejected`. ``None`` disables gating.
    mean, cov, t : initial estimate (defaults: zeros, ``diag(100, 100, 25, pi^2)``, 0).

    Attributes
    ----------
    n_accepted, n_rejected, n_invalid : int
        Measurements used, gated out, and unusable (predicted behind the camera).
    x, P : numpy.ndarray
        The filter's full state and covariance (the target's first, then the pose biases);
        :attr:`estimate` is the target's marginal.

    Notes
    -----
    The pose-bias states ``b`` (:class:`~boresight.estimation.models.PoseBiasStates`) follow the
    Gauss-Markov model the filter is told, ``b' = phi b``, ``Q_b = sigma^2 (1 - phi^2)``, and
    enter the measurement as the correction of the reported pose, ``h(x, pose - b)``. Considered
    biases (Schmidt) get no gain, ``K_b = 0``, and the covariance the update of any gain,
    ``P - K Pxz^T - Pxz K^T + K S K^T``.
    """

    def __init__(self, process: Any, measurement: Any, *,
                 gate_probability: float | None = 0.997, mean: ArrayLike | None = None,
                 cov: ArrayLike | None = None, t: float = 0.0) -> None:
        self.process = process
        self.measurement = measurement
        self.bias = measurement.bias_states()
        self.nk = int(getattr(process, "dim", STATE_DIM))
        self.n = self.nk + self.bias.m
        gate_threshold(gate_probability)  # validate now
        self.gate_probability = gate_probability
        self.reset(np.zeros(STATE_DIM) if mean is None else mean,
                   np.diag([100.0, 100.0, 25.0, math.pi ** 2]) if cov is None else cov, t)

    # -- interface ------------------------------------------------------------------------
    @property
    def gate(self) -> float:
        """NIS threshold ``chi2.ppf(gate_probability, 2)`` (``inf`` without gating)."""
        return gate_threshold(self.gate_probability)

    @property
    def estimate(self) -> Estimate:
        """The current estimate."""
        return self._est

    @property
    def predictor(self) -> Any:
        """What this filter's estimates forecast with (:mod:`~boresight.estimation.forecast`)."""
        from boresight.estimation.forecast import UnscentedForecaster

        return UnscentedForecaster(self.process)

    def initial_state(self, mean: ArrayLike, cov: ArrayLike,
                      keep_pose_bias: bool = False) -> tuple[FloatArray, FloatArray]:
        """The full state of a restart at a target ``(mean, cov)``: the target part lifted to
        the process model's state (:meth:`lift`), the pose biases at their prior -- or, with
        ``keep_pose_bias``, at what the filter holds of them now (their mean and covariance;
        uncorrelated with the new target part)."""
        m = np.asarray(mean, dtype=float).reshape(-1)
        P = np.asarray(cov, dtype=float).reshape(m.size, m.size)
        lift = getattr(self.process, "lift", None)
        if m.size != self.nk:
            if lift is None:
                raise ValueError(f"expected a state of length {self.nk}, got {m.size}")
            m, P = lift(m, P)
        if self.bias.m:
            held = keep_pose_bias and getattr(self, "x", None) is not None
            m = np.r_[m, self.x[self.nk:] if held else np.zeros(self.bias.m)]
            P = block_diag2(P, self.P[self.nk:, self.nk:] if held else self.bias.P0())
        return state_add(m, 0.0), make_pd(P)

    def reset(self, mean: ArrayLike, cov: ArrayLike, t: float = 0.0,
              t_measured: float = -math.inf, keep_pose_bias: bool = False) -> Estimate:
        """Restart from ``(mean, cov)`` at time ``t`` and zero the counters (``t_measured``:
        when the restart point was measured; ``-inf`` for an external cue). The pose biases
        restart at their prior, or keep what the filter holds of them (``keep_pose_bias``: a
        track re-initialisation -- the navigation errors are the aircraft's, not the
        target's)."""
        self.x, self.P = self.initial_state(mean, cov, keep_pose_bias)
        self._predictor = self.predictor
        self._est = self._marginal(t, t_measured=t_measured)
        self.n_accepted = self.n_rejected = self.n_invalid = 0
        return self._est

    def _marginal(self, t: float, nis: float = math.nan, accepted: bool | None = None,
                  t_measured: float = -math.inf) -> Estimate:
        return Estimate(t, self.x[:STATE_DIM], self.P[:STATE_DIM, :STATE_DIM], nis, accepted,
                        t_measured, self._predictor)

    def predict(self, dt: float) -> Estimate:
        """Propagate the estimate over ``dt`` [s] with the process model (u = 0, §VI)."""
        if dt < 0.0:
            raise ValueError(f"dt must be >= 0, got {dt!r}")
        e = self._est
        if dt > 0.0:
            x, P = self._predict(self.x.copy(), self.P.copy(), float(dt))
            self.x, self.P = canonical_speed(state_add(x, 0.0), make_pd(P), self.nk)
        self._est = self._marginal(e.t + dt, t_measured=e.t_measured)
        return self._est

    def update(self, z: ArrayLike | None, pose: Pose | None) -> Estimate:
        """Correct the estimate with pixel measurement ``z`` taken from ``pose``.

        ``z = None`` (no detection) returns the prior unchanged with ``accepted = None``. A
        measurement whose NIS exceeds the gate is rejected: the state is left unchanged,
        ``accepted = False`` and :attr:`n_rejected` grows.
        """
        e = self._est
        if z is None:
            self._est = self._marginal(e.t, t_measured=e.t_measured)
            return self._est
        if pose is None:
            raise ValueError("a measurement needs the pose it was taken from")
        z = np.asarray(z, dtype=float).reshape(MEAS_DIM)
        inn = self._innovation(self.x, self.P, pose)
        if inn is None or not np.all(np.isfinite(inn.S)):
            self.n_invalid += 1
            self._est = self._marginal(e.t, math.nan, False, e.t_measured)
            return self._est
        y = z - inn.z_pred
        nis = float(y @ np.linalg.solve(inn.S, y))
        if not nis <= self.gate:
            self.n_rejected += 1
            self._est = self._marginal(e.t, nis, False, e.t_measured)
            return self._est
        self.x, self.P = canonical_speed(*self._correct(self.x, self.P, inn, y), self.nk)
        self.n_accepted += 1
        self._est = self._marginal(e.t, nis, True, e.t)
        return self._est

    def _correct(self, x: FloatArray, P: FloatArray, inn: _Innovation, y: FloatArray
                 ) -> tuple[FloatArray, FloatArray]:
        """The Kalman correction ``x + K y``, ``K = Pxz S^-1``, and its posterior covariance."""
        K = np.linalg.solve(inn.S.T, inn.Pxz.T).T  # K = Pxz S^-1
        if self.bias.consider and self.bias.m:
            # Schmidt: the biases are considered, never corrected; the posterior of any gain
            K[self.nk:] = 0.0
            Pxz = inn.Pxz
            post = P - K @ Pxz.T - Pxz @ K.T + K @ inn.S @ K.T
            return state_add(x, K @ y), make_pd(post)
        return state_add(x, K @ y), make_pd(self._posterior_cov(P, K, inn))

    # -- the full state's model: the target's process, then the pose biases -----------------
    def f_full(self, X: FloatArray, dt: float) -> FloatArray:
        """Mean motion of full states, ``(n,)`` or ``(n, N)``: the process model on the target
        part, ``phi b`` on the biases."""
        kin = np.asarray(self.process.f(X[:self.nk], dt), dtype=float)
        if not self.bias.m:
            return kin
        b = self.bias.phi(dt).reshape((-1,) + (1,) * (X.ndim - 1)) * X[self.nk:]
        return np.concatenate([kin, b])

    def Q_full(self, x: FloatArray, dt: float) -> FloatArray:
        """Process noise of the full state over ``dt``."""
        Q = self.process.Q(x[:self.nk], dt)
        return block_diag2(Q, self.bias.Q(dt)) if self.bias.m else Q

    # -- hooks ----------------------------------------------------------------------------
    def _predict(self, mean: FloatArray, cov: FloatArray, dt: float
                 ) -> tuple[FloatArray, FloatArray]:
        raise NotImplementedError

    def _innovation(self, mean: FloatArray, cov: FloatArray, pose: Pose) -> _Innovation | None:
        raise NotImplementedError

    def _posterior_cov(self, cov: FloatArray, K: FloatArray, inn: _Innovation) -> FloatArray:
        return cov - K @ inn.S @ K.T
