"""The paper's 3-D, 6-DOF rigid-body aircraft model (Sun & Pack eqs. 1-4), its flight envelope
and the plant integrator.

State ``x = (pn, pe, pd, u, v, w, phi, theta, psi, p, q, r)``: NED position [m], body velocity
[m/s], roll/pitch/yaw [rad], body rates [rad/s]. Inputs: the **total** applied body force
``f_body = (fx, fy, fz)`` [N] (eq. 2's sum; gravity is added by the caller, see
:func:`gravity_body`) and body moments ``m_body = (l, m, n)`` [N m] (eq. 4's u_l, u_m, u_n).

:func:`rigid_body_derivative` is the single definition used by the simulator (numpy), and by
the planner (CasADi symbols).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from boresight._backend import asin, atan2, cos, sin, split, sqrt, vector
from boresight.frames import R_bv, euler_rates

__all__ = [
    "STATE_NAMES", "STATE_UNITS", "AircraftParams", "Envelope", "rigid_body_derivative",
    "gravity_body", "dynamics", "rk4_step", "airspeed", "angle_of_attack", "sideslip",
    "ned_velocity", "level_state", "rk4", "air_relative", "ground_relative",
]

STATE_NAMES = ("pn", "pe", "pd", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r")
STATE_UNITS = ("m", "m", "m", "m/s", "m/s", "m/s", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s")


@dataclass(frozen=True)
class AircraftParams:
    """Mass and inertia of a rigid aircraft.

    Parameters
    ----------
    mass : kg.  Jx, Jy, Jz, Jxz : kg m^2 (body-frame inertia, xz-symmetric airframe).
    gravity : m/s^2.
    """

    mass: float
    Jx: float
    Jy: float
    Jz: float
    Jxz: float
    gravity: float = 9.81

    @classmethod
    def aerosonde(cls) -> AircraftParams:
        """Aerosonde UAV (Beard & McLain, *Small Unmanned Aircraft*; 13.5 kg edition).

        Some editions give m = 11 kg; pass ``mass=11.0`` to :func:`dataclasses.replace` for those.
        """
        return cls(mass=13.5, Jx=0.8244, Jy=1.135, Jz=1.759, Jxz=0.1204, gravity=9.81)

    @property
    def Gamma(self) -> float:
        """Gamma = Jx Jz - Jxz^2 (eq. 4)."""
        return self.Jx * self.Jz - self.Jxz**2

    @property
    def gammas(self) -> tuple[float, float, float, float, float, float, float, float]:
        """Gamma_1 ... Gamma_8 of eq. 4."""
        Jx, Jy, Jz, Jxz, G = self.Jx, self.Jy, self.Jz, self.Jxz, self.Gamma
        return (
            Jxz * (Jx - Jy + Jz) / G,
            (Jz * (Jz - Jy) + Jxz**2) / G,
            Jz / G,
            Jxz / G,
            (Jz - Jx) / Jy,
            Jxz / Jy,
            ((Jx - Jy) * Jx + Jxz**2) / G,
            Jx / G,
        )

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def gravity_body(phi: Any, theta: Any, mass: float, g: float) -> Any:
    """Gravity force m g expressed in the body frame: ``R_bv^T (0, 0, m g)``."""
    mg = mass * g
    return vector(-mg * sin(theta), mg * cos(theta) * sin(phi), mg * cos(theta) * cos(phi))


def rigid_body_derivative(x: Any, f_body: Any, m_body: Any, params: AircraftParams,
                          wind_ned: Any = None) -> Any:
    """Time derivative of the 12-state rigid body, paper eqs. 1-4, exactly as printed.

    With ``wind_ned`` the model is in **air-relative form**: ``(u, v, w)`` is the velocity
    relative to the air mass in body axes and eq. 1 becomes ``p_dot = R_bv (u, v, w) + wind``
    (a steady, uniform wind: eqs. 2-4 are unchanged, since ``d/dt (R_bv^T wind) = -omega x
    R_bv^T wind`` cancels in eq. 2). Without it (or at zero wind) this is eq. 1 as printed.

    Parameters
    ----------
    x : state ``(pn, pe, pd, u, v, w, phi, theta, psi, p, q, r)``; numpy shape (12,) or
        (12, N), or a CasADi 12x1 symbol.
    f_body : total body force ``(fx, fy, fz)`` [N] of eq. 2, gravity included.
    m_body : body moments ``(l, m, n)`` [N m] of eq. 4.
    params : mass and inertia.
    wind_ned : steady wind ``(w_n, w_e, w_d)`` [m/s] (numbers or symbols), or None.

    Returns
    -------
    The 12 derivatives, same kind as the input.
    """
    _, _, _, u, v, w, phi, theta, psi, p, q, r = split(x, 12)
    fx, fy, fz = split(f_body, 3)
    ml, mm, mn = split(m_body, 3)
    G1, G2, G3, G4, G5, G6, G7, G8 = params.gammas
    m = params.mass

    # eq. 1: NED velocity = R_bv (u, v, w)
    cph, sph, cth, sth, cps, sps = cos(phi), sin(phi), cos(theta), sin(theta), cos(psi), sin(psi)
    pn_dot = cth * cps * u + (sph * sth * cps - cph * sps) * v + (cph * sth * cps + sph * sps) * w
    pe_dot = cth * sps * u + (sph * sth * sps + cph * cps) * v + (cph * sth * sps - sph * cps) * w
    pd_dot = -sth * u + sph * cth * v + cph * cth * w
    if wind_ned is not None:      # air-relative form: the air mass carries the aircraft
        pn_dot, pe_dot, pd_dot = (pn_dot + wind_ned[0], pe_dot + wind_ned[1],
                                  pd_dot + wind_ned[2])
    # eq. 2: body-frame acceleration
    u_dot = r * v - q * w + fx / m
    v_dot = p * w - r * u + fy / m
    w_dot = q * u - p * v + fz / m
    # eq. 3: Euler kinematics
    eul = euler_rates(phi, theta, p, q, r)
    # eq. 4: rotational dynamics
    p_dot = G1 * p * q - G2 * q * r + G3 * ml + G4 * mn
    q_dot = G5 * p * r - G6 * (p**2 - r**2) + mm / params.Jy
    r_dot = G7 * p * q - G1 * q * r + G4 * ml + G8 * mn
    return vector(pn_dot, pe_dot, pd_dot, u_dot, v_dot, w_dot,
                  eul[0], eul[1], eul[2], p_dot, q_dot, r_dot)


def dynamics(x: Any, u: Any, params: AircraftParams, wind_ned: Any = None) -> Any:
    """Plant derivative for the control ``u = (fx, fy, fz, l, m, n)`` of non-gravitational body
    forces and moments: eqs. 1-4 with eq. 2's force sum = ``u[:3]`` + gravity (body frame);
    air-relative with a steady ``wind_ned`` (see :func:`rigid_body_derivative`).

    This is the model both the simulator and the planner integrate.
    """
    g_b = gravity_body(x[6], x[7], params.mass, params.gravity)
    f = vector(u[0] + g_b[0], u[1] + g_b[1], u[2] + g_b[2])
    return rigid_body_derivative(x, f, vector(u[3], u[4], u[5]), params, wind_ned)


def rk4(f: Any, x: Any, dt: Any) -> Any:
    """One classical Runge-Kutta step of ``x_dot = f(x)`` (numpy or CasADi)."""
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_step(x: Any, u: Any, params: AircraftParams, dt: float, wind_ned: Any = None) -> Any:
    """One RK4 step of :func:`dynamics` with ``u`` (and the wind) held over the step.

    Works for numpy and for CasADi symbols (the planner's integrator is this function).
    """
    return rk4(lambda z: dynamics(z, u, params, wind_ned), x, dt)


def air_relative(x: np.ndarray, wind_ned: np.ndarray) -> np.ndarray:
    """A state with its body velocity made relative to the air: ``(u, v, w) - R_bv^T wind``.

    Plants carry the inertial (ground) velocity in body axes, as eq. 1 prints it; airspeed,
    angle of attack, sideslip -- and the planner's air-relative model -- use this one.
    ``x`` (12,) or (12, N), ``wind_ned`` (3,) or (3, N).
    """
    x = np.array(x, dtype=float)
    R = R_bv(x[6], x[7], x[8])
    w = np.asarray(wind_ned, dtype=float)
    x[3:6] = x[3:6] - np.einsum("ji...,j...->i...", R, w)
    return x


def ground_relative(x: np.ndarray, wind_ned: np.ndarray) -> np.ndarray:
    """The inverse of :func:`air_relative`: a state whose body velocity is relative to the air
    made inertial again, ``(u, v, w) + R_bv^T wind`` (a start flown in the air mass)."""
    return air_relative(x, -np.asarray(wind_ned, dtype=float))


def level_state(north: float, east: float, altitude: float, airspeed: float, heading: float,
                roll: float = 0.0, pitch: float = 0.0) -> np.ndarray:
    """A 12-state start: flying along the body x axis at ``airspeed`` [m/s], no body rates."""
    return np.array([north, east, -altitude, airspeed, 0.0, 0.0, roll, pitch, heading,
                     0.0, 0.0, 0.0])


def airspeed(x: Any) -> Any:
    """Airspeed |(u, v, w)| [m/s] (no wind: body velocity is air-relative)."""
    return sqrt(x[3] ** 2 + x[4] ** 2 + x[5] ** 2)


def angle_of_attack(x: Any) -> Any:
    """Angle of attack alpha = atan2(w, u) [rad]."""
    return atan2(x[5], x[3])


def sideslip(x: Any) -> Any:
    """Sideslip beta = asin(v / Va) [rad]."""
    return asin(x[4] / airspeed(x))


def ned_velocity(x: np.ndarray) -> np.ndarray:
    """Inertial NED velocity of a numpy state (eq. 1), shape (3,) or (3, N)."""
    x = np.asarray(x, dtype=float)
    R = R_bv(x[6], x[7], x[8])
    return np.einsum("ij...,j...->i...", R, x[3:6])


@dataclass(frozen=True)
class Envelope:
    """Flight envelope, SI units and radians. Forces are the **non-gravitational** body forces
    (thrust, lift, drag, side force); ``fz`` negative is lift.

    Defaults suit the Aerosonde (13.5 kg) with a conservative small-UAV envelope.
    """

    airspeed_min: float = 15.0
    airspeed_max: float = 32.0
    roll_max: float = float(np.deg2rad(45.0))
    pitch_max: float = float(np.deg2rad(30.0))
    alpha_min: float = float(np.deg2rad(-5.0))
    alpha_max: float = float(np.deg2rad(12.0))
    beta_max: float = float(np.deg2rad(5.0))
    p_max: float = float(np.deg2rad(120.0))
    q_max: float = float(np.deg2rad(60.0))
    r_max: float = float(np.deg2rad(60.0))
    altitude_min: float = 40.0
    altitude_max: float = 300.0
    fx_min: float = -40.0
    fx_max: float = 60.0
    fy_max: float = 25.0
    fz_min: float = -400.0
    fz_max: float = 60.0
    l_max: float = 6.0
    m_max: float = 6.0
    n_max: float = 4.0

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    # --- checking ---------------------------------------------------------------------------
    def excess(self, x: np.ndarray, f_aero: np.ndarray | None = None,
               m_body: np.ndarray | None = None) -> dict[str, float]:
        """Largest excess over each limit along a trajectory (0.0 where within limits).

        Parameters
        ----------
        x : states, shape (12,) or (12, N).
        f_aero, m_body : non-gravitational body forces and moments, shape (3,) or (3, N).

        Returns
        -------
        dict keyed ``<limit>_<unit>``; angles and rates in degrees (deg, deg/s), the rest SI.
        """
        x = np.asarray(x, dtype=float).reshape(12, -1)
        va = np.sqrt(np.sum(x[3:6] ** 2, axis=0))
        alpha = np.arctan2(x[5], x[3])
        beta = np.arcsin(np.clip(x[4] / np.maximum(va, 1e-9), -1.0, 1.0))

        def over(val: np.ndarray, lo: float, hi: float) -> float:
            e = np.maximum(np.maximum(val - hi, lo - val), 0.0)
            return float(np.max(e)) if e.size else 0.0

        # the state limits at once: rows (airspeed, roll, pitch, alpha, beta, p, q, r, altitude)
        rows = np.vstack([va, x[6], x[7], alpha, beta, x[9], x[10], x[11], -x[2]])
        lo, hi = self._state_limits()
        e = np.maximum(np.maximum(rows - hi, lo - rows), 0.0)
        worst = e.max(axis=1) if rows.shape[1] else np.zeros(len(rows))
        d = np.rad2deg
        out = {"airspeed_mps": worst[0]}
        for i, k in enumerate(("roll_deg", "pitch_deg", "alpha_deg", "beta_deg", "p_degps",
                               "q_degps", "r_degps"), start=1):
            out[k] = d(worst[i])
        out["altitude_m"] = worst[8]
        if f_aero is not None:
            f = np.asarray(f_aero, dtype=float).reshape(3, -1)
            out["fx_N"] = over(f[0], self.fx_min, self.fx_max)
            out["fy_N"] = over(f[1], -self.fy_max, self.fy_max)
            out["fz_N"] = over(f[2], self.fz_min, self.fz_max)
        if m_body is not None:
            mb = np.asarray(m_body, dtype=float).reshape(3, -1)
            out["l_Nm"] = over(mb[0], -self.l_max, self.l_max)
            out["m_Nm"] = over(mb[1], -self.m_max, self.m_max)
            out["n_Nm"] = over(mb[2], -self.n_max, self.n_max)
        return {k: float(v) for k, v in out.items()}

    def _state_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits of :meth:`excess`'s state rows, shape (9, 1) each."""
        lo = [self.airspeed_min, -self.roll_max, -self.pitch_max, self.alpha_min,
              -self.beta_max, -self.p_max, -self.q_max, -self.r_max, self.altitude_min]
        hi = [self.airspeed_max, self.roll_max, self.pitch_max, self.alpha_max, self.beta_max,
              self.p_max, self.q_max, self.r_max, self.altitude_max]
        return np.array(lo)[:, None], np.array(hi)[:, None]

    def violations(self, x: np.ndarray, f_aero: np.ndarray | None = None,
                   m_body: np.ndarray | None = None, tol: float = 1e-9) -> dict[str, float]:
        """Only the limits that are exceeded (by more than ``tol``), with their largest excess."""
        return {k: v for k, v in self.excess(x, f_aero, m_body).items() if v > tol}

