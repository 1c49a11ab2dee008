"""The receding-horizon policy around the NLP (paper §V): the shifted previous solution, the
autopilot rollouts scored as candidates, the envelope check of whatever is flown, and the
fallbacks (the shifted previous plan, checked from the real state).

Every candidate is scored with the NLP's own smooth objective evaluated numerically, plus a
large penalty on any envelope excess on the sub-step grid, after re-simulating its controls from
the measured state with the planner's own integrator (a consistent, defect-free trajectory).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from boresight.aircraft import AircraftParams, Envelope, rk4_step
from boresight.frames import R_bv
from boresight.planning.autopilot import Autopilot
from boresight.planning.base import Plan
from boresight.planning.mpc.layout import NodeTargets
from boresight.planning.mpc.lift import lift_gap
from boresight.planning.mpc.recovery import Bounds
from boresight.planning.mpc.settings import RecedingSettings
from boresight.planning.mpc.transcription import Transcription

__all__ = ["Solution", "Candidate", "Receding", "want_guesses"]


@dataclass
class Solution:
    """A solver iterate kept as the next warm start."""

    t0: float
    dt: float
    w: np.ndarray
    lam_x: np.ndarray | None
    lam_g: np.ndarray | None
    x0: np.ndarray | None = None   # the state the solution starts from


@dataclass
class Candidate:
    name: str
    w: np.ndarray            # consistent (re-simulated) trajectory
    score: float
    ok: bool                 # envelope on the sub-step grid within the accept tolerances
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    bank: float | None = None  # a rollout: flown as the autopilot feedback at this bank
    va: float = 0.0
    defect: float = 0.0        # largest scaled shooting defect


class Receding:
    """Candidates and checks on one :class:`Transcription`."""

    def __init__(self, tr: Transcription, params: AircraftParams, envelope: Envelope,
                 settings: RecedingSettings, camera: Any = None,
                 replan_period: float = 1.0) -> None:
        self.tr, self.params, self.env, self.s = tr, params, envelope, settings
        self.replan_period = replan_period   # [s] between replans (what :meth:`n_check` covers)
        self.autopilot = Autopilot(params, envelope)
        self.wind = np.zeros(3)   # steady wind of this replan (the air-relative model's)
        self.bounds: Bounds | None = None   # this replan's NLP bounds (None: the transcription's)
        self.camera = camera   # the planner's camera (:meth:`sees_ahead`; None: not judged)
        self._maps: dict[int, Any] = {}

    # --- trajectories --------------------------------------------------------------------
    def simulate(self, x0: np.ndarray, dt: float,
                 U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integrate the node controls ``U`` (the first ``len(U)`` nodes) with the planner's
        own integrator: packed states/controls and the sub-step states, (len(U) * M, 12)."""
        tr = self.tr
        N = len(U)
        _, lens = tr.node_times()
        X, Uo, subs = np.empty((N, 12)), np.clip(U, tr.u_bounds(-1), tr.u_bounds(1)), []
        x = np.asarray(x0, dtype=float)
        for k in range(N):
            xsub = np.asarray(tr.integrate(x, Uo[k], dt * lens[k], self.wind)).T
            subs.append(xsub)
            x = xsub[-1]
            X[k] = x
        return tr.pack(X, Uo), np.vstack(subs)

    def rollout(self, x0: np.ndarray, dt: float, bank: float,
                va: float) -> tuple[np.ndarray, np.ndarray]:
        """Autopilot rollout at constant bank, level pitch and airspeed ``va`` with the control
        updated every ``rollout_step_s`` or sooner (a feedback law stepped more coarsely than its
        bandwidth diverges on long nodes): node-end states and node-averaged controls
        (packed; an initial guess, not exactly consistent) and the sub-step states."""
        return self._fly(x0, dt, va, lambda k, tk, x: bank)

    def pursuit(self, x0: np.ndarray, dt: float, pos: np.ndarray, vel: np.ndarray,
                va: float) -> tuple[np.ndarray, np.ndarray]:
        """Autopilot rollout that turns toward the predicted target (``pos``, ``vel``: its
        position at each node's start and velocity over the node, as the NLP's) at level pitch
        and airspeed ``va``: bank ``pursuit_gain`` times the ground track's error to the
        target's bearing, within the largest of the ``bank_guesses``. The guess that brings
        back a target left far behind -- downwind, where a 20-s horizon of constant-bank
        rollouts never sees it again -- as :meth:`rollout` does not."""
        bank_max, gain = max(self.s.bank_guesses), self.s.pursuit_gain

        def law(k: int, tk: float, x: np.ndarray) -> float:
            aim = pos[k] + vel[k] * tk - x[:2]
            ground = np.asarray(R_bv(*x[6:9]), dtype=float) @ x[3:6] + self.wind
            err = math.remainder(math.atan2(aim[1], aim[0]) - math.atan2(ground[1], ground[0]),
                                 2.0 * math.pi)
            return max(-bank_max, min(bank_max, gain * err))

        return self._fly(x0, dt, va, law)

    def _fly(self, x0: np.ndarray, dt: float, va: float,
             bank_law: Any) -> tuple[np.ndarray, np.ndarray]:
        """The autopilot flown at ``bank_law(node, time into the node, state)`` (see
        :meth:`rollout`)."""
        X, U, subs = self._fly_nodes(x0, dt, va, bank_law, range(self.tr.N))
        return self.tr.pack(X, U), np.array(subs)

    def _fly_nodes(self, x0: np.ndarray, dt: float, va: float, bank_law: Any,
                   nodes: range) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """The autopilot flown from ``x0`` over ``nodes`` (consecutive): node-end states and
        node-averaged controls of every node (rows outside ``nodes`` unset) and the sub-step
        states of those flown."""
        tr = self.tr
        N, M = tr.N, tr.M
        _, lens = tr.node_times()
        lo, hi = tr.u_bounds(-1), tr.u_bounds(1)
        X, U, subs = np.empty((N, 12)), np.zeros((N, 6)), []
        x = np.asarray(x0, dtype=float)
        for k in nodes:
            h = dt * lens[k] / M
            n_fine = max(1, math.ceil(h / self.s.rollout_step_s - 1e-9))
            tk = 0.0
            for _ in range(M):
                for _ in range(n_fine):
                    uk = np.clip(self.autopilot.control(x, bank_law(k, tk, x), 0.0, va), lo, hi)
                    x = np.asarray(tr.step(x, uk, h / n_fine, self.wind)).ravel()
                    U[k] += uk / (M * n_fine)
                    tk += h / n_fine
                subs.append(x)
            X[k] = x
        return X, U, subs

    def shifted(self, prev: Solution | None, t: float, dt: float,
                x0: np.ndarray) -> Solution | None:
        """The previous solution moved to the new node times (primal and dual).

        Each new node takes the control (and multipliers) of the old node that holds its
        middle. Its end state is the old node-end state where the two grids meet (a whole
        number of nodes shifted: exact), else the old node's start state integrated with its
        control up to the new end (a long node split into short ones: exact up to the RK4 step);
        beyond the old horizon the last control is held, or, when that is more than
        ``hold_tail_s``, the autopilot flies on at the plan's end bank."""
        if prev is None:
            return None
        tr = self.tr
        N, M = tr.N, tr.M
        t_s, lens = tr.node_times()
        a_new, b_new = t + dt * t_s, t + dt * (t_s + lens)
        a_old, b_old = prev.t0 + prev.dt * t_s, prev.t0 + prev.dt * (t_s + lens)
        X, U = tr.unpack(prev.w)
        iu = np.clip(np.searchsorted(b_old, 0.5 * (a_new + b_new)), 0, N - 1)
        Un = U[iu]
        Xn = np.empty_like(X)
        tol = 1e-6 * max(dt, 1e-3)
        inside, beyond = [], []               # (node, start state, control, length)
        js = np.clip(np.searchsorted(b_old, b_new - tol), 0, N - 1).tolist()
        for k, j in enumerate(js):
            if b_new[k] > b_old[-1] + tol:   # beyond the old horizon: hold the control
                beyond.append(k)
            elif abs(b_old[j] - b_new[k]) <= tol:
                Xn[k] = X[j]
            else:                             # inside old node j: integrate part of it
                x = X[j - 1] if j > 0 else (prev.x0 if prev.x0 is not None else x0)
                inside.append((k, x, U[j], b_new[k] - a_old[j]))
        if inside:                            # independent of one another: one mapped call
            ks, xs, us, hs = zip(*inside, strict=True)
            ends = np.asarray(self._integrate_many(len(ks))(
                np.array(xs).T, np.array(us).T, np.array(hs)[None, :],
                np.repeat(np.reshape(self.wind, (3, 1)), len(ks), axis=1)))
            Xn[list(ks)] = ends.reshape(12, len(ks), M)[:, :, M - 1].T
        hold_s = self.s.hold_tail_s
        if beyond and hold_s is not None and b_new[-1] - b_old[-1] > hold_s:
            # the new seconds flown by the autopilot holding the plan's end bank at level
            # pitch, instead of its last forces and moments held open loop
            x = Xn[beyond[0] - 1] if beyond[0] > 0 else np.asarray(x0, dtype=float)
            bank_max = max(self.s.bank_guesses)
            bank = float(np.clip(x[6], -bank_max, bank_max))
            Xt, Ut, _ = self._fly_nodes(x, dt, self.rollout_airspeed(x), lambda k, tk, xx: bank,
                                        range(beyond[0], N))
            Xn[beyond], Un[beyond] = Xt[beyond], Ut[beyond]
            beyond = []
        for k in beyond:                      # each from the one before (the last nodes)
            x = Xn[k - 1] if k > 0 else x0
            Xn[k] = np.asarray(tr.integrate(x, Un[k], b_new[k] - a_new[k], self.wind))[:, M - 1]
        lx = prev.lam_x.reshape(N, 18)[iu].ravel() if prev.lam_x is not None else None
        lg = prev.lam_g.reshape(N, tr.g_block)[iu].ravel() if prev.lam_g is not None else None
        return Solution(t, dt, tr.pack(Xn, Un), lx, lg, x0)

    def _integrate_many(self, n: int) -> Any:
        """The node integrator mapped over ``n`` independent nodes (cached per ``n``)."""
        if n not in self._maps:
            self._maps[n] = self.tr.integrate.map(n)
        return self._maps[n]

    # --- scoring -------------------------------------------------------------------------
    def excess_ok(self, xsub: np.ndarray, x0: np.ndarray | None = None) -> tuple[bool, float]:
        """Envelope check on sub-step states: (within the accept tolerances, total excess).

        A plan that starts outside a limit (a gust, an airframe whose lift needs more angle of
        attack than the limit) is held to not going further out than its start ``x0``, or than
        the excess its start cannot avoid (this replan's ``bounds.allowance``)."""
        ex = self.env.excess(xsub.T)
        start = self.env.excess(np.asarray(x0, float)) if x0 is not None else {}
        if x0 is not None and self.bounds is not None:   # what the start cannot avoid
            for k, v in self.bounds.allowance.items():
                start[k] = max(start.get(k, 0.0), v)
        s = self.s
        bad, total = 0.0, 0.0
        for k, v in ex.items():
            if k.endswith("_N") or k.endswith("_Nm"):
                continue
            tol = (s.accept_excess_deg if k.endswith("_deg") or k.endswith("_degps") else
                   s.accept_excess_mps if k.endswith("_mps") else s.accept_excess_m)
            bad += max(v - tol - start.get(k, 0.0), 0.0)
            total += max(v - start.get(k, 0.0), 0.0)
        return bad == 0.0, total

    def n_check(self, dt: float) -> int:
        """Nodes that cover what may be flown open loop (``max_open_loop_s`` + one replan
        period)."""
        t_s, lens = self.tr.node_times()
        ends = dt * (t_s + lens)
        reach = self.s.max_open_loop_s + self.replan_period
        return int(min(self.tr.N, np.searchsorted(ends, reach) + 1))

    def score(self, fg: Any, name: str, w: np.ndarray, p: np.ndarray, x0: np.ndarray,
              dt: float, lam_x: np.ndarray | None = None, lam_g: np.ndarray | None = None,
              xsub: np.ndarray | None = None, bank: float | None = None,
              va: float = 0.0) -> Candidate:
        """Smooth objective + penalty on path-row violations; envelope checked on the
        sub-steps of the first nodes re-simulated from ``x0`` (or on the given ``xsub``)."""
        tr = self.tr
        f, g = fg(w, p)
        g = np.asarray(g).ravel().reshape(tr.N, tr.g_block)
        b = self.bounds
        lb = (tr.lbg if b is None else b.lbg).reshape(g.shape)
        ub = (tr.ubg if b is None else b.ubg).reshape(g.shape)
        viol = np.maximum(lb - g, 0.0) + np.maximum(g - ub, 0.0)
        defect = float(np.max(np.abs(g[:, :12])))
        scale = np.where(np.isfinite(lb), np.abs(lb), 0.0) + np.where(np.isfinite(ub),
                                                                      np.abs(ub), 0.0)
        path = viol[:, 12:] / np.maximum(scale[:, 12:], 1.0)
        if xsub is None:
            _, U = tr.unpack(w)
            _, xsub = self.simulate(x0, dt, U[:self.n_check(dt)])
        ok, excess = self.excess_ok(xsub, x0)
        return Candidate(name, w, float(f) + 1e2 * float(np.sum(path)) + 1e3 * excess, ok,
                         lam_x, lam_g, bank, va, defect)

    def candidates(self, fg: Any, prev: Solution | None, t: float, dt: float, x0: np.ndarray,
                   p: np.ndarray, seen: bool, lost: bool, rejected: bool,
                   path: NodeTargets | None = None) -> list[Candidate]:
        """Scored candidates: the shifted previous solution first, then autopilot rollouts
        (when there is no previous solution or :func:`want_guesses` says so for the target
        ``seen`` / ``lost`` and the last solve ``rejected``),
        with ``pursuit_guess`` the :meth:`pursuit` of ``path`` (the predicted target) too."""
        s = self.s
        out = []
        sh = self.shifted(prev, t, dt, x0)
        want = sh is None
        if sh is not None:
            out.append(self.score(fg, "shifted", sh.w, p, x0, dt, sh.lam_x, sh.lam_g))
            judge = s.guesses == "stuck" and not rejected and path is not None
            want = want_guesses(s.guesses, seen, lost, rejected,
                                self.sees_ahead(sh.w, path, dt) if judge else True)
        if want:
            out += self.rollouts(fg, p, x0, dt, s.bank_guesses if s.guesses != "never"
                                 else s.bank_guesses[:1])
            if s.pursuit_guess and path is not None and s.guesses != "never":
                va = self.rollout_airspeed(x0)
                w, xsub = self.pursuit(x0, dt, path.pos, path.vel, va)
                out.append(self.score(fg, "guess pursuit", w, p, x0, dt, xsub=xsub, va=va))
        return out

    def sees_ahead(self, w: np.ndarray, path: NodeTargets, dt: float) -> bool:
        """Whether the plan ``w`` has the predicted target ``path`` in the camera's view at
        any node end (always, without a camera)."""
        if self.camera is None:
            return True
        X, _ = self.tr.unpack(w)
        _, lens = self.tr.node_times()
        ends = path.pos + path.vel * (dt * lens)[:, None]
        return any(self.camera.sees(X[k, :3], X[k, 6:9], (ends[k, 0], ends[k, 1], path.down))
                   for k in range(self.tr.N))

    def rollouts(self, fg: Any, p: np.ndarray, x0: np.ndarray, dt: float,
                 banks: tuple[float, ...]) -> list[Candidate]:
        """Scored autopilot rollouts at each of ``banks``, at the current airspeed (kept
        2 m/s inside the envelope)."""
        va = self.rollout_airspeed(x0)
        out = []
        for bank in banks:
            w, xsub = self.rollout(x0, dt, bank, va)
            out.append(self.score(fg, f"guess {math.degrees(bank):+.0f}", w, p, x0, dt,
                                  xsub=xsub, bank=bank, va=va))
        return out

    def rollout_airspeed(self, x0: np.ndarray) -> float:
        """The rollouts' airspeed: the current one, kept 2 m/s inside the envelope."""
        return float(np.clip(np.linalg.norm(x0[3:6]), self.env.airspeed_min + 2,
                             self.env.airspeed_max - 2))

    def choose(self, fg: Any, r: Any, start: Candidate, cands: list[Candidate], p: np.ndarray,
               x0: np.ndarray, dt: float) -> tuple[Candidate, Candidate]:
        """What is flown after the solve ``r`` (a :class:`~.solver.SolveResult`) and what is
        kept as the next warm start.

        Flown: the solve's final iterate if it converged; else the final, then the best kept
        iterate (the anytime rule), whichever first has small shooting defects
        (``accept_defect``), keeps the envelope on the sub-steps and scores no worse than the
        start; else the best candidate that keeps the envelope; else, with ``fallback:
        rollout``, the best-scoring constant-bank rollout (the one that leaves the envelope
        least: its excess dominates the score), rolled out now if there were none (without
        it the caller's fallback planner flies). Kept: the first of those iterates that is
        close to consistent (it carries the work over), else what is flown.
        """
        accept = self.s.accept_defect
        tries = [(r.w, r.lam_x, r.lam_g)]
        if not r.ok and r.best is not None:
            tries.append(r.best)
        kept = None
        for i, (w, lx, lg) in enumerate(tries):
            if not np.all(np.isfinite(w)) or (not r.ok and not self.lift_consistent(w, p)):
                continue
            sol = self.score(fg, "solve", w, p, x0, dt, lx, lg)
            if kept is None and (r.ok or sol.defect < 0.1):
                kept = sol
            if sol.ok and ((r.ok and i == 0) or (sol.defect < accept
                                                 and sol.score <= start.score)):
                return sol, sol
        usable = [c for c in cands if c.ok and (c.bank is not None or c.defect < accept)]
        if not usable and self.s.fallback == "rollout":
            usable = [c for c in cands if c.bank is not None] or self.rollouts(
                fg, p, x0, dt, self.s.bank_guesses)
        if not usable:
            raise RuntimeError(f"no candidate within the envelope ({r.status})")
        flown = min(usable, key=lambda c: c.score)
        return flown, kept or flown

    def lift_consistent(self, w: np.ndarray, p: np.ndarray) -> bool:
        """Whether the plan ``w`` asks for no more than ``max_lift_gap_g`` of normal force
        beyond the lift its angle of attack makes (:func:`.lift.lift_gap`; always, without a
        lift curve or a bound)."""
        gap = self.s.max_lift_gap_g
        if gap is None or self.tr.s.transcription.lift is None:
            return True
        X, U = self.tr.unpack(w)
        return lift_gap(X, U, p, self.params.mass * self.params.gravity) <= gap

    # --- fallbacks -----------------------------------------------------------------------
    def safe_open_loop(self, x0: np.ndarray, t: float, plan: Plan, dt: float = 0.02) -> bool:
        """Whether replaying ``plan``'s controls from ``x0`` keeps the envelope (within the
        accept tolerances) on the plant's own grid for ``max_open_loop_s``: an old plan is flown
        only if it is still safe from where the aircraft really is."""
        x = np.array(x0, dtype=float)
        xs = [x]
        for k in range(int(round(self.s.max_open_loop_s / dt))):
            x = rk4_step(x, plan.control(t + k * dt, x), self.params, dt, self.wind)
            xs.append(x)
        ex = self.env.excess(np.array(xs).T)
        start = self.env.excess(np.asarray(x0, float))
        s = self.s
        lim = {"airspeed_mps": s.accept_excess_mps, "altitude_m": s.accept_excess_m}
        return all(v <= lim.get(k, s.accept_excess_deg) + start[k] for k, v in ex.items())


def want_guesses(mode: str, seen: bool, lost: bool, rejected: bool,
                 sees_ahead: bool = True) -> bool:
    """Whether a replan scores the autopilot rollouts beside the shifted plan (``guesses``,
    :class:`~.settings.RecedingSettings`): "always"; "stuck" -- the last solve was rejected
    or the shifted plan has the predicted target in view at no node (not ``sees_ahead``);
    "unseen" -- the last solve rejected or the target out of view or lost; "never"."""
    if mode in ("always", "never"):
        return mode == "always"
    if mode == "stuck":
        return rejected or not sees_ahead
    return rejected or lost or not seen
