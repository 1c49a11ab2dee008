"""Planner interface: ``plan(t, own_state, target_estimate) -> Plan``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from boresight.estimation.base import Estimate
from boresight.planning.inner_loop import Setpoint
from boresight.target import TargetState

__all__ = ["Plan", "SolverStats", "Planner", "TargetEstimate"]

#: What the planner knows of the target: the target state (north, east, down, speed, heading).
TargetEstimate = TargetState


@dataclass(frozen=True)
class SolverStats:
    """How a plan was obtained."""

    time_s: float
    iterations: int = 0
    status: str = "ok"
    success: bool = True
    fallback: bool = False


@dataclass
class Plan:
    """A planner's answer.

    Either ``controls`` (piecewise constant over nodes of ``node_dt`` seconds from ``t0``) or a
    ``feedback`` law ``(t, x) -> u`` (a guidance + autopilot plan) defines the control
    ``u = (fx, fy, fz, l, m, n)``: non-gravitational body forces [N] and moments [N m].
    """

    t0: float
    horizon_s: float
    stats: SolverStats
    node_dt: float = 0.0
    controls: np.ndarray | None = None          # (N, 6)
    predicted_states: np.ndarray | None = None  # (N + 1, 12)
    feedback: Callable[[float, np.ndarray], np.ndarray] | None = None
    info: dict[str, float] = field(default_factory=dict)
    setpoint_law: Callable[[float, np.ndarray], Setpoint] | None = None
    predicted_t: np.ndarray | None = None       # times of predicted_states (default: nodes)

    def control(self, t: float, x: np.ndarray) -> np.ndarray:
        """The control to apply at time ``t`` in state ``x``."""
        if self.feedback is not None:
            return self.feedback(t, x)
        assert self.controls is not None and self.node_dt > 0
        k = int(min(max((t - self.t0) // self.node_dt, 0.0), len(self.controls) - 1))
        return self.controls[k]

    def setpoint(self, t: float, x: np.ndarray) -> Setpoint:
        """What an autopilot should hold at ``t`` (an airframe with aerodynamics flies the plan
        through these): the guidance law's commands, or the predicted trajectory's attitude,
        airspeed, climb rate and body rates, interpolated between its states."""
        if self.setpoint_law is not None:
            return self.setpoint_law(t, x)
        X = self.predicted_states
        assert X is not None, "a plan without predicted states or a setpoint law"
        ts = self.predicted_t if self.predicted_t is not None else \
            self.t0 + self.node_dt * np.arange(len(X))
        k = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(X) - 2))
        a = float(np.clip((t - ts[k]) / (ts[k + 1] - ts[k]), 0.0, 1.0))
        xs = (1.0 - a) * X[k] + a * X[k + 1]
        climb = -(X[k + 1, 2] - X[k, 2]) / (ts[k + 1] - ts[k])
        return Setpoint(roll=float(xs[6]), pitch=float(xs[7]),
                        airspeed=float(np.linalg.norm(xs[3:6])), climb_rate=float(climb),
                        rates=(float(xs[9]), float(xs[10]), float(xs[11])))


class Planner(Protocol):
    """Anything that turns the own state and a target estimate into a :class:`Plan`."""

    name: str

    def reset(self) -> None:
        """Forget everything learned during a run (warm starts, horizon history)."""
        ...

    def plan(self, t: float, own_state: np.ndarray, target: TargetEstimate,
             estimate: Estimate | None = None, wind: np.ndarray | None = None) -> Plan:
        """Plan from the own state and the target belief ``target`` (the estimate's mean, or
        the truth); ``estimate`` carries the estimator's full state (mean and covariance) when
        there is one, for planners that use the uncertainty (§VI recapture). ``own_state``'s
        body velocity is relative to the air as the planner believes it, ``wind`` [m/s, NED]
        the steady wind it believes in (None: no wind)."""
        ...
