"""The closed loop: target truth -> camera -> tracker -> planner -> 6-DOF plant, every plant step.

The plant is stepped at ``dt`` with the control of the active plan; the sensor takes a frame
every frame period and the tracker updates the estimate; the planner is called every replan
period ``T_s`` with the estimate (or, without a tracker, the true target state); the camera
decides visibility (cone and range) at every plant step.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from boresight.aircraft import AircraftParams, Envelope, air_relative
from boresight.aircraft import level_state as initial_state
from boresight.camera import Camera, ground_point_batch, off_axis_angle
from boresight.estimation.track import Tracker
from boresight.estimation.wind import WindEstimator
from boresight.frames import R_bv
from boresight.planning.base import Plan, Planner, SolverStats
from boresight.planning.inner_loop import InnerLoop
from boresight.plant.base import Plant
from boresight.plant.rigid_body import RigidBodyPlant
from boresight.sensor import DETECTION_KINDS, Sensor
from boresight.sim.record import FrameLog, Run, RunInfo
from boresight.target import TargetMotion

__all__ = ["Setup", "Run", "simulate", "initial_state", "steps_of", "start_run", "air_data",
           "replan", "plan_step", "record_run", "frame_log", "plan_record"]


def steps_of(period: float, dt: float, what: str) -> int:
    """``period`` as a whole number of plant steps ``dt``; a ValueError if it is not one."""
    k = round(period / dt)
    if k < 1 or abs(k * dt - period) > 1e-9 * max(1.0, period):
        raise ValueError(f"{what} of {period:g} s is not a whole number of plant steps of "
                         f"{dt:g} s")
    return int(k)


@dataclass
class Setup:
    """Everything one closed-loop run needs, as built objects (see ``sim.build``).

    ``sensor`` takes camera frames (None: no frames at all); ``tracker`` turns them into the
    estimate the planner is given (None, or ``planner_belief`` ``"truth"``: the planner is
    given the true target state; a tracker still runs and is recorded).
    ``plant`` is what flies (None: the paper's rigid body, driven by the plan's forces); an
    airframe with surfaces needs the ``inner_loop`` that flies the plan's setpoints. ``wind``
    blows (None: still air); ``planner_wind`` is the wind the planner's air-relative model is
    given: ``"estimate"`` (the on-board ``wind_estimator``), ``"truth"`` (the true steady
    wind) or ``"none"``. The generators are copied at the start of every run, so a setup
    flies the same run each time it is simulated.
    """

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
    sensor: Sensor | None = None
    tracker: Tracker | None = None
    sensor_rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    description: str = ""
    plant: Plant | None = None
    inner_loop: InnerLoop | None = None
    wind: object | None = None          # plant.wind.Wind
    wind_estimator: WindEstimator | None = None
    planner_wind: str = "estimate"
    planner_belief: str = "estimate"
    wind_rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    wind_info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.plant is None:
            self.plant = RigidBodyPlant(self.params)
        if self.plant.commands != "forces" and self.inner_loop is None:
            raise ValueError(f"the {self.plant.name} plant flies surfaces: it needs an inner "
                             "loop")
        if self.planner_wind not in ("estimate", "truth", "none"):
            raise ValueError(f"planner_wind must be estimate, truth or none, got "
                             f"{self.planner_wind!r}")

    def reset(self) -> None:
        """Planner, tracker, plant, inner loop and wind back to their starting state."""
        self.planner.reset()
        self.plant.reset()
        for part in (self.tracker, self.inner_loop):
            if part is not None:
                part.reset()

    def info(self) -> RunInfo:
        return RunInfo(name=self.name, planner=self.planner.name,
                       objective_method=self.objective_method, dt=self.dt,
                       replan_period=self.replan_period, camera=self.camera,
                       envelope=self.envelope, description=self.description,
                       planner_build=dict(getattr(self.planner, "build_info", {})),
                       plant=self.plant.name, wind=dict(self.wind_info),
                       surface_limits=tuple(getattr(getattr(self.plant, "actuators", None),
                                                    "max_deflection", ())))


def plan_record(plan: Plan, t: float) -> dict[str, float | str | bool]:
    s: SolverStats = plan.stats
    rec: dict[str, float | str | bool] = {
        "t": t, "time_ms": 1e3 * s.time_s, "iterations": s.iterations, "status": s.status,
        "success": s.success, "fallback": s.fallback, "horizon_s": plan.horizon_s}
    rec.update({f"info_{k}": float(v) for k, v in plan.info.items()
                if isinstance(v, int | float) and not isinstance(v, bool)})
    return rec


def _predicted_path(plan: Plan) -> np.ndarray:
    """The plan's predicted positions as rows ``(t, north, east, down)``; none without."""
    ps = plan.predicted_states
    if ps is None or plan.node_dt <= 0.0:
        return np.zeros((0, 4))
    ts = (plan.predicted_t if plan.predicted_t is not None
          else plan.t0 + plan.node_dt * np.arange(len(ps)))
    return np.column_stack([ts, ps[:, 0:3]])


