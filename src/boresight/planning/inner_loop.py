"""The inner loop from a plan to the control surfaces: attitude, sideslip and speed control of
an airframe with aerodynamics (what an autopilot does with attitude / rate / airspeed
setpoints), designed by successive loop closure (Beard & McLain, *Small Unmanned Aircraft*,
ch. 6) on the airframe's own linear response.

* roll -> aileron: PID on roll with the roll rate (and the plan's rate as feed-forward);
  toward the held roll limit the plan's rate is fed forward at most as fast as the loop
  closes on that limit, and a roll rate past ``p_max`` is braked;
* pitch -> elevator: the trim elevator at the airspeed as feed-forward, PID on pitch with the
  pitch rate -- the pitch the plan asks for is the camera's aim, so it is tracked, not traded,
  except that above the angle-of-attack limit the nose comes down by the excess (protection)
  and, with ``load_factor_per_va2`` set (the lift at the limit over the weight, per Va^2), the
  pitch asked for rises no faster than that lift can turn the flight path up,
  ``gamma_dot = g (n_max cos phi - cos theta) / Va`` (at least 2 deg/s; a pull-up out of a dive
  would otherwise overshoot the limit: the protection acts only once it is passed; in a bank
  only the lift's vertical share turns the path up); with ``load_factor_min_per_va2`` set,
  the mirror image: the pitch asked for falls no faster than the lift at ``alpha_min`` can
  turn the path down (a fallback's sudden dive command would otherwise push the angle of
  attack far below its limit), and below ``alpha_min`` the nose comes up by the shortfall;
* sideslip -> rudder: PI holding zero sideslip (coordination: the rudder's yaw moment turns
  the nose into the relative wind), plus a yaw-rate damper around the plan's yaw rate;
* total energy -> throttle: the trim throttle at the commanded airspeed, the thrust a climb at
  the plan's climb rate needs (``m g sin gamma``), and PI on the airspeed error; with
  ``airspeed_min`` set, speed protection for a weak engine (hold at least 1 m/s above it, and
  trade pitch for speed below the slowest a plan flies).

The response coefficients are found by differentiating the airframe's own model at a trim
point (:func:`linearize`), so the same design serves any airframe that can be evaluated.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Setpoint", "AirframeResponse", "InnerLoopGains", "InnerLoop", "linearize",
           "design_gains"]


@dataclass(frozen=True)
class Setpoint:
    """What an autopilot is asked to hold [rad, m/s, rad/s]."""

    roll: float
    pitch: float
    airspeed: float
    climb_rate: float = 0.0
    rates: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class AirframeResponse:
    """An airframe's linear response about a trim point (B&M §5.4 transfer-function
    coefficients) and its trim over airspeed.

    ``p_dot = -a_phi1 p + a_phi2 d_a``; ``q_dot = -a_theta1 q - a_theta2 alpha + a_theta3 d_e``;
    ``beta_dot = -a_beta1 beta + a_beta2 d_r``; ``r_dot = -a_r1 r + a_r2 d_r``;
    ``V_dot = -a_V1 V + a_V2 d_t``.
    """

    airspeed: float
    a_phi1: float
    a_phi2: float
    a_theta1: float
    a_theta2: float
    a_theta3: float
    a_beta1: float
    a_beta2: float
    a_r1: float
    a_r2: float
    a_V1: float
    a_V2: float
    trim_airspeed: tuple[float, ...]
    trim_elevator: tuple[float, ...]
    trim_throttle: tuple[float, ...]
    max_deflection: tuple[float, float, float]

    def trim(self, airspeed: float) -> tuple[float, float]:
        """Trim elevator and throttle at ``airspeed`` (interpolated, held at the ends)."""
        return (float(np.interp(airspeed, self.trim_airspeed, self.trim_elevator)),
                float(np.interp(airspeed, self.trim_airspeed, self.trim_throttle)))


def linearize(derivative: Callable[[np.ndarray, np.ndarray], np.ndarray], x_trim: np.ndarray,
              delta_trim: np.ndarray, trims: list[tuple[float, float, float]],
              max_deflection: tuple[float, float, float], h: float = 1e-5) -> AirframeResponse:
    """The response coefficients by central differences of ``derivative(x, delta)`` (the
    airframe's eqs. 1-4 with its forces, no wind) at the trim state ``x_trim``.

    ``trims`` lists ``(airspeed, elevator, throttle)`` trim points for the feed-forward.
    """
    x0, d0 = np.asarray(x_trim, float), np.asarray(delta_trim, float)
    Va = float(np.linalg.norm(x0[3:6]))

    def dx(i: int) -> np.ndarray:
        e = np.zeros(12)
        e[i] = h
        return (derivative(x0 + e, d0) - derivative(x0 - e, d0)) / (2 * h)

    def dd(i: int) -> np.ndarray:
        e = np.zeros(4)
        e[i] = h
        return (derivative(x0, d0 + e) - derivative(x0, d0 - e)) / (2 * h)

    dp, dq, dv, dw, du, dr = dx(9), dx(10), dx(4), dx(5), dx(3), dx(11)
    de, da, drud, dt = dd(0), dd(1), dd(2), dd(3)
    trims = sorted(trims)
    return AirframeResponse(
        airspeed=Va, a_phi1=-dp[9], a_phi2=da[9], a_theta1=-dq[10],
        a_theta2=-dw[10] * x0[3], a_theta3=de[10], a_beta1=-dv[4], a_beta2=drud[4] / Va,
        a_r1=-dr[11], a_r2=drud[11], a_V1=-du[3], a_V2=dt[3],
        trim_airspeed=tuple(t[0] for t in trims), trim_elevator=tuple(t[1] for t in trims),
        trim_throttle=tuple(t[2] for t in trims), max_deflection=tuple(max_deflection))


@dataclass(frozen=True)
class InnerLoopGains:
    kp_roll: float
    ki_roll: float
    kd_roll: float
    kp_pitch: float
    ki_pitch: float
    kd_pitch: float
    kp_beta: float
    ki_beta: float
    k_yaw_damper: float
    kp_speed: float
    ki_speed: float
    thrust_per_throttle: float     # a_V2 [m/s^2 per unit throttle]


def design_gains(r: AirframeResponse, roll_error_max: float = math.radians(30.0),
                 pitch_error_max: float = math.radians(10.0),
                 beta_error_max: float = math.radians(30.0), zeta: float = 0.9,
                 speed_bandwidth: float = 1.0) -> InnerLoopGains:
    """Successive loop closure (B&M §6.1): each loop's proportional gain saturates its surface
    at the largest expected error, the derivative gain places the damping ``zeta``; integrators
    are an order of magnitude slower than their loop."""
    de, da, dr = r.max_deflection    # (elevator, aileron, rudder), as in the response
    kp_phi = math.copysign(da / roll_error_max, r.a_phi2)
    wn_phi = math.sqrt(abs(r.a_phi2 * kp_phi))
    kd_phi = (2 * zeta * wn_phi - r.a_phi1) / r.a_phi2
    kp_th = math.copysign(de / pitch_error_max, r.a_theta3)
    wn_th = math.sqrt(max(r.a_theta2 + kp_th * r.a_theta3, 1e-6))
    kd_th = (2 * zeta * wn_th - r.a_theta1) / r.a_theta3
    # sideslip is removed by yawing into the relative wind: the rudder's yaw moment, not its
    # (small) side force, sets the sign (d_r = -kp_b beta must yaw the nose toward beta)
    kp_b = math.copysign(dr / beta_error_max, -r.a_r2)
    wn_b = math.sqrt(abs(r.a_r2 * kp_b))
    kp_V = (2 * zeta * speed_bandwidth - r.a_V1) / r.a_V2
    return InnerLoopGains(
        kp_roll=kp_phi, ki_roll=0.2 * kp_phi * wn_phi, kd_roll=kd_phi,
        kp_pitch=kp_th, ki_pitch=0.05 * kp_th * wn_th, kd_pitch=kd_th,
        kp_beta=kp_b, ki_beta=0.2 * kp_b * wn_b,
        k_yaw_damper=math.copysign(0.5 * dr / math.radians(30.0), r.a_r2),
        kp_speed=kp_V, ki_speed=speed_bandwidth**2 / r.a_V2, thrust_per_throttle=r.a_V2)


@dataclass
class InnerLoop:
    """Setpoints in, ``(elevator, aileron, rudder, throttle)`` out (see the module doc)."""

    response: AirframeResponse
    gravity: float = 9.81
    gains: InnerLoopGains | None = None
    roll_rate_max: float = math.radians(60.0)   # setpoint roll is slewed at most this fast
    roll_max: float = math.radians(45.0)        # setpoints are held inside the envelope ...
    p_max: float = math.inf                     # ... a roll rate past this is braked ...
    pitch_max: float = math.radians(30.0)
    alpha_max: float = math.radians(12.0)       # ... and the angle of attack below this
    alpha_min: float = -math.inf                #     and above this
    airspeed_min: float = 0.0                   # speed protection (0: none), see command
    #: the load factor the lift gives at ``alpha_max`` per Va^2 [s^2/m^2] (0: no pull-up limit)
    load_factor_per_va2: float = 0.0
    #: the same at ``alpha_min`` (None: no push-over limit)
    load_factor_min_per_va2: float | None = None
    _i: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.gains is None:
            self.gains = design_gains(self.response)
        self.reset()

    def reset(self) -> None:
        self._i = np.zeros(4)    # integrators: roll, pitch, sideslip, airspeed
        self._roll: float | None = None   # slewed roll setpoint
        self._pitch: float | None = None  # pitch setpoint, its nose-up rate limited

    def command(self, sp: Setpoint, x_air: np.ndarray, dt: float) -> np.ndarray:
        """Surface and throttle commands for the air-relative state ``x_air`` (12,)."""
        k, r = self.gains, self.response
        u, v, w = x_air[3:6]
        phi, theta = x_air[6], x_air[7]
        p, q, rr = x_air[9:12]
        Va = max(math.sqrt(u * u + v * v + w * w), 1.0)
        beta = math.asin(max(-1.0, min(1.0, v / Va)))
        prev = phi if self._roll is None else self._roll
        step = self.roll_rate_max * dt
        target = max(-self.roll_max, min(self.roll_max, sp.roll))
        self._roll = roll = prev + max(-step, min(step, target - prev))
        # angle-of-attack protection: above the limit the nose comes down by the excess
        alpha = math.atan2(w, u)
        pitch = max(-self.pitch_max, min(self.pitch_max, sp.pitch))
        prev_p = theta if self._pitch is None else self._pitch
        if self.load_factor_per_va2 > 0.0:
            # pull-up protection: the nose comes up no faster than the lift at alpha_max can
            # turn the flight path up: in a bank only its vertical share n cos(phi) does,
            # gamma_dot = g (n_max cos phi - cos theta) / Va
            n_max = self.load_factor_per_va2 * Va * Va
            q_up = max(self.gravity * (n_max * math.cos(phi) - math.cos(theta)) / Va,
                       math.radians(2.0))
            pitch = min(pitch, prev_p + q_up * dt)
        if self.load_factor_min_per_va2 is not None:
            # push-over protection, its mirror image: the nose goes down no faster than the
            # lift at alpha_min (negative, or less than the weight) turns the path down,
            # gamma_dot = g (n_min cos phi - cos theta) / Va
            n_min = self.load_factor_min_per_va2 * Va * Va
            q_down = max(self.gravity * (math.cos(theta) - n_min * math.cos(phi)) / Va,
                         math.radians(2.0))
            pitch = max(pitch, prev_p - q_down * dt)
        self._pitch = pitch
        pitch -= 2.0 * max(alpha - self.alpha_max, 0.0)
        pitch += 2.0 * max(self.alpha_min - alpha, 0.0)
        # speed protection: the airspeed held is at least 1 m/s above the envelope's slowest,
        # and below the slowest a plan flies (0.5 m/s above it) the nose comes down 6 deg per
        # m/s short
        va_c = sp.airspeed
        if self.airspeed_min > 0.0:
            va_c = max(va_c, self.airspeed_min + 1.0)
            pitch -= 0.1 * max(self.airspeed_min + 0.5 - Va, 0.0)
        e = np.array([roll - phi, pitch - theta, -beta, va_c - Va])
        # integrate only near the setpoint (no wind-up while a surface is driven hard) and,
        # for roll, not while the setpoint is being slewed (the lag behind a ramp is no offset)
        near = np.abs(e) < np.array([math.radians(5.0), math.radians(5.0), math.radians(5.0),
                                     3.0])
        near[0] &= abs(target - prev) <= step
        # integrator clamps; the airspeed's holds at most 0.3 of the throttle's range
        lim = np.array([0.3, 0.3, 0.3, min(5.0, 0.3 / max(abs(k.ki_speed), 1e-9))])
        self._i = np.clip(self._i + np.where(near, e, 0.0) * dt, -lim, lim)
        de_trim, dt_trim = r.trim(va_c)
        p_c, q_c, r_c = sp.rates
        # the roll loop closes on its setpoint at this rate [1/s]: the roll law below is the
        # rate loop d_a = (a_phi1 / a_phi2 + kd) p_dem - kd p (+ the integrator) on the demand
        # p_dem = p_c + closing e
        closing = r.a_phi2 * k.kp_roll / (k.kd_roll * r.a_phi2 + r.a_phi1)
        if p_c != 0.0:
            # toward the held roll limit the plan's rate is fed forward (and is the damping's
            # reference) at most as fast as the loop closes on the limit, so a plan banking
            # into or past it is not followed past it at the plan's rate
            room = max(self.roll_max - math.copysign(1.0, p_c) * phi, 0.0)
            p_c = math.copysign(min(abs(p_c), closing * room), p_c)
        # rate feed-forward: the deflection that holds the plan's body rate against the
        # airframe's own damping (a_phi1 p, a_theta1 q), so a planned roll is not followed late;
        # past the held rate limit the roll-rate demand is held at it, and a rate past it is
        # braked (the whole aileron at 30 deg/s over: the linear response the gains come from
        # underestimates a wing's roll rate in a fast reversal)
        p_dem = p_c + closing * e[0]
        if abs(p_dem) <= self.p_max:
            d_a = (r.a_phi1 * p_c / r.a_phi2 + k.kp_roll * e[0] + k.ki_roll * self._i[0]
                   - k.kd_roll * (p - p_c))
        else:
            p_dem = math.copysign(self.p_max, p_dem)
            d_a = ((r.a_phi1 / r.a_phi2 + k.kd_roll) * p_dem - k.kd_roll * p
                   + k.ki_roll * self._i[0])
        over = abs(p) - self.p_max
        if over > 0.0:
            d_a -= math.copysign(r.max_deflection[1] * over / math.radians(30.0), p * r.a_phi2)
        d_e = (de_trim + r.a_theta1 * q_c / r.a_theta3 + k.kp_pitch * e[1]
               + k.ki_pitch * self._i[1] - k.kd_pitch * (q - q_c))
        d_r = k.kp_beta * e[2] + k.ki_beta * self._i[2] - k.k_yaw_damper * (rr - r_c)
        climb = self.gravity * max(-0.5, min(0.5, sp.climb_rate / Va)) / k.thrust_per_throttle
        d_t = dt_trim + climb + k.kp_speed * e[3] + k.ki_speed * self._i[3]
        de_max, da_max, dr_max = r.max_deflection
        return np.array([np.clip(d_e, -de_max, de_max), np.clip(d_a, -da_max, da_max),
                         np.clip(d_r, -dr_max, dr_max), np.clip(d_t, 0.0, 1.0)])
