"""Motion modes of the interacting-multiple-model filter (:mod:`boresight.estimation.imm`): the
paper's §VI target model driving straight, manoeuvring, or stopped.

All modes share the state ``x = (pn, pe, v, psi, kappa, a)`` [m, m, m/s, rad, 1/m, m/s^2]: the
paper's four, the path curvature ``kappa`` and the acceleration ``a``, so that the IMM can mix
them. The inputs of the paper's model (:func:`~boresight.target.model.target_derivative`) are
then ``u1 = a`` and ``u2 = v kappa``: a vehicle turns by steering, and its heading changes only
while it moves, so a stopped target keeps its heading. Each mode is a process model as the
filters take it (``dim``, ``f``, ``Q``, ``lift``):

* :class:`ConstantVelocityMode`: the paper's model, ``u1 = u2 = 0`` plus white noise
  (:class:`~boresight.estimation.models.ProcessModel`; the heading noise scales with ``v^2``,
  white curvature), curvature and acceleration set to 0;
* :class:`ManoeuvreMode`: curvature and acceleration are first-order Gauss-Markov (Singer)
  processes, held over a step and decaying with time constants ``tau_kappa_s``,
  ``tau_accel_s``: a car turning at a corner, braking or pulling away, a weaving target; a
  forecast over a long horizon goes back to straight and steady instead of circling or
  reversing;
* :class:`StoppedMode`: the target stands still (speed, curvature and acceleration 0), its
  position creeping by a little white noise.

The speed of the mean motion never goes below 0 (a braking target stops).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from boresight.estimation.base import STATE_DIM, FloatArray
from boresight.estimation.linalg import block_diag2
from boresight.estimation.models import ProcessModel
from boresight.target.model import predict_constant_velocity, target_derivative

__all__ = ["MODE_DIM", "ConstantVelocityMode", "ManoeuvreMode", "StoppedMode", "van_loan"]

MODE_DIM = 6  #: (pn, pe, v, psi, kappa, a)
KAPPA, ACCEL = 4, 5
_MAX_SUBSTEP_S = 0.1


def van_loan(A: FloatArray, GQG: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """``(Phi, Q)`` of ``dx = A x dt + G dw`` over ``dt``: ``Phi = expm(A dt)``,
    ``Q = int_0^dt Phi(s) G Qc G^T Phi(s)^T ds`` (Van Loan's block exponential)."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = GQG
    M[n:, n:] = A.T
    E = scipy.linalg.expm(M * dt)
    Phi = E[n:, n:].T
    Q = Phi @ E[:n, n:]
    return Phi, 0.5 * (Q + Q.T)


def _lift(mean: ArrayLike, cov: ArrayLike, sigma_kappa: float, sigma_accel: float
          ) -> tuple[FloatArray, FloatArray]:
    """A 4-state ``(mean, cov)`` with curvature and acceleration appended at 0."""
    m = np.r_[np.asarray(mean, dtype=float).reshape(STATE_DIM), 0.0, 0.0]
    return m, block_diag2(cov, np.diag([sigma_kappa ** 2, sigma_accel ** 2]))


@dataclass(frozen=True)
class ConstantVelocityMode:
    """Straight at constant speed: the paper's model (:class:`ProcessModel`'s mean and noise on
    the first four states, with heading noise ``q_curvature v^2``: white curvature), curvature
    and acceleration reset to 0 with standard deviations ``sigma_kappa`` [1/m] and
    ``sigma_accel`` [m/s^2] (what a manoeuvre would start from, not used here)."""

    q_accel: float = 0.02
    q_curvature: float = 1e-5
    sigma_kappa: float = 0.02
    sigma_accel: float = 1.5
    name: str = "cv"
    dim: int = MODE_DIM

    def f(self, x: ArrayLike, dt: float) -> FloatArray:
        x = np.asarray(x, dtype=float)
        top = np.asarray(predict_constant_velocity(x[:STATE_DIM], dt), dtype=float)
        return np.concatenate([top, 0.0 * x[KAPPA:]])

    def Q(self, x: ArrayLike, dt: float) -> FloatArray:
        x = np.asarray(x, dtype=float)
        q_turn = self.q_curvature * float(x[2]) ** 2
        Q4 = ProcessModel(self.q_accel, q_turn).Q(x[:STATE_DIM], dt)
        return block_diag2(Q4, np.diag([self.sigma_kappa ** 2, self.sigma_accel ** 2]))

    def lift(self, mean: ArrayLike, cov: ArrayLike) -> tuple[FloatArray, FloatArray]:
        return _lift(mean, cov, self.sigma_kappa, self.sigma_accel)


@dataclass(frozen=True)
class ManoeuvreMode:
    """Steering and accelerating: ``u1 = a``, ``u2 = v kappa`` in the paper's model, with
    ``dkappa = -kappa / tau_kappa_s dt + dw_kappa`` and ``da = -a / tau_accel_s dt + dw_a``
    (Singer), white noise of intensities ``q_kappa`` [1/(m^2 s)] and ``q_jerk`` [m^2/s^5], plus
    a little white noise on the speed ``q_accel`` [m^2/s^3] and heading ``q_turn`` [rad^2/s].

    Notes
    -----
    The mean is integrated with RK4 of :func:`~boresight.target.model.target_derivative` (steps
    of at most 0.1 s), the inputs decaying between steps, the speed kept >= 0. The noise
    covariance is the Van Loan integral of the model linearised at the state (:func:`van_loan`).
    """

    q_accel: float = 0.02
    q_turn: float = 1e-5
    q_kappa: float = 0.01
    q_jerk: float = 2.0
    tau_kappa_s: float = 3.0
    tau_accel_s: float = 4.0
    sigma_kappa0: float = 0.02
    sigma_accel0: float = 1.0
    name: str = "manoeuvre"
    dim: int = MODE_DIM

    def f(self, x: ArrayLike, dt: float) -> FloatArray:
        y = np.array(x, dtype=float)
        n = max(1, int(math.ceil(dt / _MAX_SUBSTEP_S - 1e-9)))
        h = dt / n
        dk, da = math.exp(-h / self.tau_kappa_s), math.exp(-h / self.tau_accel_s)

        def deriv(s: FloatArray) -> FloatArray:
            d4 = target_derivative(s[:STATE_DIM], (s[ACCEL], s[2] * s[KAPPA]))
            return np.concatenate([np.asarray(d4, dtype=float), 0.0 * s[KAPPA:]])

        for _ in range(n):
            k1 = deriv(y)
            k2 = deriv(y + 0.5 * h * k1)
            k3 = deriv(y + 0.5 * h * k2)
            k4 = deriv(y + h * k3)
            y = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            y[2] = np.maximum(y[2], 0.0)
            y[KAPPA] *= dk
            y[ACCEL] *= da
        return y

    def A(self, x: ArrayLike) -> FloatArray:
        """The linearised continuous dynamics at ``x``."""
        _, _, v, psi, kappa, _ = (float(c) for c in np.asarray(x, dtype=float)[:MODE_DIM])
        A = np.zeros((MODE_DIM, MODE_DIM))
        A[0, 2], A[0, 3] = math.cos(psi), -v * math.sin(psi)
        A[1, 2], A[1, 3] = math.sin(psi), v * math.cos(psi)
        A[2, ACCEL] = 1.0
        A[3, 2], A[3, KAPPA] = kappa, v
        A[KAPPA, KAPPA] = -1.0 / self.tau_kappa_s
        A[ACCEL, ACCEL] = -1.0 / self.tau_accel_s
        return A

    def Q(self, x: ArrayLike, dt: float) -> FloatArray:
        GQG = np.diag([0.0, 0.0, self.q_accel, self.q_turn, self.q_kappa, self.q_jerk])
        return van_loan(self.A(x), GQG, dt)[1]

    def lift(self, mean: ArrayLike, cov: ArrayLike) -> tuple[FloatArray, FloatArray]:
        return _lift(mean, cov, self.sigma_kappa0, self.sigma_accel0)


@dataclass(frozen=True)
class StoppedMode:
    """Standing still: speed 0 (standard deviation ``sigma_speed`` [m/s]), heading kept (white
    noise ``q_turn`` [rad^2/s]), position creeping by white noise of intensity ``q_pos``
    [m^2/s]; curvature and acceleration reset to 0 with ``sigma_kappa``, ``sigma_accel`` (what
    a start would begin from)."""

    q_pos: float = 0.01
    sigma_speed: float = 0.05
    q_turn: float = 1e-6
    sigma_kappa: float = 0.02
    sigma_accel: float = 1.5
    name: str = "stop"
    dim: int = MODE_DIM

    def f(self, x: ArrayLike, dt: float) -> FloatArray:
        x = np.asarray(x, dtype=float)
        keep = np.array([1.0, 1.0, 0.0, 1.0, 0.0, 0.0]).reshape((-1,) + (1,) * (x.ndim - 1))
        return keep * x

    def Q(self, x: ArrayLike, dt: float) -> FloatArray:
        return np.diag([self.q_pos * dt, self.q_pos * dt, self.sigma_speed ** 2,
                        self.q_turn * dt, self.sigma_kappa ** 2, self.sigma_accel ** 2])

    def lift(self, mean: ArrayLike, cov: ArrayLike) -> tuple[FloatArray, FloatArray]:
        return _lift(mean, cov, self.sigma_kappa, self.sigma_accel)