def simulate(setup: Setup, progress: Callable[[float], None] | None = None) -> Run:
    """Run the closed loop for ``setup.duration`` seconds (from the setup's starting state).

    Parameters
    ----------
    progress : optional callback receiving the simulated time after each replan period.
    """
    wall0 = time.perf_counter()
    rng = start_run(setup)
    n = steps_of(setup.duration, setup.dt, "the duration")
    every_replan = steps_of(setup.replan_period, setup.dt, "the replan period")
    sensor, tracker, inner = setup.sensor, setup.tracker, setup.inner_loop
    every_frame = steps_of(sensor.period, setup.dt, "the camera frame period") if sensor else 0
    wind = setup.wind
    t = np.arange(n + 1) * setup.dt
    x = np.empty((n + 1, 12))
    u = np.zeros((n + 1, 6))
    horizon = np.full(n + 1, np.nan)
    winds = np.zeros((n + 1, 3))
    surfaces = np.full((n + 1, 4), np.nan) if inner is not None else None
    setpoints = np.full((n + 1, 3), np.nan) if inner is not None else None
    x[0] = setup.x0
    tracks = setup.target.states(t)
    replans: list[dict[str, float | str | bool]] = []
    frames: list[tuple] = []
    predicted: list[tuple[float, np.ndarray]] = []
    plan: Plan | None = None
    estimate = None
    for k in range(n):
        tk = float(t[k])
        truth = tracks[k]
        w_k, x_air = air_data(setup, tk, x[k])
        if w_k is not None:
            winds[k] = w_k
        if sensor is not None and k % every_frame == 0:
            det = sensor.frame(x[k], truth, rng)
            if tracker is not None:
                estimate = tracker.step(tk, det.z, det.pose)
                acc = -1 if estimate.accepted is None else int(bool(estimate.accepted))
                frames.append((tk, estimate.mean, estimate.cov, truth.x,
                               DETECTION_KINDS.index(det.kind), acc, estimate.nis, det.z))
            else:
                frames.append((tk, truth.x, np.zeros((4, 4)), truth.x,
                               DETECTION_KINDS.index(det.kind), -1, math.nan, det.z))
        if k % every_replan == 0:
            w_plan = _planner_wind(setup, wind, setup.wind_estimator)
            belief = estimate if setup.planner_belief == "estimate" else None
            plan = replan(setup, tk, x[k], belief, truth, w_plan,
                          measured_air_velocity(setup, x_air))
            replans.append(plan_record(plan, tk))
            predicted.append((tk, _predicted_path(plan)))
            if progress is not None:
                progress(tk)
        assert plan is not None
        horizon[k] = plan.horizon_s
        x[k + 1], u[k], delta, sp = plan_step(setup, plan, tk, x[k], x_air, winds[k])
        if inner is not None:
            surfaces[k], setpoints[k] = delta, sp
        if not np.all(np.isfinite(x[k + 1])):
            raise FloatingPointError(f"plant state became non-finite at t = {t[k + 1]:.2f} s")
    if progress is not None:
        progress(setup.duration)
    kind = tracker.kind if tracker is not None else "truth"
    reinit = tuple(tracker.reinit_times) if tracker is not None else ()
    return record_run(setup, t, x, u, tracks, horizon, winds, surfaces, setpoints,
                      frame_log(frames, sensor, kind, reinit) if sensor is not None else None,
                      replans, predicted, time.perf_counter() - wall0)


