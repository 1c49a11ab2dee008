"""A replan that starts outside the planner's envelope: the bounds of that one NLP.

The envelope rows hold from the first sub-step on (:mod:`.transcription`). A start that is
already beyond a tightened limit -- above the ceiling less its margin, or an angle of attack,
sideslip or airspeed that a gust has pushed past its limit (the planner's state is the ground
velocity less the *steady* wind it is told, so turbulence shows up as a sudden angle of attack
or sideslip), a roll or body rate an airframe overshot -- makes that NLP infeasible: IPOPT
reports ``Infeasible_Problem_Detected`` and the replan falls back on the baseline. So the
limits the start violates are widened for this replan by the start's own excess, and the
widening shrinks to nothing along the horizon:

* the altitude (variable bounds at the node ends) is led back at ``margin_recovery_mps``;
* every other row -- airspeed, the two angle-of-attack rows and the sideslip row at every
  sub-step, roll, pitch and the body rates inside the nodes and at the node ends -- gets the
  start's excess in the row's own units, decaying linearly to zero over ``recovery_s``.

A start *inside* its roll limit can be as infeasible: an airframe whose inner loop rolls on
at 20-40 deg/s a few degrees short of the limit (the planner's moments, ``moment_fraction`` of
the envelope's, cannot stop it there) leaves no plan inside, and the solve runs to its
iteration cap. So the start's roll is also carried on in the planner's own model
(:func:`~boresight.aircraft.rk4_step`) with the roll and yaw moments the plan may use set to
stop it as fast as they can, until it stops growing (:func:`roll_overshoot`), and a peak
beyond the limit counts as the start's roll excess.

A start inside every limit gets the transcription's bounds unchanged (the same arrays), so a
flight that never leaves its envelope is the same bit for bit. The candidates' check
(:meth:`.receding.Receding.excess_ok`) is consistent with this: a plan may not go further out
than its start, nor than the roll its start cannot avoid (``Bounds.allowance``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from boresight.frames import euler_rates
from boresight.planning.mpc.layout import INDEX, NG, X_SCALE

if TYPE_CHECKING:
    from boresight.planning.mpc.transcription import Transcription

__all__ = ["Bounds", "start_bounds", "roll_overshoot"]

#: the state components bounded at the node ends that are also interior rows 4..8
_END_STATE = (6, 7, 9, 10, 11)


@dataclass(frozen=True)
class Bounds:
    """Variable and constraint bounds of one NLP solve (scaled variables), and the excess over
    the envelope's own limits that the start cannot avoid (``allowance``, keyed as
    :meth:`~boresight.aircraft.Envelope.excess`)."""

    lbw: np.ndarray
    ubw: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    allowance: dict[str, float] = field(default_factory=dict)


#: roll rates below this [rad/s] are not carried on; an overshoot below this [rad] is none:
#: less than half of what IPOPT accepts as an acceptable constraint violation (0.01), and
#: mostly between the sub-steps the NLP checks (a plan may peak between them)
_ROLL_RATE_MIN, _OVERSHOOT_MIN = math.radians(2.0), math.radians(0.25)
_STOP_STEP_S, _STOP_MAX_S = 0.02, 1.5


def roll_overshoot(tr: Transcription, x0: np.ndarray, p: np.ndarray) -> float:
    """The peak roll [rad, signed] the start ``x0`` reaches before its roll stops growing or
    its body roll rate stops, with the roll and yaw moments the plan may use
    (``moment_fraction`` of the envelope's) set to decelerate the roll most and the forces at
    the last ones (``u_prev`` in ``p``), on the planner's model in its steady wind; ``x0``'s
    own roll if it is not rolling outward within 20 deg of the tightened limit."""
    x = np.asarray(x0, dtype=float)
    phi = float(x[6])
    rate = float(np.asarray(euler_rates(x[6], x[7], x[9], x[10], x[11])).ravel()[0])  # eq. 3
    lim = tr.env.roll_max - tr.s.transcription.margin_angle
    if phi * rate <= 0.0 or abs(rate) < _ROLL_RATE_MIN or abs(phi) < lim - math.radians(20.0):
        return float(phi)
    iu = INDEX["u_prev"]
    u = np.asarray(p[iu:iu + 6], dtype=float).copy()
    f, (g3, g4) = tr.s.transcription.moment_fraction, tr.params.gammas[2:4]
    # the roll and yaw moments that decelerate the roll most (eq. 4: p_dot = G3 l + G4 n ...)
    u[3] = -math.copysign(f * tr.env.l_max, rate * g3)
    u[5] = -math.copysign(f * tr.env.n_max, rate * g4) if g4 != 0.0 else u[5]
    wind = np.asarray([p[INDEX["wind_n"]], p[INDEX["wind_e"]], p[INDEX["wind_d"]]], float)
    peak, p0 = float(phi), float(x[9])
    for _ in range(int(_STOP_MAX_S / _STOP_STEP_S)):
        x = np.asarray(tr.step(x, u, _STOP_STEP_S, wind), dtype=float).ravel()
        if abs(x[6]) <= abs(peak):
            break
        peak = float(x[6])
        if abs(p0) >= _ROLL_RATE_MIN and x[9] * p0 <= 0.0:
            # the body roll rate has stopped: what the roll does after it is the pitch and
            # yaw held open loop (a pitch rate at a steep bank tips the Euler roll on), not
            # the start's roll (a roll the yaw rate drives at a pitch, with hardly any body
            # roll rate, is carried on until it stops growing)
            break
    return peak


def start_bounds(tr: Transcription, x0: np.ndarray, p: np.ndarray, dt: float) -> Bounds:
    """The bounds of the replan from ``x0`` with parameters ``p`` and node length ``dt``
    (module doc)."""
    e, ts = tr.env, tr.s.transcription
    t_s, lens = tr.node_times()
    lbw, ubw = tr.lbw, tr.ubw
    h0, hi, lo = -float(x0[2]), e.altitude_max - ts.margin_altitude, \
        e.altitude_min + ts.margin_altitude
    if not lo <= h0 <= hi:
        ramp = ts.margin_recovery_mps * dt * (t_s + lens)
        lbw, ubw = lbw.copy(), ubw.copy()
        if h0 > hi:
            lbw[2::18] = -np.maximum(hi, h0 - ramp) / X_SCALE[2]
        else:
            ubw[2::18] = -np.minimum(lo, h0 + ramp) / X_SCALE[2]
    rows = tr.envelope_rows(np.asarray(x0, dtype=float), np.asarray(p[:NG], dtype=float), True)
    lbi, ubi = tr.envelope_bounds(True)
    over, under = np.maximum(rows - ubi, 0.0), np.maximum(lbi - rows, 0.0)
    allowance: dict[str, float] = {}
    peak = roll_overshoot(tr, x0, p)           # row 4 is the roll
    extra = max(peak - ubi[4], lbi[4] - peak, 0.0)
    if extra > _OVERSHOOT_MIN:
        if peak > 0.0:
            over[4] = max(over[4], extra)
        else:
            under[4] = max(under[4], extra)
        allowance["roll_deg"] = math.degrees(max(abs(peak) - e.roll_max, 0.0))
    if not (np.any(over > 0.0) or np.any(under > 0.0)):
        return Bounds(lbw, ubw, tr.lbg, tr.ubg)
    N, M = tr.N, tr.M
    sub_t = dt * (t_s[:, None] + lens[:, None] * np.arange(1, M + 1)[None, :] / M)
    decay = np.clip(1.0 - sub_t / ts.recovery_s, 0.0, None)        # (N, M)
    n_end = len(tr.envelope_bounds(False)[0])
    lbg, ubg = tr.lbg.reshape(N, tr.g_block).copy(), tr.ubg.reshape(N, tr.g_block).copy()
    for j in range(M):
        n_rows = len(rows) if j < M - 1 else n_end
        col = 12 + j * len(rows)
        ubg[:, col:col + n_rows] += decay[:, j:j + 1] * over[None, :n_rows]
        lbg[:, col:col + n_rows] -= decay[:, j:j + 1] * under[None, :n_rows]
    lbw, ubw = lbw.reshape(N, 18).copy(), ubw.reshape(N, 18).copy()
    end = np.array(_END_STATE)
    ubw[:, end] += decay[:, M - 1:M] * over[None, 4:] / X_SCALE[end]
    lbw[:, end] -= decay[:, M - 1:M] * under[None, 4:] / X_SCALE[end]
    return Bounds(lbw.ravel(), ubw.ravel(), lbg.ravel(), ubg.ravel(), allowance)
