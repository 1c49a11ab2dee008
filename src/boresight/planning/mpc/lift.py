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

from typing import Any

import casadi as ca

from boresight.planning.mpc.layout import INDEX

__all__ = ["lift_defect", "lift_capacity"]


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
