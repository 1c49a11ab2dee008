"""The ground-target kinematic model of Sun & Pack (paper §VI target model).

The target is a unicycle moving on the ground plane with state
``x = (pn, pe, v, psi)`` (north and east position [m], speed [m/s], heading [rad] measured
from north toward east) and input ``u = (u1, u2)`` (longitudinal acceleration [m/s^2] and
turn rate [rad/s]).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from boresight._backend import cos, sin, split, vector

__all__ = ["target_derivative", "predict_constant_velocity", "wrap_angle"]


def target_derivative(x: Any, u: Any) -> Any:
    """Time derivative of the target state (paper §VI target model).

    .. math::

        \\dot p_n = v \\cos\\psi,\\quad \\dot p_e = v \\sin\\psi,\\quad
        \\dot v = u_1,\\quad \\dot\\psi = u_2

    Written against :mod:`boresight._backend`, so the same definition serves numeric
    simulation and symbolic (CasADi) optimisation.

    Parameters
    ----------
    x : array_like or casadi.SX or casadi.MX
        Target state ``(pn, pe, v, psi)``: shape ``(4,)`` or batched ``(4, N)`` for numpy,
        or a 4x1 CasADi column.
    u : array_like or casadi.SX or casadi.MX
        Input ``(u1, u2)``: shape ``(2,)`` or ``(2, N)`` for numpy (broadcast against
        ``x``), or a 2x1 CasADi column.

    Returns
    -------
    numpy.ndarray or casadi.SX or casadi.MX
        ``(dpn/dt, dpe/dt, dv/dt, dpsi/dt)``: a numpy array of shape ``(4,)`` / ``(4, N)``,
        or a 4x1 CasADi expression when any input is symbolic.
    """
    _pn, _pe, v, psi = split(x, 4)
    u1, u2 = split(u, 2)
    return vector(v * cos(psi), v * sin(psi), u1, u2)


def predict_constant_velocity(x: Any, dt: Any) -> Any:
    """The target ``dt`` seconds later at constant speed and heading (the paper's §V planning
    assumption; the filters' mean prediction of §VI): the exact solution of
    :func:`target_derivative` with ``u1 = u2 = 0``,
    ``pn + v cos(psi) dt, pe + v sin(psi) dt, v, psi``.

    The one definition of that prediction: the closed loop's belief, the planners' target
    forecasts (numeric and, in the MPC, symbolic) and the filters' process mean use it. Numpy
    (batched ``(4, N)``) or CasADi.
    """
    pn, pe, v, psi = split(x, 4)
    return vector(pn + v * cos(psi) * dt, pe + v * sin(psi) * dt, v, psi)


def wrap_angle(a: Any) -> Any:
    """Wrap angles to the half-open interval ``(-pi, pi]``.

    Parameters
    ----------
    a : float or array_like
        Angle(s) in radians.

    Returns
    -------
    float or numpy.ndarray
        The equivalent angle(s) in ``(-pi, pi]``; a Python float for scalar input.
    """
    if isinstance(a, float) or (isinstance(a, np.ndarray) and a.ndim == 0):
        # a scalar: Python's float % is numpy's mod (the same bits), without the arrays
        w = math.pi - (math.pi - float(a)) % (2.0 * math.pi)
        return w + 2.0 * math.pi if w <= -math.pi else w
    arr = np.asarray(a, dtype=float)
    out = np.pi - np.mod(np.pi - arr, 2.0 * np.pi)
    # np.mod can round up to exactly 2*pi for tiny negative arguments
    out = np.where(out <= -np.pi, out + 2.0 * np.pi, out)
    if out.ndim == 0:
        return float(out)
    return out
