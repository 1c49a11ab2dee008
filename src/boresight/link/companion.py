"""``boresight fly``: the on-board side. It reads the aircraft's state from the autopilot,
takes the camera's detections, runs the scenario's filter and planner in real time and
streams SET_ATTITUDE_TARGET from the plan in force.

One loop (this thread) owns the link: each state the autopilot reports (a position message
after an attitude, :class:`~boresight.link.state.StateAdapter`) first takes in the camera frame
of its time, if it is on the frame grid (a detection that arrived before it, or none: a frame
lost on the link is a frame without a detection), then asks for a new plan when a replan is due
(the planner runs in its own thread, :class:`~boresight.link.worker.PlannerWorker`; the loop
waits for it at most ``plan_wait_s``), then sends the setpoint of the plan in force for that
state. When no state comes, the newest one's setpoint is sent again at ``min_rate_hz`` so the
autopilot's offboard stream does not lapse. The offboard mode is asked for once setpoints
flow; when the autopilot leaves it, again only after the link was interrupted (states stopped
for longer than the offboard timeout: the autopilot's failsafe, not a pilot's switch, took it
out; ``reengage="auto"``), or always, or never. TIMESYNC maps the local clock
to the autopilot's (:mod:`boresight.link.timesync`); setpoints are stamped with the autopilot's
time they leave at.

Times: the run's clock is the autopilot's boot clock (``clock="vehicle"``, as the simulated
vehicle keeps it), or starts at the first state received (``clock="start"``, for an autopilot
booted long before the run).
"""

from __future__ import annotations

import math
import select
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from boresight.camera import Pose
from boresight.config import Scenario
from boresight.link.flightlog import SETPOINT_COLUMNS, quantiles
from boresight.link.modes import (
    FLAVOURS,
    MAV_AUTOPILOT_INVALID,
    MAV_CMD_DO_SET_MODE,
    MAV_CMD_SET_MESSAGE_INTERVAL,
    MAV_STATE_POWEROFF,
    MAV_TYPE_GCS,
    MAV_TYPE_ONBOARD_CONTROLLER,
    flavour_of,
)
from boresight.link.setpoints import SetpointSource
from boresight.link.state import AircraftState, StateAdapter
from boresight.link.timesync import TimeSync
from boresight.link.wire import attitude_target_msg, read_detection
from boresight.link.worker import PlannerWorker
from boresight.sim.closed_loop import Setup, plan_record, replan

__all__ = ["FlyOptions", "CompanionError", "Companion"]


class CompanionError(RuntimeError):
    """The companion could not fly (no autopilot answered, or the link was lost)."""


@dataclass(frozen=True)
class FlyOptions:
    autopilot: str = "auto"          # whose mode semantics: auto (from HEARTBEAT), px4, ardupilot
    clock: str = "vehicle"           # vehicle: the autopilot's boot clock; start: 0 at 1st state
    min_rate_hz: float = 20.0
    connect_timeout_s: float = 30.0
    link_timeout_s: float = 15.0
    reengage: str = "auto"           # auto (after a link interruption), always, never
    interruption_s: float = 0.5      # no state for this long (autopilot clock): interrupted
    plan_wait_s: float = 0.005


