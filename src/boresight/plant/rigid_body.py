"""The paper's plant: the rigid body of eqs. 1-4 driven directly by the non-gravitational body
forces and moments (what the planner's model is, so a plan and its execution agree).

With commanded forces the air does not push the body: the wind changes only what is measured
relative to the air (airspeed, angle of attack, sideslip), which the on-board controllers and
the flight envelope act on.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from boresight._native import native
from boresight.aircraft import AircraftParams, rk4_step

__all__ = ["RigidBodyPlant"]


@functools.lru_cache(maxsize=16)
def _step_function(params: AircraftParams, dt: float):
    """One RK4 step of :func:`boresight.aircraft.rk4_step` as a CasADi function: the same
    code traced once on symbols, compiled to C and called natively (:func:`boresight._native.
    native`; CasADi's virtual machine without a compiler), which does the very same
    floating-point operations as numpy (bit for bit) at a small fraction of the Python cost."""
    import casadi as ca

    x, u = ca.SX.sym("x", 12), ca.SX.sym("u", 6)
    return native(ca.Function("rigid_body_step", [x, u], [rk4_step(x, u, params, dt)]))


@dataclass
class RigidBodyPlant:
    """Sun & Pack eqs. 1-4 with gravity, stepped by RK4 (``boresight.aircraft.rk4_step``)."""

    params: AircraftParams
    name: str = "rigid-body"
    commands: str = "forces"

    def reset(self) -> None:
        self._u = np.zeros(6)

    def step(self, x: np.ndarray, command: np.ndarray, wind_ned: np.ndarray,
             dt: float) -> np.ndarray:
        self._u = np.asarray(command, dtype=float)
        return np.asarray(_step_function(self.params, float(dt))(x, self._u)).reshape(12)

    def forces(self, x: np.ndarray, wind_ned: np.ndarray) -> np.ndarray:
        return self._u
