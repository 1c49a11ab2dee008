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

A start inside every limit gets the transcription's bounds unchanged (the same arrays), so a
flight that never leaves its envelope is the same bit for bit. The candidates' check
(:meth:`.receding.Receding.excess_ok`) is consistent with this: a plan may not go further out
than its start.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from boresight.planning.mpc.layout import NG, X_SCALE

if TYPE_CHECKING:
    from boresight.planning.mpc.transcription import Transcription

__all__ = ["Bounds", "start_bounds"]

#: the state components bounded at the node ends that are also interior rows 4..8
_END_STATE = (6, 7, 9, 10, 11)


@dataclass(frozen=True)
class Bounds:
    """Variable and constraint bounds of one NLP solve (scaled variables)."""

    lbw: np.ndarray
    ubw: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray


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
    return Bounds(lbw.ravel(), ubw.ravel(), lbg.ravel(), ubg.ravel())