class Companion:
    """The on-board loop over one connection (see the module docstring)."""

    def __init__(self, sc: Scenario, setup: Setup, conn: Any, opts: FlyOptions,
                 say: Callable[[str], None] = lambda s: None) -> None:
        if setup.tracker is None or setup.sensor is None:
            raise ValueError("the link carries camera detections, not the target's true "
                             "state: the scenario needs estimator.kind ekf or ukf")
        if setup.planner_belief != "estimate":
            raise ValueError("planner.belief: truth needs the simulation's true target; over "
                             "the link the planner flies on the filter's estimate")
        self.sc, self.setup, self.conn, self.mav, self.opts, self.say = (
            sc, setup, conn, conn.mav, opts, say)
        setup.reset()
        self.adapter, self.sync, self.source = StateAdapter(), TimeSync(), SetpointSource(setup)
        self.worker = PlannerWorker(self._plan)
        self.target: tuple[int, int] | None = None
        self.flavour = FLAVOURS.get(opts.autopilot)
        self.vehicle_mode: int | None = None
        self.epoch: float | None = 0.0 if opts.clock == "vehicle" else None
        self.state: AircraftState | None = None
        self.primed: AircraftState | None = None
        self.t: float | None = None
        self.plan, self.plan_version, self.plan_wall = None, 0, 0.0
        self.next_replan = -math.inf
        self.pending: tuple[np.ndarray | None] | None = None
        self.last_frame_t = -math.inf
        self.estimate = setup.tracker.estimate   # the cue, until a frame comes
        self.plans: list[dict[str, Any]] = []
        self.setpoints: list[tuple[float, ...]] = []
        self.estimates: list[tuple[float, ...]] = []
        self.events: list[dict[str, Any]] = []
        self.setpoint_errors: list[str] = []
        self.sent = self.repeats = self.mode_requests = 0
        self.in_offboard = False       # the autopilot has been in the offboard mode ...
        self.interrupted = True        # ... and the link has been interrupted since (or never)
        self.last_send = self.last_msg = self.first_send = -math.inf
        self.max_gap = 0.0
        self._timers = {"heartbeat": -math.inf, "timesync": -math.inf, "mode": -math.inf}
        self.done: str | None = None
        self.wall0 = time.perf_counter()

    # --- the loop ---------------------------------------------------------------------------
    def run(self) -> str:
        """Fly until the autopilot ends the run, the scenario's duration passes or the link is
        lost; the reason. Raises CompanionError when no autopilot answers at all."""
        self._connect()
        self.worker.start()
        try:
            while self.done is None:
                now = time.perf_counter()
                for m in self._read():
                    self._handle(m, now)
                self._tick(time.perf_counter())
                if self.worker.version != self.plan_version:
                    self._take_plan()
                    if self.state is not None:
                        self._send(self.state, repeat=True)
                fds = [self.worker] + ([self.conn.fd] if self.conn.fd is not None else [])
                select.select(fds, [], [], 0.01 if self.conn.fd is not None else 0.002)
                self.worker.drain()
        except KeyboardInterrupt:
            self.done = "interrupted"
        finally:
            self.worker.stop()
        return self.done

    def _connect(self) -> None:
        deadline = time.perf_counter() + self.opts.connect_timeout_s
        while self.target is None:
            now = time.perf_counter()
            if now > deadline:
                raise CompanionError(f"no heartbeat from an autopilot within "
                                     f"{self.opts.connect_timeout_s:g} s")
            self._beat(now)
            for m in self._read():
                if m.get_type() == "HEARTBEAT" and m.autopilot != MAV_AUTOPILOT_INVALID \
                        and m.type not in (MAV_TYPE_GCS, MAV_TYPE_ONBOARD_CONTROLLER):
                    self.target = (m.get_srcSystem(), m.get_srcComponent())
                    self.flavour = self.flavour or flavour_of(m.autopilot) or FLAVOURS["px4"]
                    self._heartbeat(m, now)
            time.sleep(0.01)
        self.say(f"autopilot {self.target[0]}/{self.target[1]} ({self.flavour.name} semantics)")
        hz = {30: 1.0 / self.setup.dt, 32: 1.0 / self.setup.dt, 74: 10.0, 231: 5.0, 242: 1.0}
        for msg_id, rate in hz.items():      # what the loop needs, as often as it needs it
            self.mav.command_long_send(*self.target, MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id,
                                       1e6 / rate, 0, 0, 0, 0, 0)

    def _read(self) -> list[Any]:
        out = []
        while True:
            m = self.conn.recv_msg()
            if m is None:
                return out
            if m.get_type() != "BAD_DATA":
                out.append(m)

    # --- messages ---------------------------------------------------------------------------
    def _handle(self, m: Any, now: float) -> None:
        if self.target is None or m.get_srcSystem() != self.target[0]:
            return
        self.last_msg = now
        kind = m.get_type()
        if kind == "HEARTBEAT":
            if m.get_srcComponent() == self.target[1]:
                self._heartbeat(m, now)
        elif kind == "TIMESYNC":
            ns = time.perf_counter_ns()
            if m.tc1 == 0:                    # the autopilot's request: answer it
                self.mav.timesync_send(ns, m.ts1)
            else:
                self.sync.answer(m.tc1, m.ts1, ns)
        elif kind == "CAMERA_TRACKING_IMAGE_STATUS":
            cam = self.setup.camera
            self.pending = (read_detection(m, cam.width_px, cam.height_px),)
        elif kind == "STATUSTEXT":
            text = m.text if isinstance(m.text, str) else m.text.decode(errors="replace")
            self.events.append({"wall_s": now - self.wall0, "t_s": self.t, "text": text})
            self.say(f"autopilot: {text}")
        elif kind == "COMMAND_ACK":
            self.events.append({"wall_s": now - self.wall0, "t_s": self.t,
                                "ack": int(m.command), "result": int(m.result)})
        else:
            st = self.adapter.feed(m, now)
            if st is not None:
                self._on_state(st)

    def _heartbeat(self, m: Any, now: float) -> None:
        mode = int(m.custom_mode)
        if mode != self.vehicle_mode:
            name = self.flavour.mode_name(mode) if self.flavour else str(mode)
            self.events.append({"wall_s": now - self.wall0, "t_s": self.t, "mode": name})
            if self.vehicle_mode is not None:
                self.say(f"autopilot mode: {name}")
            self.vehicle_mode = mode
        if self.flavour is not None and mode == self.flavour.offboard_mode:
            self.in_offboard, self.interrupted = True, False
        if int(m.system_status) == MAV_STATE_POWEROFF and self.t is not None:
            self.done = "the vehicle ended the run"

    def _on_state(self, st: AircraftState) -> None:
        if self.primed is None:   # the first state only primes: its frame report may have
            self.primed = st      # come just before we listened
            return
        if self.epoch is None:
            self.epoch = st.t
        t = st.t - self.epoch
        if self.t is not None and t < self.t - 1.0:     # the autopilot's clock went back
            self.say("the autopilot's clock went back (a reboot?): replanning from now")
            self.next_replan, self.last_frame_t = -math.inf, -math.inf
        if self.state is not None and (st.wall - self.state.wall) * abs(self.sync.rate) \
                > self.opts.interruption_s:
            self.interrupted = True
            self.events.append({"wall_s": st.wall - self.wall0, "t_s": t,
                                "link": "states again after a gap"})
        self.state, self.t = st, t
        self._frame(t, st)
        if t >= self.next_replan - 1e-9:
            period = self.setup.replan_period
            self.next_replan = (math.floor(t / period + 1e-9) + 1) * period
            self.worker.submit((t, st, self.estimate, self._planner_wind(st)))
            if self.plan is None:             # nothing to fly yet: wait for the first plan
                while self.worker.version == 0 and not self.worker.errors:
                    self.worker.wait(0, 0.5)
                if self.worker.errors and self.worker.version == 0:
                    raise CompanionError(f"the first plan failed: {self.worker.errors[0]}")
            else:
                self.worker.wait(self.plan_version, self.opts.plan_wait_s)
            if self.worker.version != self.plan_version:
                self._take_plan()
        if self.plan is not None:
            self._send(st)

    def _frame(self, t: float, st: AircraftState) -> None:
        """The camera frame of the newest frame time up to ``t`` (once per frame)."""
        period, half = self.setup.sensor.period, 0.5 * self.setup.dt
        t_f = math.floor(t / period + 1e-6) * period
        on_grid = t - t_f < half
        if (self.pending is None and not on_grid) or t_f <= self.last_frame_t + half:
            self.pending = None
            return
        z = self.pending[0] if self.pending is not None else None
        self.pending = None
        self.last_frame_t = t_f
        e = self.setup.tracker.step(t_f, z, Pose(st.x[0:3], st.x[6:9]))
        self.estimate = e
        acc = -1 if e.accepted is None else int(bool(e.accepted))
        uv = (math.nan, math.nan) if z is None else (float(z[0]), float(z[1]))
        self.estimates.append((t_f, int(z is not None), *uv, *e.mean, *np.diag(e.cov), acc,
                               e.nis))

    def _planner_wind(self, st: AircraftState) -> np.ndarray | None:
        mode = self.setup.planner_wind
        if mode == "none":
            return None
        if mode == "truth":
            return None if self.setup.wind is None else np.asarray(self.setup.wind.steady_ned)
        return st.wind

    # --- planning and setpoints --------------------------------------------------------------
    def _plan(self, job: tuple) -> tuple:
        t, st, estimate, wind = job
        t0 = time.perf_counter()
        plan = replan(self.setup, t, st.x, estimate, None, wind)
        return plan, t, st, time.perf_counter() - t0

    def _take_plan(self) -> None:
        self.plan_version, (plan, t, st, solve_s) = self.worker.latest()
        self.plan, self.plan_wall = plan, time.perf_counter()
        rec = plan_record(plan, t)
        rec.update({"state_to_plan_ms": 1e3 * (self.plan_wall - st.wall),
                    "wall_solve_ms": 1e3 * solve_s})
        self.plans.append(rec)

    def vehicle_now(self, wall: float) -> float:
        """The autopilot's boot time [s] now, by TIMESYNC (before it: the newest state's)."""
        if self.sync.synced:
            return self.sync.remote(wall)
        st = self.state
        return math.nan if st is None else st.t + (wall - st.wall)

    def _send(self, st: AircraftState, repeat: bool = False) -> None:
        try:
            sp = self.source(self.plan, self.t, st.x, st.wind)
        except Exception as exc:  # noqa: BLE001 - one bad evaluation must not end the flight
            self.setpoint_errors.append(f"t = {self.t:.2f} s: {type(exc).__name__}: {exc}")
            if len(self.setpoint_errors) == 1:
                self.say(f"warning: no setpoint from the plan: {self.setpoint_errors[0]}")
            return
        if not SetpointSource.finite(sp):
            return
        now = time.perf_counter()
        t_v = self.vehicle_now(now)
        stamp = 0 if not math.isfinite(t_v) else max(int(round(1e3 * t_v)), 0)
        self.mav.send(attitude_target_msg(self.mav, self.target, stamp, sp.roll, sp.pitch,
                                          sp.yaw, sp.rates, sp.thrust))
        wire = time.perf_counter()
        if self.sent:
            self.max_gap = max(self.max_gap, wire - self.last_send)
        else:
            self.first_send = wire
        self.sent += 1
        self.repeats += int(repeat)
        self.last_send = wire
        mask = (7 if sp.rates is None else 0)
        p, q, r = sp.rates or (math.nan,) * 3
        self.setpoints.append((self.t, t_v - (self.epoch or 0.0), sp.roll, sp.pitch, sp.yaw, p,
                               q, r, sp.thrust, mask, sp.airspeed, 1e3 * (wire - st.wall),
                               1e3 * (t_v - st.t), self.t - self.plan.t0, int(repeat)))

    # --- timers ----------------------------------------------------------------------------
    def _beat(self, now: float) -> None:
        if now - self._timers["heartbeat"] >= 1.0:
            self._timers["heartbeat"] = now
            self.mav.heartbeat_send(MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, 4)

    def _tick(self, now: float) -> None:
        self._beat(now)
        sync_every = 0.1 if self.sync.stats()["samples"] < 20 else 0.2
        if now - self._timers["timesync"] >= sync_every:
            self._timers["timesync"] = now
            self.mav.timesync_send(*self.sync.request(time.perf_counter_ns()))
        floor = 1.0 / (self.opts.min_rate_hz * max(self.sync.rate, 1.0))  # autopilot's clock
        if self.plan is not None and self.state is not None and now - self.last_send >= floor:
            self._send(self.state, repeat=True)
        f = self.flavour
        if self.plan is not None and self.sent >= 5 and self.vehicle_mode != f.offboard_mode \
                and self._may_ask() \
                and now - self._timers["mode"] >= 0.5:
            self._timers["mode"] = now
            self.mode_requests += 1
            self.mav.command_long_send(*self.target, MAV_CMD_DO_SET_MODE, 0, 1, *f.offboard,
                                       0, 0, 0, 0, 0)
        if now - self.last_msg > self.opts.link_timeout_s and self.t is not None:
            self.done = "link lost"
        if self.t is not None and self.t >= self.sc.duration_s:
            self.done = "the scenario's duration has passed"
            self.mav.command_long_send(*self.target, MAV_CMD_DO_SET_MODE, 0, 1, *f.loiter,
                                       0, 0, 0, 0, 0)

    def _may_ask(self) -> bool:
        """Whether to ask for the offboard mode now that the autopilot is not in it."""
        if self.opts.reengage == "always" or not self.in_offboard:   # or not yet in it
            return True
        return self.opts.reengage == "auto" and self.interrupted

    # --- the log ---------------------------------------------------------------------------
    def stats(self) -> dict[str, Any]:
        """The link's statistics for ``link.json``."""
        sp = np.array(self.setpoints, dtype=float).reshape(-1, len(SETPOINT_COLUMNS))
        new = sp[sp[:, -1] == 0]
        span = self.last_send - self.first_send
        t_span = float(np.nanmax(sp[:, 1]) - np.nanmin(sp[:, 1])) if len(sp) > 1 else 0.0
        return {
            "autopilot": self.flavour.name if self.flavour else None,
            "target": list(self.target) if self.target else None, "clock": self.opts.clock,
            "epoch_s": self.epoch, "ended": self.done,
            "messages": dict(self.adapter.counts),
            "mavlink": {"received": int(getattr(self.conn, "mav_count", 0)),
                        "lost": int(getattr(self.conn, "mav_loss", 0))},
            "timesync": self.sync.stats(),
            "setpoints": {
                "sent": self.sent, "repeats": self.repeats,
                "rate_hz": (self.sent - 1) / span if self.sent > 1 and span > 0 else None,
                "rate_autopilot_clock_hz": (len(sp) - 1) / t_span if t_span > 0 else None,
                "max_gap_ms": 1e3 * self.max_gap,
                "state_to_wire_ms": quantiles(new[:, 11]), "state_age_ms": quantiles(new[:, 12]),
                "plan_age_s": quantiles(sp[:, 13])},
            "replans": {"count": len(self.plans), "errors": list(self.worker.errors),
                        "busy_s": self.worker.busy_s},
            "setpoint_errors": self.setpoint_errors[:20],
            "frames": len(self.estimates), "mode_requests": self.mode_requests,
            "events": self.events,
        }
