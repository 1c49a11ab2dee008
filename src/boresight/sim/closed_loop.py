"""The closed loop: target truth -> camera -> planner -> 6-DOF plant, every plant step.

The plant is stepped at ``dt`` with the control of the active plan; the planner is called every
replan period ``T_s``; the camera decides visibility (cone and range) at every plant step.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from boresight.aircraft import AircraftParams, Envelope, rk4_step
from boresight.camera import Camera, ground_point_batch, off_axis_angle
from boresight.planning.base import Plan, Planner, SolverStats
from boresight.target import TargetMotion

__all__ = ["Setup", "Run", "simulate", "initial_state"]


def initial_state(north: float, east: float, altitude: float, airspeed: float,
                  heading: float, roll: float = 0.0, pitch: float = 0.0) -> np.ndarray:
    """A 12-state start: flying along the body x axis at ``airspeed``, no rates."""
    return np.array([north, east, -altitude, airspeed, 0.0, 0.0, roll, pitch, heading,
                     0.0, 0.0, 0.0])


@dataclass
class Setup:
    """Everything one closed-loop run needs, as built objects (see ``sim.build``)."""

    name: str
    params: AircraftParams
    envelope: Envelope
    camera: Camera
    target: TargetMotion
    planner: Planner
    x0: np.ndarray
    duration: float
    dt: float = 0.02
    replan_period: float = 1.0
    objective_method: int = 2


@dataclass
class Run:
    """Time series of a run on the plant grid (row k = time t[k]) and per-replan records.

    ``u[k]`` is the control applied over ``[t[k], t[k+1])``; ``horizon[k]`` the look-ahead of
    the plan in force; ``ground`` the optical axis' ground point (NaN where there is none).
    """

    setup: Setup
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    target: np.ndarray          # (N, 5): north, east, down, speed, heading
    xi: np.ndarray
    visible: np.ndarray
    slant_range: np.ndarray
    ground: np.ndarray          # (N, 3)
    horizon: np.ndarray
    replans: list[dict[str, float | str | bool]] = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def ground_distance(self) -> np.ndarray:
        """|p_target - p_ground| on the ground plane (eq. 26's square root); NaN when none."""
        return np.hypot(self.ground[:, 0] - self.target[:, 0],
                        self.ground[:, 1] - self.target[:, 1])


def _record_plan(plan: Plan, t: float) -> dict[str, float | str | bool]:
    s: SolverStats = plan.stats
    return {"t": t, "time_ms": 1e3 * s.time_s, "iterations": s.iterations, "status": s.status,
            "success": s.success, "fallback": s.fallback, "horizon_s": plan.horizon_s}


def simulate(setup: Setup, progress: Callable[[float], None] | None = None) -> Run:
    """Run the closed loop for ``setup.duration`` seconds.

    Parameters
    ----------
    progress : optional callback receiving the simulated time after each replan period.
    """
    wall0 = time.perf_counter()
    n = int(round(setup.duration / setup.dt))
    t = np.arange(n + 1) * setup.dt
    steps_per_replan = max(1, int(round(setup.replan_period / setup.dt)))
    x = np.empty((n + 1, 12))
    u = np.zeros((n + 1, 6))
    horizon = np.full(n + 1, np.nan)
    x[0] = setup.x0
    tracks = setup.target.states(t)
    target = np.column_stack([tracks.north, tracks.east, tracks.down, tracks.speed,
                              tracks.heading])
    replans: list[dict[str, float | str | bool]] = []
    plan: Plan | None = None
    for k in range(n):
        if k % steps_per_replan == 0:
            plan = setup.planner.plan(float(t[k]), x[k].copy(), setup.target.state(float(t[k])))
            replans.append(_record_plan(plan, float(t[k])))
            if progress is not None:
                progress(float(t[k]))
        assert plan is not None
        u[k] = plan.control(float(t[k]), x[k])
        horizon[k] = plan.horizon_s
        x[k + 1] = rk4_step(x[k], u[k], setup.params, setup.dt)
        if not np.all(np.isfinite(x[k + 1])):
            raise FloatingPointError(f"plant state became non-finite at t = {t[k + 1]:.2f} s")
    u[n] = u[n - 1]
    horizon[n] = horizon[n - 1]
    cam = setup.camera
    p_u, att = x[:, 0:3].T, x[:, 6:9].T
    p_t = target[:, 0:3].T
    xi = off_axis_angle(p_u, att, p_t, cam.elevation, cam.azimuth)
    rng = np.linalg.norm(p_t - p_u, axis=0)
    visible = (xi <= cam.fov / 2.0) & (rng <= cam.max_range)
    ground = ground_point_batch(p_u, att, cam.elevation, cam.azimuth).T
    if progress is not None:
        progress(setup.duration)
    return Run(setup=setup, t=t, x=x, u=u, target=target, xi=np.asarray(xi), visible=visible,
               slant_range=rng, ground=ground, horizon=horizon, replans=replans,
               wall_time_s=time.perf_counter() - wall0)


