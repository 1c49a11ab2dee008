"""Process, measurement and detection models of the target estimator (Sun & Pack §VI).

* Process: the paper's target model (:func:`boresight.target.model.target_derivative`) with
  the unknown inputs set to zero, ``u1 = u2 = 0`` (§VI), and treated as white noise of
  intensities ``q_accel`` (on ``u1``, the acceleration) and ``q_turn`` (on ``u2``, the turn
  rate) for the covariance.
* Measurement: the pinhole pixel coordinates of the target on the plane ``p_d = down`` seen
  from the aircraft pose (:func:`boresight.camera.project_to_pixels`, eqs. 7-9), with
  ``sigma_px`` pixel noise and the navigation error of the reported pose, either carried as
  Gauss-Markov bias states (:class:`PoseBiasStates`) or folded into ``R``. Written once for
  numpy and CasADi.

What the camera actually delivers (misses, clutter, cover, a noisy pose) is the simulated
world's side: :mod:`boresight.sensor`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from boresight._backend import is_symbolic, split, vector
from boresight.camera import Camera, Mount, PoseErrorModel, project_to_pixels
from boresight.estimation.base import HEADING, MEAS_DIM, STATE_DIM, FloatArray, Pose
from boresight.frames import R_bv, R_cg
from boresight.target.model import predict_constant_velocity, target_derivative, wrap_angle

__all__ = ["propagate", "ProcessModel", "PixelMeasurementModel", "PoseBiasStates",
           "simulate_target"]


# --------------------------------------------------------------------------- process model
def propagate(x: Any, dt: float, u: Any = (0.0, 0.0)) -> Any:
    """One RK4 step of the §VI target model :func:`target_derivative` over ``dt`` [s].

    With ``u = 0`` (the filter's assumption) speed and heading are constant, all four RK4
    stages coincide and the step is the exact straight-line solution
    ``pn += v cos(psi) dt, pe += v sin(psi) dt``. Numpy ``(4,)``/``(4, N)`` or CasADi input.
    """
    u = vector(*u) if isinstance(u, tuple | list) else u
    k1 = target_derivative(x, u)
    k2 = target_derivative(x + 0.5 * dt * k1, u)
    k3 = target_derivative(x + 0.5 * dt * k2, u)
    k4 = target_derivative(x + dt * k3, u)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@functools.lru_cache(maxsize=1)
def _casadi_process():
    import casadi as ca

    x = ca.SX.sym("x", STATE_DIM)
    dt = ca.SX.sym("dt")
    fx = predict_constant_velocity(x, dt)
    return ca.Function("F", [x, dt], [ca.jacobian(fx, x)])


@dataclass(frozen=True)
class ProcessModel:
    """Discrete target motion with process noise (paper §VI target model).

    Parameters
    ----------
    q_accel : float, default 0.5
        Power spectral density of the white acceleration ``u1`` [m^2/s^3].
    q_turn : float, default 0.01
        Power spectral density of the white turn rate ``u2`` [rad^2/s^3].

    Notes
    -----
    Linearised about the ``u = 0`` motion, ``dx = A dx + G w`` with ``G = [0; I2]`` and
    ``A = [[0, B], [0, 0]]``, ``B = [[cos psi, -v sin psi], [sin psi, v cos psi]]``. ``A`` is
    nilpotent (``A^2 = 0``), so ``e^{A t} = I + A t`` and the Van Loan integral
    ``Q = int_0^dt e^{A s} G Qc G^T e^{A^T s} ds`` has the closed form

    ``Q = [[dt^3/3 B Qc B^T, dt^2/2 B Qc], [dt^2/2 Qc B^T, dt Qc]]``, ``Qc = diag(q_accel,
    q_turn)``,

    exact for the linearisation (evaluated at the state at the start of the step).
    """

    q_accel: float = 0.5
    q_turn: float = 0.01

    def __post_init__(self) -> None:
        if self.q_accel < 0.0 or self.q_turn < 0.0:
            raise ValueError("process noise intensities must be >= 0")

    def f(self, x: Any, dt: float) -> Any:
        """Mean propagation ``x(t + dt)`` with ``u = 0``: constant speed and heading
        (:func:`~boresight.target.model.predict_constant_velocity`)."""
        return predict_constant_velocity(x, dt)

    def F(self, x: ArrayLike, dt: float) -> FloatArray:
        """Analytic Jacobian ``df/dx`` of :meth:`f`, shape ``(4, 4)``."""
        _, _, v, psi = (float(c) for c in x)
        c, s = math.cos(psi), math.sin(psi)
        return np.array([[1.0, 0.0, c * dt, -v * s * dt],
                         [0.0, 1.0, s * dt, v * c * dt],
                         [0.0, 0.0, 1.0, 0.0],
                         [0.0, 0.0, 0.0, 1.0]])

    def F_casadi(self, x: ArrayLike, dt: float) -> FloatArray:
        """``df/dx`` by CasADi automatic differentiation of the same :func:`propagate`."""
        return np.array(_casadi_process()(np.asarray(x, float), float(dt)), dtype=float)

    def Qc(self) -> FloatArray:
        """Continuous noise intensity ``diag(q_accel, q_turn)`` on ``(u1, u2)``."""
        return np.diag([self.q_accel, self.q_turn])

    def Q(self, x: ArrayLike, dt: float) -> FloatArray:
        """Discrete process-noise covariance over ``dt`` (closed-form Van Loan, see Notes)."""
        _, _, v, psi = (float(c) for c in x)
        c, s = math.cos(psi), math.sin(psi)
        B = np.array([[c, -v * s], [s, v * c]])
        Qc = self.Qc()
        Q = np.empty((4, 4))
        Q[:2, :2] = dt ** 3 / 3.0 * B @ Qc @ B.T
        Q[:2, 2:] = off = dt ** 2 / 2.0 * B @ Qc
        Q[2:, :2] = off.T
        Q[2:, 2:] = dt * Qc
        return 0.5 * (Q + Q.T)


def simulate_target(x0: ArrayLike, dt: float, n_steps: int, process: ProcessModel,
                    rng: np.random.Generator, substeps: int = 10) -> FloatArray:
    """Truth trajectory of the §VI target model driven by the process noise of ``process``.

    On each substep ``h = dt / substeps`` the inputs are held at ``u1 ~ N(0, q_accel / h)``,
    ``u2 ~ N(0, q_turn / h)`` (discretised white noise) and :func:`target_derivative` is
    integrated with RK4, so the filter's noise model matches the truth to first order.

    Parameters
    ----------
    x0 : array_like, shape (4,) or (M, 4)
        Initial state(s); M independent targets are simulated at once.

    Returns
    -------
    numpy.ndarray
        States at ``0, dt, ..., n_steps dt``: shape ``(n_steps + 1, 4)`` or
        ``(n_steps + 1, M, 4)``, heading wrapped.
    """
    h = dt / substeps
    x = np.array(x0, dtype=float)
    single = x.ndim == 1
    x = np.atleast_2d(x).T  # (4, M)
    sd = np.sqrt([[process.q_accel / h], [process.q_turn / h]])
    out = [x.T.copy()]
    for _ in range(n_steps):
        for _ in range(substeps):
            x = propagate(x, h, sd * rng.standard_normal(sd.shape[:1] + x.shape[1:]))
        x[HEADING] = wrap_angle(x[HEADING])
        out.append(x.T.copy())
    X = np.array(out)
    return X[:, 0, :] if single else X


# ----------------------------------------------------------------------- measurement model
@functools.lru_cache(maxsize=32)
def _casadi_measurement(mount: Mount, focal_px: float, cx: float, cy: float, down: float):
    import casadi as ca

    x = ca.SX.sym("x", STATE_DIM)
    p = ca.SX.sym("p_ned", 3)
    att = ca.SX.sym("att", 3)
    uv = project_to_pixels(p, [att[0], att[1], att[2]], ca.vertcat(x[0], x[1], down), mount,
                           focal_px, cx, cy)
    pose = ca.vertcat(p, att)
    return ca.Function("h", [x, p, att], [uv, ca.jacobian(uv, x), ca.jacobian(uv, pose)])


@dataclass(frozen=True)
class PoseBiasStates:
    """The navigation error's Gauss-Markov biases the filter carries as states: the axes of
    ``errors`` with a non-zero bias (``axes``, indices into ``(n, e, d, roll, pitch, yaw)``).

    ``b(t + dt) = phi b(t) + w``, ``phi = exp(-dt / tau)``, ``Var w = sigma^2 (1 - phi^2)``; prior
    ``N(0, sigma^2)`` (the stationary distribution the world starts in). ``consider``: the
    biases are propagated and keep their correlation with the target, but the update never
    corrects them (a Schmidt-Kalman "consider" filter).
    """

    errors: PoseErrorModel | None = None
    axes: tuple[int, ...] = ()
    consider: bool = False

    @property
    def m(self) -> int:
        return len(self.axes)

    def _sel(self, v: Any) -> FloatArray:
        return np.asarray(v, dtype=float)[list(self.axes)]

    def phi(self, dt: float) -> FloatArray:
        assert self.errors is not None or not self.axes
        return self._sel(self.errors.bias_correlation(dt)) if self.axes else np.zeros(0)

    def P0(self) -> FloatArray:
        return np.diag(self._sel(self.errors.bias_sigma) ** 2) if self.axes else np.zeros((0, 0))

    def Q(self, dt: float) -> FloatArray:
        if not self.axes:
            return np.zeros((0, 0))
        return np.diag(self._sel(self.errors.bias_sigma) ** 2 * (1.0 - self.phi(dt) ** 2))


@dataclass(frozen=True)
class PixelMeasurementModel:
    """Pixel coordinates of the target in the strapdown camera (eqs. 7-9, §VI).

    Parameters
    ----------
    camera : Camera
        Mount angles and intrinsics.
    sigma_px : float, default 2.0
        Standard deviation of the pixel noise [px], per axis.
    down : float, default 0.0
        Down coordinate of the target plane [m] (0 is the ground).
    pose_errors : PoseErrorModel, optional
        Statistics of the navigation error of the reported pose, as the filter is told them.
    pose_bias : {"consider", "states", "inflate"}, default "consider"
        How the filter accounts for the error's slowly varying (Gauss-Markov) part: as states
        it carries alongside the target (:class:`PoseBiasStates`; ``R`` then holds the white
        part only) and either only considers (Schmidt: propagated and correlated with the
        target, never corrected; the default, measured the most consistent) or estimates
        (``states``), or by inflating ``R`` with the error's total variance as if it were
        white (``inflate``: inconsistent for correlated errors, kept for comparison).

    Notes
    -----
    The pose error enters ``R`` linearised: ``R = sigma_px^2 I + J diag(s^2) J^T`` with
    ``J = dh/d(pose)`` (CasADi's derivative of the same projection) and ``s^2`` the white
    variance (``states``) or the total, bias plus white (``inflate``).
    """

    camera: Camera
    sigma_px: float = 2.0
    down: float = 0.0
    pose_errors: PoseErrorModel | None = None
    pose_bias: str = "consider"

    def __post_init__(self) -> None:
        if self.pose_bias not in ("states", "consider", "inflate"):
            raise ValueError(f"pose_bias must be 'states', 'consider' or 'inflate', got "
                             f"{self.pose_bias!r}")

    @property
    def _cam_args(self) -> tuple[float, ...]:
        c = self.camera
        cx, cy = c.principal_point
        return (c.mount, float(c.focal_px), float(cx), float(cy), float(self.down))

    def bias_states(self) -> PoseBiasStates:
        """The pose biases a filter with this model carries as states (none unless
        ``pose_bias == "states"`` and the error has a bias)."""
        e = self.pose_errors
        if e is None or self.pose_bias == "inflate":
            return PoseBiasStates()
        return PoseBiasStates(e, tuple(i for i, s in enumerate(e.bias_sigma) if s > 0.0),
                              consider=self.pose_bias == "consider")

    def pixels(self, x: Any, p_uav_ned: Any, attitude: Any) -> Any:
        """``h(x)``: pixel ``(u, v)`` of the target state ``x`` (only pn, pe enter).

        Backend-generic (any of ``x``, ``p_uav_ned``, ``attitude`` may be CasADi symbols).
        Numpy: ``(4,)`` -> ``(2,)`` or ``None`` behind the camera; ``(4, N)`` -> ``(2, N)``
        with NaN behind it.
        """
        pn, pe, _, _ = split(x, 4)
        if is_symbolic(pn, pe):
            p_t = vector(pn, pe, self.down)
        else:
            p_t = np.stack(np.broadcast_arrays(pn, pe, np.full(np.shape(pn), self.down)))
        mount, f, cx, cy, _ = self._cam_args
        return project_to_pixels(p_uav_ned, attitude, p_t, mount, f, cx, cy)

    def h(self, x: Any, pose: Pose) -> Any:
        """:meth:`pixels` at a :class:`Pose`."""
        return self.pixels(x, pose.p_ned, pose.attitude)

    def corrected(self, pose: Pose, x_full: FloatArray, nk: int, bias: PoseBiasStates) -> Pose:
        """The reported ``pose`` corrected by the bias states of the full state ``x_full``."""
        if not bias.m:
            return pose
        corr = np.zeros(6)
        corr[list(bias.axes)] = x_full[nk:]
        return Pose(pose.p_ned - corr[:3], pose.attitude - corr[3:])

    def h_full(self, X: FloatArray, pose: Pose, nk: int, bias: PoseBiasStates) -> Any:
        """:meth:`pixels` of full filter states ``X`` (``(n,)`` or ``(n, N)``: target part of
        length ``nk``, then ``bias``) seen from the reported ``pose`` corrected by the bias
        states, ``pose - b``."""
        X = np.asarray(X, dtype=float)
        if not bias.m:
            return self.h(X[:STATE_DIM], pose)
        corr = np.zeros((6,) + X.shape[1:])
        corr[list(bias.axes)] = X[nk:]
        shape = (3,) + (1,) * (X.ndim - 1)
        p = pose.p_ned.reshape(shape) - corr[:3]
        att = pose.attitude.reshape(shape) - corr[3:]
        return self.pixels(X[:STATE_DIM], p, [att[0], att[1], att[2]])

    def H(self, x: ArrayLike, pose: Pose) -> FloatArray:
        """Analytic Jacobian ``dh/dx``, shape ``(2, 4)``: ``d(u,v)/dp_c R_cv^T[:, :2]``."""
        R_cv = (np.asarray(R_bv(*pose.attitude)) @ np.asarray(self.camera.mount.R_gb())
                @ np.asarray(R_cg()))
        x = np.asarray(x, dtype=float)
        d = np.array([x[0], x[1], self.down]) - pose.p_ned
        xc, yc, zc = R_cv.T @ d
        f = self.camera.focal_px
        J_pc = f / zc * np.array([[1.0, 0.0, -xc / zc], [0.0, 1.0, -yc / zc]])
        H = np.zeros((MEAS_DIM, STATE_DIM))
        H[:, :2] = J_pc @ R_cv.T[:, :2]
        return H

    def H_casadi(self, x: ArrayLike, pose: Pose) -> FloatArray:
        """``dh/dx`` by CasADi automatic differentiation of the same projection."""
        fn = _casadi_measurement(*self._cam_args)
        return np.array(fn(np.asarray(x, float)[:STATE_DIM], pose.p_ned, pose.attitude)[1],
                        dtype=float)

    def pose_jacobian(self, x: ArrayLike, pose: Pose) -> FloatArray:
        """``dh/d(p_ned, attitude)``, shape ``(2, 6)``, by CasADi differentiation."""
        fn = _casadi_measurement(*self._cam_args)
        return np.array(fn(np.asarray(x, float)[:STATE_DIM], pose.p_ned, pose.attitude)[2],
                        dtype=float)

    def R(self, x: ArrayLike, pose: Pose) -> FloatArray:
        """Measurement noise covariance ``(2, 2)``: pixel noise and the linearised pose error
        (class Notes)."""
        R = self.sigma_px ** 2 * np.eye(MEAS_DIM)
        e = self.pose_errors
        if e is not None and not e.is_zero:
            var = np.asarray(e.white_sigma) ** 2 if self.pose_bias != "inflate" \
                else e.total_variance()
            if np.any(var > 0.0):
                J = self.pose_jacobian(x, pose)
                R = R + (J * var) @ J.T
        return R

    def back_project(self, z: ArrayLike, pose: Pose) -> FloatArray | None:
        """Ground point ``(pn, pe)`` on the plane ``down`` seen at pixel ``z`` (for starting a
        filter on the first detection); ``None`` if the ray does not hit the plane ahead."""
        c = self.camera
        cx, cy = c.principal_point
        ray_c = np.array([(z[0] - cx) / c.focal_px, (z[1] - cy) / c.focal_px, 1.0])
        R_cv = (np.asarray(R_bv(*pose.attitude)) @ np.asarray(c.mount.R_gb())
                @ np.asarray(R_cg()))
        ray = R_cv @ ray_c
        dz = self.down - pose.p_ned[2]
        if ray[2] * dz <= 1e-12:
            return None
        s = dz / ray[2]
        return pose.p_ned[:2] + s * ray[:2]
