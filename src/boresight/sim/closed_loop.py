"""The closed loop: target truth -> camera -> planner -> 6-DOF plant, every plant step.

The plant is stepped at ``dt`` with the control of the active plan; the planner is called every
replan period ``T_s``; the camera decides visibility (cone and range) at every plant step.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from boresight.aircraft import AircraftParams, Envelope, rk4_step
from boresight.camera import Camera, ground_point_batch, off_axis_angle
from boresight.planning.base import Plan, Planner, SolverStats
from boresight.sim.sensing import FrameLog, Sensing
from boresight.target import TargetMotion, TargetState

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
    sensing: Sensing | None = None  # None: the planner is given the true target state
    description: str = ""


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
    frames: FrameLog | None = None

    @property
    def ground_distance(self) -> np.ndarray:
        """|p_target - p_ground| on the ground plane (eq. 26's square root); NaN when none."""
        return np.hypot(self.ground[:, 0] - self.target[:, 0],
                        self.ground[:, 1] - self.target[:, 1])


def _record_plan(plan: Plan, t: float) -> dict[str, float | str | bool]:
    s: SolverStats = plan.stats
    rec: dict[str, float | str | bool] = {
        "t": t, "time_ms": 1e3 * s.time_s, "iterations": s.iterations, "status": s.status,
        "success": s.success, "fallback": s.fallback, "horizon_s": plan.horizon_s}
    rec.update({f"info_{k}": float(v) for k, v in plan.info.items()
                if isinstance(v, int | float) and not isinstance(v, bool)})
    return rec


def _extrapolate(ts: TargetState, t: float) -> TargetState:
    """Move a belief to time ``t`` at constant speed and heading (§V assumption)."""
    dt = t - ts.t
    if dt <= 0.0:
        return ts
    return replace(ts, t=t, north=ts.north + ts.speed * math.cos(ts.heading) * dt,
                   east=ts.east + ts.speed * math.sin(ts.heading) * dt)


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
    sensing = setup.sensing
    steps_per_frame = (max(1, int(round(sensing.period / setup.dt)))
                       if sensing is not None else 0)
    estimate = None
    for k in range(n):
        tk = float(t[k])
        if sensing is not None and k % steps_per_frame == 0:
            estimate = sensing.frame(tk, x[k], tracks[k])
        if k % steps_per_replan == 0:
            if estimate is not None and not sensing.is_truth:
                belief = _extrapolate(estimate.to_target_state(down=float(tracks.down[k])), tk)
            else:
                belief = tracks[k]
            # the truth has no uncertainty to plan over: planners get an estimate only from a
            # real filter
            real = estimate is not None and not sensing.is_truth
            plan = setup.planner.plan(tk, x[k].copy(), belief,
                                      estimate=estimate if real else None)
            replans.append(_record_plan(plan, tk))
            if progress is not None:
                progress(tk)
        assert plan is not None
        u[k] = plan.control(tk, x[k])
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
               wall_time_s=time.perf_counter() - wall0,
               frames=sensing.log() if sensing is not None else None)


