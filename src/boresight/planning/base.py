"""Planner interface: ``plan(t, own_state, target_estimate) -> Plan``."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from boresight.estimation.base import Estimate
from boresight.planning.inner_loop import Setpoint
from boresight.target import TargetState

__all__ = ["Plan", "SolverStats", "Planner", "TargetEstimate", "shift_plan",
           "resample_uniform", "with_stats"]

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


def shift_plan(plan: Plan, t: float) -> Plan | None:
    """``plan`` from the node in force at ``t`` on (``floor((t - t0) / node_dt)``), or None
    for a plan without node controls; its setpoints (:meth:`Plan.setpoint`) are the
    original's at every time."""
    if plan.controls is None or plan.node_dt <= 0.0:
        return None
    k0 = max(0, int(math.floor((t - plan.t0) / plan.node_dt + 1e-9)))
    rest = plan.controls[k0:]
    if len(rest) == 0:
        return None
    # states on the node grid start at the node in force; with their own times (short near
    # nodes) they stay whole, the setpoints looking them up by time
    states = plan.predicted_states
    if states is not None and plan.predicted_t is None:
        states = states[k0:]
    return dataclasses.replace(plan, t0=plan.t0 + k0 * plan.node_dt,
                               horizon_s=len(rest) * plan.node_dt, controls=rest.copy(),
                               predicted_states=states, info=dict(plan.info))


def resample_uniform(U: np.ndarray, dt: float, lens: np.ndarray) -> np.ndarray:
    """Controls of a non-uniform node grid on a uniform grid of ``dt * min(lens)``."""
    h = dt * float(np.min(lens))
    ends = dt * np.cumsum(lens)
    tk = h * np.arange(int(round(ends[-1] / h)))
    return U[np.clip(np.searchsorted(ends, tk + 1e-9, side="right"), 0, len(U) - 1)]


def with_stats(plan: Plan, stats: SolverStats, info: dict[str, float],
               horizon_s: float | None = None) -> Plan:
    """``plan`` with other solver statistics and info (and the horizon of the replan that
    chose it: eq. 27 runs whatever is flown)."""
    return dataclasses.replace(plan, stats=stats, info=info,
                               horizon_s=plan.horizon_s if horizon_s is None else horizon_s)
