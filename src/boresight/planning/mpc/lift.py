"""An airframe's lift in the MPC's NLP: the penalty that ties the planned normal force to the
lift at the planned angle of attack, and the row that caps it at the lift the wing has.

The planner's model is the paper's rigid body, whose body forces are free inputs (eq. 1). An
airframe with aerodynamics makes its normal force from lift, ``(k0 + k1 alpha) Va^2`` below
stall (``k0 = rho S C_L0 / 2``, ``k1 = rho S C_Lalpha / 2``; NLP parameters ``lift_k0``,
``lift_k1``). Both terms are in units of ``unit``, 1/8 of the normal-force input scale (50 N
for the Aerosonde); ``x`` is the air-relative state, ``u`` the node's forces and moments,
``P`` the global parameters.
"""

from __future__ import annotations

import functools
from typing import Any

import casadi as ca
import numpy as np

from boresight.planning.mpc.layout import INDEX, NG

__all__ = ["lift_defect", "lift_capacity", "lift_gap"]


def _va2(x: Any) -> Any:
    return x[3] ** 2 + x[4] ** 2 + x[5] ** 2


def lift_defect(x: Any, u: Any, P: Any, unit: float) -> Any:
    """The planned normal force against the lift at the planned angle of attack,
    ``(fz + (k0 + k1 alpha) Va^2 cos alpha) / unit`` (a penalty: zero weight for the paper's
    rigid body)."""
    alpha = ca.atan2(x[5], x[3])
    lift = (P[INDEX["lift_k0"]] + P[INDEX["lift_k1"]] * alpha) * _va2(x)
    return (u[2] + lift * ca.cos(alpha)) / unit


def lift_capacity(x: Any, u: Any, P: Any, unit: float) -> Any:
    """The lift the wing has left for the planned normal force, ``(fz + (k0 + k1 a) cos(a)
    Va^2) / unit >= 0`` at the planner's angle-of-attack limit ``a`` (the envelope's less the
    margin, from the ``tan_alpha_max`` parameter). The penalty only pulls the planned force
    toward the lift; this row forbids a plan -- a turn or a pull-up -- that needs more lift
    than the wing gives at its limit at the planned airspeed: the bound the inner loop's
    pull-up limit applies (:mod:`boresight.planning.inner_loop`), there at the envelope's own
    limit and without the ``cos a`` (a little looser than this row)."""
    a = ca.atan(P[INDEX["tan_alpha_max"]])
    return (u[2] + (P[INDEX["lift_k0"]] + P[INDEX["lift_k1"]] * a) * ca.cos(a) * _va2(x)) / unit


@functools.cache
def _defect_map(n: int) -> ca.Function:
    x, u, P = ca.SX.sym("x", 12), ca.SX.sym("u", 6), ca.SX.sym("p", NG)
    return ca.Function("lift_defect", [x, u, P], [lift_defect(x, u, P, 1.0)]).map(n)


def lift_gap(X: np.ndarray, U: np.ndarray, P: np.ndarray, weight_N: float) -> float:
    """The largest :func:`lift_defect` of a plan's node-end states ``X`` (N, 12) under their
    node controls ``U`` (N, 6) with the global parameters ``P``, in units of the weight
    ``weight_N``: how far [g] the plan's normal force is from the lift its angle of attack
    makes. Converged plans of the Aerosonde stay within ~0.1-0.4 g; an iterate cut off by the
    iteration cap may ask for 1-3 g more than the wing gives."""
    d = _defect_map(len(X))(np.asarray(X, float).T, np.asarray(U, float).T,
                            np.asarray(P, float)[:NG])
    return float(np.max(np.abs(np.asarray(d)))) / weight_N
