"""The MPC planner of Sun & Pack §III, §V and §VI: a small coordinator of the NLP
(:mod:`.transcription`), IPOPT (:mod:`.solver`), the receding-horizon policy
(:mod:`.receding`) and recapture (:mod:`.recapture`).

Each replan (i) scores the shifted previous solution and, when the last solve was rejected or
the shifted plan has the predicted target in view at no node (``guesses``), constant-bank
autopilot rollouts (straight, left, right);
(ii) starts from the best -- the shifted plan unless a guess beats it by ``switch_margin``;
(iii) runs ONE IPOPT solve from it (primal + dual warm start for the shifted plan) capped at
``max_iter`` iterations (``max_cold_iter`` from a guess) -- an iteration cap, so a run repeats on
a loaded machine; (iv) flies the solution if it converged, else the iterate if its shooting
defects are small, it keeps the envelope on the sub-steps and scores no worse than its start,
else the best candidate; (v) with ``retry_from_rollouts``, if none of that passes after a
solve from the shifted plan, solves once more from the best rollout. The first call solves
from every guess and keeps the best. A planner never raises: on an exception the shifted
previous plan (if still safe from the real state), then the ``fallback`` planner is flown
(``SolverStats.fallback=True``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from boresight.aircraft import AircraftParams, Envelope
from boresight.camera import Camera, Mount
from boresight.estimation.base import Estimate
from boresight.planning.base import (
    Plan,
    Planner,
    SolverStats,
    resample_uniform,
    shift_plan,
    with_stats,
)
from boresight.planning.horizon import FixedHorizon, HorizonPolicy
from boresight.planning.inner_loop import Setpoint
from boresight.planning.mpc.recapture import (
    TypicalSpeed,
    is_lost,
    node_targets,
    oracle_targets,
    speed_through_air,
)
from boresight.planning.mpc.receding import (
    Candidate,
    Receding,
    Solution,
)
from boresight.planning.mpc.recovery import start_bounds
from boresight.planning.mpc.settings import MPCSettings
from boresight.planning.mpc.solver import Solvers, ipopt_split_ms, solve
from boresight.planning.mpc.transcription import Transcription
from boresight.target import TargetState

__all__ = ["MPCPlanner", "warmup"]


class MPCPlanner:
    """Receding-horizon planner over body forces and moments (see the module doc).

    ``on_build(message)`` is told (instead of printing) when the solver is compiled, or when
    compiling failed and the slower virtual machine solves instead (:attr:`build_info`).
    """

    name = "mpc"

    def __init__(self, params: AircraftParams, envelope: Envelope, camera: Camera,
                 settings: MPCSettings | None = None,
                 horizon_policy: HorizonPolicy | None = None, fallback: Planner | None = None,
                 on_build: Callable[[str], None] | None = None,
                 replan_period: float = 1.0) -> None:
        self.params, self.env, self.camera = params, envelope, camera
        self.s = settings or MPCSettings()
        self.horizon_policy = horizon_policy or FixedHorizon(20.0)
        if fallback is None:
            from boresight.planning.baselines import BaselinePlanner

            fallback = BaselinePlanner(params, envelope, camera)
        self.fallback = fallback
        #: the target's true motion, ``oracle(t) -> TargetState``, for ``target_path: oracle``
        self.oracle: Callable[[float], TargetState] | None = None
        t0 = time.perf_counter()
        self.tr = Transcription(params, envelope, self.s, on_build)
        self.solvers = [Solvers(v, self.s.solver, self.tr, self.s.receding.accept_defect)
                        for v in self.tr.variants]
        self.receding = Receding(self.tr, params, envelope, self.s.receding, camera,
                                 replan_period)
        self.build_time_s = time.perf_counter() - t0
        sv = self.s.solver
        #: wall-clock budget of one replan: a fraction of the replan period (or a set cap)
        self.budget_s = sv.max_solve_time_s or sv.deadline_fraction * replan_period
        self.reset()

    @property
    def compiled_now(self) -> bool:
        return self.tr.compiled_now

    @property
    def build_info(self) -> dict[str, Any]:
        """How the solver was built, for the run record (``metrics.json``)."""
        jit = self.s.solver.jit
        return {"jit": jit, "compiled": jit and self.tr.codegen_error is None,
                "codegen_error": self.tr.codegen_error, "build_time_s": self.build_time_s}

    def reset(self) -> None:
        self._prev: Solution | None = None      # last iterate: the next warm start
        self._prev_plan: Plan | None = None     # the last plan of this planner's own
        self._flown: Plan | None = None         # what flies now (the fallback planner's too)
        self._u_last = np.zeros(6)
        self._t_solved = -math.inf
        self._rejected = False
        self.typical_speed = TypicalSpeed(self.s.reward.speed_window_s)
        self.horizon_policy.reset()

    def plan(self, t: float, own_state: np.ndarray, target: TargetState,
             estimate: Estimate | None = None, wind: np.ndarray | None = None) -> Plan:
        t_start = self._t_start = time.perf_counter()
        x0 = np.asarray(own_state, dtype=float)
        self._wind = None if wind is None else np.asarray(wind, dtype=float)
        self.receding.wind = np.zeros(3) if wind is None else self._wind
        seen = bool(self.camera.sees(x0[:3], x0[6:9], target.p_ned))
        lost = is_lost(t, estimate, self.s.recapture)
        T = float(self.horizon_policy.update(t, np.array([target.north, target.east]), seen))
        dt = T / self.tr.N
        if self._flown is not None:   # the control the aircraft flies now
            self._u_last = np.asarray(self._flown.control(t - 1e-6, x0), dtype=float)
        self._iters, self._status = 0, "no solve"
        self._speed = self.typical_speed(t, speed_through_air(float(target.speed),
                                                              float(target.heading), self._wind))
        try:
            flown, info = self._replan(t, dt, x0, target, estimate, seen, lost)
        except Exception as exc:  # noqa: BLE001 - a planner must never raise
            self._rejected = True
            return self._fallback_plan(t, x0, target, t_start, f"exception: {exc}", T)
        X, U = self.tr.unpack(flown.w)
        converged = flown.name == "solve" and info.pop("converged")
        feedback = setpoint_law = None
        if flown.bank is not None:    # a rollout guess is flown as its own autopilot law
            ap, bank, va = self.receding.autopilot, flown.bank, flown.va

            def feedback(tk: float, x: np.ndarray) -> np.ndarray:
                return ap.control(x, bank, 0.0, va)

            def setpoint_law(tk: float, x: np.ndarray) -> Setpoint:
                return Setpoint(bank, math.atan2(x[5], x[3]), va)   # level flight path

        st = self._status if flown.name == "solve" else f"{flown.name} ({self._status})"
        plan = Plan(t0=t, horizon_s=T, node_dt=dt, controls=U, feedback=feedback,
                    setpoint_law=setpoint_law, predicted_states=np.vstack([x0, X]),
                    stats=SolverStats(time_s=time.perf_counter() - t_start,
                                      iterations=self._iters, status=st, success=converged,
                                      fallback=flown.name != "solve"), info=info)
        t_s, lens = self.tr.node_times()
        if np.ptp(lens) > 1e-12:   # Plan takes a uniform control grid
            plan.controls = resample_uniform(U, dt, lens)
            plan.node_dt = dt * float(np.min(lens))
            plan.predicted_t = t + dt * np.r_[0.0, t_s + lens]
        self._prev_plan = self._flown = plan
        self._t_solved = t
        return plan

    def _replan(self, t: float, dt: float, x0: np.ndarray, target: TargetState,
                estimate: Estimate | None, seen: bool,
                lost: bool) -> tuple[Candidate, dict[str, Any]]:
        """Candidates, one solve, and the choice of what is flown."""
        s, tr, rc = self.s, self.tr, self.receding
        recap = lost and estimate is not None and len(self.solvers) > 1
        var = self.solvers[1 if recap else 0]
        t_s, lens = tr.node_times()
        bounds = dt * np.r_[t_s, t_s[-1] + lens[-1]]
        path = node_targets(t, bounds, target.predicted(t), estimate, s.recapture, recap,
                            s.reward.tau_uncertainty, self.camera.fov, -float(x0[2]))
        if s.recapture.path == "oracle":
            if self.oracle is None:
                raise ValueError("target_path 'oracle' needs the target's motion "
                                 "(MPCPlanner.oracle)")
            path = oracle_targets(self.oracle, t, bounds, path)
        rate = s.reward.tau_rate + path.tau_rate_extra

        def params(tau: float) -> np.ndarray:
            return tr.parameters(x0, self._u_last, path, dt, tau, rate, self.camera,
                                 self._wind)

        p, p_cold = params(s.reward.tau_at(self._speed)), params(s.reward.tau_cold)
        bw = rc.bounds = start_bounds(tr, x0, p, dt)
        cands = rc.candidates(var.fg, self._prev, t, dt, x0, p, seen, lost, self._rejected,
                              path=path)
        best = start = min(cands, key=lambda c: c.score)
        if cands[0].name == "shifted" and cands[0].score <= best.score + s.receding.switch_margin:
            start = cands[0]
        # the start-up multistart has its own deadline; after the fallback planner flew, the
        # multistart again (``first_multistart``) shares the replan's
        first = not math.isfinite(self._t_solved)
        budget = s.solver.first_deadline_s if first else self.budget_s
        deadline, watch = self._t_start + budget, var.watch
        if self._prev is None and s.solver.first_multistart:
            rs = [solve(var.first, tr, c.w, p_cold, bounds=bw, watch=watch, deadline=deadline)
                  for c in cands]
            r = min([x for x in rs if x.ok] or rs, key=lambda x: x.f)
            r.iterations = sum(x.iterations for x in rs)
        elif start.lam_x is not None:
            r = solve(var.warm, tr, start.w, p, start.lam_x, start.lam_g, bw, watch, deadline)
        else:
            r = solve(var.cold, tr, start.w, p_cold, bounds=bw, watch=watch, deadline=deadline)
        self._iters, self._status = r.iterations, r.status
        try:
            flown, kept = rc.choose(var.fg, r, start, cands, p, x0, dt)
        except RuntimeError:
            if not s.receding.retry_from_rollouts or start.name != "shifted":
                raise
            # the solve from the shifted plan and every candidate failed: once more from the
            # best constant-bank rollout, before the previous plan or the fallback flies
            cands = [c for c in cands if c.bank is not None] or rc.rollouts(
                var.fg, p, x0, dt, s.receding.bank_guesses)
            start = min(cands, key=lambda c: c.score)
            r2 = solve(var.cold, tr, start.w, p_cold, bounds=bw, watch=watch,
                       deadline=deadline)
            r2.iterations += r.iterations
            r = r2
            self._iters, self._status = r.iterations, f"retry from {start.name}: {r.status}"
            flown, kept = rc.choose(var.fg, r, start, cands, p, x0, dt)
        self._prev = Solution(t, dt, kept.w, kept.lam_x, kept.lam_g, x0)
        self._rejected = flown.name != "solve"
        return flown, {"objective": flown.score, "start": start.name, "flown": flown.name,
                       "seen": float(seen), "recapture": float(recap),
                       "candidates": len(cands), "converged": r.ok,
                       "deadline_hit": float(r.deadline_hit), **ipopt_split_ms(r.stats)}

    def _fallback_plan(self, t: float, x0: np.ndarray, target: TargetState, t_start: float,
                       status: str, horizon_s: float) -> Plan:
        """The shifted previous plan if it is recent, long enough and still safe from the
        real state; else the fallback planner (which flies elsewhere: start afresh)."""
        rs = self.s.receding
        sh = shift_plan(self._prev_plan, t) if self._prev_plan is not None else None
        stats = SolverStats(time_s=0.0, iterations=self._iters, status="", success=False,
                            fallback=True)
        if (sh is not None and sh.horizon_s >= rs.min_shift_horizon_s
                and t - self._t_solved <= rs.max_open_loop_s
                and (sh.feedback is not None or self.receding.safe_open_loop(x0, t, sh))):
            self._prev_plan = self._flown = with_stats(
                sh, _stamp(stats, t_start, f"shifted ({status})"), {"fallback": 1.0}, horizon_s)
            return self._flown
        # the fallback planner flies: the old plan is no longer one to shift or replay
        self._prev, self._prev_plan = None, None
        fb = self.fallback.plan(t, x0, target, wind=self._wind)
        self._flown = with_stats(fb, _stamp(stats, t_start, f"fallback {self.fallback.name} "
                                                            f"({status})"), {"fallback": 2.0},
                                 horizon_s)
        return self._flown


def _stamp(stats: SolverStats, t_start: float, status: str) -> SolverStats:
    return SolverStats(time_s=time.perf_counter() - t_start, iterations=stats.iterations,
                       status=status, success=False, fallback=True)


def warmup(params: AircraftParams | None = None, settings: MPCSettings | None = None,
           on_build: Callable[[str], None] | None = None) -> float:
    """Build (and, if not cached, compile) the solver for ``params``/``settings`` once, so
    later planners start instantly. Returns the build time [s]. Any envelope/camera works:
    they are NLP parameters."""
    pl = MPCPlanner(params or AircraftParams.aerosonde(), Envelope(),
                    Camera(Mount(math.radians(90.0)), fov=math.radians(60.0)), settings,
                    on_build=on_build)
    return pl.build_time_s