def start_run(setup: Setup) -> np.random.Generator:
    """Put ``setup`` back to its start (planner, tracker, plant, inner loop, wind and wind
    estimate) and return a fresh copy of the sensor's generator for the run."""
    setup.reset()
    wind, west = setup.wind, setup.wind_estimator
    if wind is not None:
        wind_rng = copy.deepcopy(setup.wind_rng)
        wind.reset(wind_rng)
        if west is not None:
            west.reset(np.random.default_rng(wind_rng.integers(2**63)))
    return copy.deepcopy(setup.sensor_rng)


def air_data(setup: Setup, tk: float, xk: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    """One plant step's wind (None in still air) and the measured air data: the state with its
    body velocity relative to the air. The on-board wind estimate takes the step in."""
    if setup.wind is None:
        return None, xk
    w = setup.wind.step(tk, -xk[2], R_bv(xk[6], xk[7], xk[8]))
    x_air = air_relative(xk, w)
    if setup.wind_estimator is not None:
        setup.wind_estimator.update(xk, x_air, setup.dt)
    return w, x_air


def replan(setup: Setup, tk: float, xk: np.ndarray, estimate, truth,
           w_plan: np.ndarray | None, air_velocity: np.ndarray | None = None) -> Plan:
    """Call the planner at ``tk`` from the state ``xk``: the filter's belief (on the plane the
    filter assumes) or, without an estimate, the truth; the state made air-relative for the
    wind the planner is given (``w_plan``, None: none, the ground velocity taken for the air
    velocity): its body velocity is the measured ``air_velocity`` when there is one, else the
    ground velocity less ``w_plan``.

    Why the measured air velocity: ``w_plan`` is a *steady* wind, so the ground velocity less
    it carries every gust -- in moderate turbulence 15-30 deg of angle of attack or 10 deg of
    sideslip that the wing is not flying -- and the planner would plan to correct a state the
    aircraft is not in (and find it infeasible). The air data give the angle of attack,
    sideslip and airspeed the aircraft has; the gust is then an error of the predicted ground
    track, which the next replan corrects."""
    if estimate is not None:
        belief = estimate.to_target_state(down=setup.tracker.plane_down).predicted(tk)
    else:
        belief = truth
    if w_plan is None:
        x_nav = xk.copy()
    elif air_velocity is not None:
        x_nav = np.array(xk, dtype=float)
        x_nav[3:6] = air_velocity
    else:
        x_nav = air_relative(xk, w_plan)
    return setup.planner.plan(tk, x_nav, belief, estimate=estimate, wind=w_plan)


def measured_air_velocity(setup: Setup, x_air: np.ndarray) -> np.ndarray | None:
    """The body air velocity the planner starts from in wind, for an airframe the air pushes
    (a plant flown through the inner loop): the air data the on-board wind estimate took in
    this step (``planner.wind: estimate``), the true one (``truth``). None in still air,
    wind-blind, and for the paper's rigid body, whose commanded forces the air does not change:
    its ground velocity less the steady wind is the state its own model flies (measured: with
    the air data its replans fell back 97 times in 1 200 at 10 m/s against 20, in view 0.787
    against 0.886; the Aerosonde's 53 -> 2, 0.639 -> 0.716)."""
    if setup.wind is None or setup.planner_wind == "none" or setup.inner_loop is None:
        return None
    west = setup.wind_estimator
    if setup.planner_wind == "estimate" and west is not None and west.air_velocity is not None:
        return west.air_velocity.copy()
    return np.asarray(x_air[3:6], dtype=float).copy()


def plan_step(setup: Setup, plan: Plan, tk: float, xk: np.ndarray, x_air: np.ndarray,
              w_k: np.ndarray):
    """Fly one plant step on ``plan``: ``(x_next, u, surfaces, setpoint)``. The paper's rigid
    body takes the plan's forces (surfaces and setpoint None); an airframe flies the plan's
    setpoint through the inner loop (``setpoint`` is ``(roll, pitch, airspeed)``)."""
    plant, inner = setup.plant, setup.inner_loop
    if inner is None:      # the paper's direct path: the plan's forces and moments
        u = plan.control(tk, x_air)
        return plant.step(xk, u, w_k, setup.dt), u, None, None
    sp = plan.setpoint(tk, x_air)  # an airframe: the plan's setpoints through the inner loop
    x_next = plant.step(xk, inner.command(sp, x_air, setup.dt), w_k, setup.dt)
    return x_next, plant.forces(xk, w_k), plant.delta, (sp.roll, sp.pitch, sp.airspeed)


def record_run(setup: Setup, t: np.ndarray, x: np.ndarray, u: np.ndarray, tracks,
               horizon: np.ndarray, winds: np.ndarray, surfaces: np.ndarray | None,
               setpoints: np.ndarray | None, frames: FrameLog | None,
               replans: list[dict[str, float | str | bool]],
               predicted: list[tuple[float, np.ndarray]], wall_time_s: float) -> Run:
    """The run record of a flown run: the last row repeats the last control, and the camera's
    visibility (cone and range), off-axis angle and ground point on the plant grid."""
    n = len(t) - 1
    u[n] = u[n - 1]
    horizon[n] = horizon[n - 1]
    winds[n] = winds[n - 1]
    if surfaces is not None:
        surfaces[n], setpoints[n] = surfaces[n - 1], setpoints[n - 1]
    target = np.column_stack([tracks.north, tracks.east, tracks.down, tracks.speed,
                              tracks.heading])
    cam = setup.camera
    p_u, att = x[:, 0:3].T, x[:, 6:9].T
    p_t = target[:, 0:3].T
    xi = off_axis_angle(p_u, att, p_t, cam.mount)
    rng_m = np.linalg.norm(p_t - p_u, axis=0)
    visible = (xi <= cam.fov / 2.0) & (rng_m <= cam.max_range)
    ground = ground_point_batch(p_u, att, cam.mount).T
    return Run(info=setup.info(), t=t, x=x, u=u, target=target, xi=np.asarray(xi),
               visible=visible, slant_range=rng_m, ground=ground, horizon=horizon,
               replans=replans, wall_time_s=wall_time_s, frames=frames,
               wind=winds, surfaces=surfaces, setpoints=setpoints, predicted=predicted)


def _planner_wind(setup: Setup, wind: object | None,
                  west: WindEstimator | None) -> np.ndarray | None:
    """The steady wind the planner's model is given (None: none at all)."""
    if wind is None or setup.planner_wind == "none":
        return None
    if setup.planner_wind == "truth" or west is None:
        return np.asarray(wind.steady_ned, dtype=float)
    return west.estimate.copy()


def frame_log(rows: list[tuple], sensor: Sensor, kind: str,
              reinit: tuple[float, ...] = ()) -> FrameLog:
    """The frame records of a run: rows ``(t, mean, cov, truth, kind index, accepted, nis,
    z)``; ``kind`` names the estimator (``"truth"``: none)."""
    if not rows:
        z = np.zeros((0,))
        return FrameLog(z, np.zeros((0, 4)), np.zeros((0, 4, 4)), np.zeros((0, 4)),
                        z.astype(int), z.astype(int), z, kind, sensor.period, reinit,
                        np.zeros((0, 2)))
    t, mean, cov, truth, det, acc, nis, uv = zip(*rows, strict=True)
    pixels = np.array([(math.nan, math.nan) if p is None else p for p in uv], dtype=float)
    return FrameLog(np.array(t), np.array(mean), np.array(cov), np.array(truth), np.array(det),
                    np.array(acc), np.array(nis, dtype=float), kind, sensor.period, reinit,
                    pixels)
