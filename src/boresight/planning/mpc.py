"""Receding-horizon (MPC) planner of Sun & Pack §III and §V.

Decision variables are the paper's inputs, the non-gravitational body forces and moments
``u = (fx, fy, fz, l, m, n)``, piecewise constant over ``N`` nodes of ``dt = T_hor / N``
seconds (``dt`` is an NLP parameter, so a time-varying horizon, eq. 27, needs no rebuild).
Multiple shooting: the node states are variables too and each node is integrated with
``substeps`` steps of :func:`boresight.aircraft.rk4_step` on CasADi ``SX`` -- the plant's own
code. The flight envelope is imposed at every sub-step (not only at nodes) with margins, so it
holds on the plant's fine grid (findings, pitfalls 2-3). The target is predicted at constant
speed and heading from the :class:`~boresight.target.TargetState` given to :meth:`plan` (§V).
The stage reward is :func:`boresight.objectives.stage_reward` (sharp tanh visibility, a
centring term and explicit shaping terms).

Robustness: warm start from the shifted previous primal and dual solution; several initial
guesses (autopilot rollouts at constant bank) when the target is out of view or at the first
call; a wall-time cap; on failure the shifted previous plan, then the ``fallback`` planner --
reported in :class:`~boresight.planning.base.SolverStats` with ``fallback=True``, never raised.
"""

from __future__ import annotations

import hashlib
import math
import os
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from boresight.aircraft import AircraftParams, Envelope, rk4_step
from boresight.camera import Camera
from boresight.objectives import (
    ObjectiveWeights,
    cos_xi_state,
    range_penalty,
    slant_range,
    stage_reward,
)
from boresight.planning.autopilot import Autopilot
from boresight.planning.base import Plan, Planner, SolverStats
from boresight.planning.horizon import FixedHorizon, HorizonPolicy
from boresight.target import TargetState

__all__ = ["MPCSettings", "MPCPlanner"]

_X_SCALE = np.array([100.0, 100.0, 100.0, 20.0, 5.0, 5.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
_N_INTERIOR, _N_END = 6, 4  # envelope rows per sub-step inside a node / at a node end
_NP = 12 + 5 + 2 + 6  # parameters: x0, target (n, e, d, vn, ve), dt, tau, u_prev
_NY = 36  # node-function variables: z_{k-1}, v_{k-1}, v_k, z_k


@dataclass(frozen=True)
class MPCSettings:
    """Settings of :class:`MPCPlanner` (SI units, radians).

    nodes, substeps : shooting nodes ``N`` and RK4 sub-steps per node (envelope checked at each).
    method : objective method (1: eq. 20 centring, 2: ground-point distance, eq. 26).
    weights : reward weights and shaping terms (:class:`~boresight.objectives.ObjectiveWeights`).
    tau, tau_cold : tanh sharpness of the visibility for warm-started / cold (multi-start) solves.
    d0 : Method-2 distance scale [m].
    w_rates, w_du, w_vw : penalties on body rates, on input changes (scaled) and on v, w.
    margin_angle, margin_airspeed, margin_altitude : tightening of the envelope limits.
    moment_fraction : fraction of the envelope's moment bounds the planner may use.
    multistart : initial guesses for cold solves (first call, after a fallback to the
        ``fallback`` planner): "first" (all ``bank_guesses`` then), "lost" (also when the target is
        out of view, at most every ``lost_multistart_period_s``), "always" or "never" (one guess).
    bank_guesses : constant-bank autopilot rollouts used as extra initial guesses [rad].
    max_iter, max_cold_iter, tol, acceptable_tol, acceptable_iter, hessian, mu_strategy :
        IPOPT options (``max_iter`` for warm-started, ``max_cold_iter`` for cold solves).
    max_solve_time_s, max_cold_solve_time_s : IPOPT wall-time caps of warm / cold solves.
    node_growth : ratio of successive node lengths (1: uniform; > 1: fine nodes first).
    jit, jit_flags : compile the node function and its derivatives with gcc (cached on disk).
    mu_init_warm : IPOPT's initial barrier parameter for warm-started solves.
    min_shift_horizon_s, max_open_loop_s : the shifted previous plan is a fallback only while
        it has this much horizon left and the last successful solve is at most this old.
    accept_violation : largest (scaled) constraint violation at which an iterate stopped by the
        iteration or time cap is still used as the plan; ``keep_violation``: below it a failed
        iterate is still the next warm start (the shifted previous plan is flown meanwhile).
    """

    nodes: int = 20
    substeps: int = 4
    method: int = 1
    weights: ObjectiveWeights = field(default_factory=ObjectiveWeights)
    tau: float = 0.05
    tau_cold: float = 0.05
    d0: float = 30.0
    w_rates: float = 0.05
    w_du: float = 0.02
    w_vw: float = 0.01
    margin_angle: float = math.radians(1.5)
    margin_airspeed: float = 0.5
    margin_altitude: float = 2.0
    moment_fraction: float = 0.5
    multistart: str = "first"
    bank_guesses: tuple[float, ...] = (0.0, math.radians(35.0), -math.radians(35.0))
    max_iter: int = 60
    max_cold_iter: int = 300
    tol: float = 1e-4
    acceptable_tol: float = 1e-2
    acceptable_iter: int = 3
    hessian: str = "exact"
    mu_strategy: str = "monotone"
    max_solve_time_s: float = 0.06
    max_cold_solve_time_s: float = 1.0
    lost_multistart_period_s: float = 5.0
    node_growth: float = 1.0
    jit: bool = True
    jit_flags: str = "-O1"
    mu_init_warm: float = 1e-3
    min_shift_horizon_s: float = 2.0
    max_open_loop_s: float = 3.0
    accept_violation: float = 5e-3
    keep_violation: float = 0.1


@dataclass
class _Solution:
    t0: float
    dt: float
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray


class MPCPlanner:
    """Multiple-shooting NLP over body forces and moments, solved with IPOPT (see module doc)."""

    name = "mpc"

    def __init__(self, params: AircraftParams, envelope: Envelope, camera: Camera,
                 settings: MPCSettings | None = None,
                 horizon_policy: HorizonPolicy | None = None,
                 fallback: Planner | None = None) -> None:
        self.params, self.env, self.camera = params, envelope, camera
        self.s = settings or MPCSettings()
        self.horizon_policy = horizon_policy or FixedHorizon(20.0)
        if fallback is None:
            from boresight.planning.baselines import BaselinePlanner

            fallback = BaselinePlanner(params, envelope, camera)
        self.fallback = fallback
        self.autopilot = Autopilot(params, envelope)
        self._u_scale = np.array([max(envelope.fx_max, -envelope.fx_min), envelope.fy_max,
                                  max(envelope.fz_max, -envelope.fz_min), envelope.l_max,
                                  envelope.m_max, envelope.n_max])
        self._build()
        self.reset()

    # --- NLP construction -----------------------------------------------------------------
    def _path(self, x: Any, interior: bool) -> Any:
        """Envelope rows of one state: airspeed^2, two alpha rows, beta (all points) and, at
        sub-steps inside a node, roll and pitch (at the node ends these and the rates and
        altitude are plain variable bounds). Bounds from :meth:`_path_bounds`."""
        u, v, w = x[3], x[4], x[5]
        va2 = u**2 + v**2 + w**2
        e, s = self.env, self.s
        ta_max = math.tan(e.alpha_max - s.margin_angle)
        ta_min = math.tan(e.alpha_min + s.margin_angle)
        sb2 = math.sin(e.beta_max - s.margin_angle) ** 2
        rows = [va2, w - u * ta_max, w - u * ta_min, v**2 - sb2 * va2]
        if interior:
            rows += [x[6], x[7]]
        return ca.vertcat(*rows)

    def _path_bounds(self, interior: bool) -> tuple[np.ndarray, np.ndarray]:
        e, s = self.env, self.s
        ma, inf = s.margin_angle, np.inf
        lb = [(e.airspeed_min + s.margin_airspeed) ** 2, -inf, 0.0, -inf]
        ub = [(e.airspeed_max - s.margin_airspeed) ** 2, 0.0, inf, 0.0]
        if interior:
            lb += [-(e.roll_max - ma), -(e.pitch_max - ma)]
            ub += [e.roll_max - ma, e.pitch_max - ma]
        return np.array(lb), np.array(ub)

    def _state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Scaled bounds of the node states (roll, pitch, body rates, altitude)."""
        e, s = self.env, self.s
        ma = s.margin_angle
        lb, ub = np.full(12, -np.inf), np.full(12, np.inf)
        ub[6:8] = [e.roll_max - ma, e.pitch_max - ma]
        ub[9:12] = [e.p_max - ma, e.q_max - ma, e.r_max - ma]
        lb[6:8], lb[9:12] = -ub[6:8], -ub[9:12]
        lb[2] = -(e.altitude_max - s.margin_altitude)
        ub[2] = -(e.altitude_min + s.margin_altitude)
        lb[3] = 1.0  # forward flight (alpha rows also keep u > 0)
        return lb / _X_SCALE, ub / _X_SCALE

    def _node_function(self) -> ca.Function:
        """One shooting interval as an SX function (the NLP calls it N times).

        Inputs: ``y = (z_{k-1}, v_{k-1}, v_k, z_k)`` (scaled previous node state and control,
        this node's control and end state; 36), the parameters, the node's start time and
        length in units of ``dt``, and a 0/1 flag for the last node. Outputs:
        ``[defect (12); envelope rows at every sub-step (10 M)]`` and the node's cost (running
        reward and penalties, input-change penalty, terminal terms on the last node).
        """
        s, cam = self.s, self.camera
        M = s.substeps
        xs, us = ca.DM(_X_SCALE), ca.DM(self._u_scale)
        y = ca.SX.sym("y", _NY)
        zp, vp, v, z = y[0:12], y[12:18], y[18:24], y[24:36]
        P, t_start, t_len, last = ca.SX.sym("p", _NP), ca.SX.sym("ts"), ca.SX.sym("tl"), \
            ca.SX.sym("last")
        tg, dt, tau = P[12:17], P[17], P[18]
        h = dt * t_len / M
        uk = v * us
        xk = zp * xs
        wt = s.weights

        def target_at(tj: Any) -> Any:
            return ca.vertcat(tg[0] + tg[3] * tj, tg[1] + tg[4] * tj, tg[2])

        rows, cost = [], s.w_du * ca.sumsqr(v - vp)
        for j in range(M):
            xk = rk4_step(xk, uk, self.params, h)
            xe = z * xs if j == M - 1 else xk
            r = stage_reward(xe, target_at(dt * t_start + (j + 1) * h),
                             elevation=cam.elevation, azimuth=cam.azimuth, fov=cam.fov,
                             max_range=cam.max_range, method=s.method, tau=tau, weights=wt,
                             d0=s.d0)
            cost = cost - h * r + h * s.w_rates * ca.sumsqr(xe[9:12]) \
                + h * s.w_vw * (xe[4] ** 2 + xe[5] ** 2)
            rows.append(self._path(xe, interior=j < M - 1))
        xN, p_tN = z * xs, target_at(dt * (t_start + t_len))
        r_soft = 0.8 * cam.max_range if math.isfinite(cam.max_range) else 1e4
        cost = cost + last * (
            -wt.terminal_cos_xi * cos_xi_state(xN, p_tN, cam.elevation, cam.azimuth)
            + wt.terminal_range * range_penalty(slant_range(xN, p_tN), r_soft))
        g = ca.vertcat(z - xk / xs, *rows)   # shooting defect (scaled), then envelope rows
        return ca.Function("mpc_node", [y, P, t_start, t_len, last], [g, cost])

    def _node_times(self) -> tuple[np.ndarray, np.ndarray]:
        """Node start times and lengths in units of ``dt = T_hor / N`` (they sum to N)."""
        N, gr = self.s.nodes, self.s.node_growth
        lens = gr ** np.arange(N)
        lens = lens * N / lens.sum()
        return np.concatenate([[0.0], np.cumsum(lens)[:-1]]), lens

    def _build(self) -> None:
        s = self.s
        N, M = s.nodes, s.substeps
        self._nw = 18 * N
        self._g_block = 12 + _N_INTERIOR * (M - 1) + _N_END
        Fn = self._node_function()
        y, P, ts, tl, last = [Fn.sx_in(i) for i in range(5)]
        g_n, c_n = Fn(y, P, ts, tl, last)
        lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g_n.numel())
        Jg_n = ca.jacobian(g_n, y)
        H_n = ca.tril(ca.hessian(lam_f * c_n + ca.dot(lam_g, g_n), y)[0])
        Fj = ca.Function("mpc_node_jac", [y, P, ts, tl, last], [Jg_n])
        Fgr = ca.Function("mpc_node_grad", [y, P, ts, tl, last], [ca.gradient(c_n, y)])
        Fh = ca.Function("mpc_node_hess", [y, P, ts, tl, last, lam_f, lam_g], [H_n])
        if s.jit:
            Fn, Fj, Fgr, Fh = _compile([Fn, Fj, Fgr, Fh], s.jit_flags)
        # --- outer (MX) assembly over the nodes --------------------------------------------
        W, Pm = ca.MX.sym("x", self._nw), ca.MX.sym("p", _NP)
        Lf, Lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self._g_block * N)
        blk = ca.reshape(W, 18, N)
        Z, V = blk[0:12, :], blk[12:18, :]
        x0s, ups = Pm[0:12] / ca.DM(_X_SCALE), Pm[19:25] / ca.DM(self._u_scale)
        Y = ca.vertcat(ca.horzcat(x0s, Z[:, 0:N - 1]), ca.horzcat(ups, V[:, 0:N - 1]), V, Z)
        t_s, t_l = self._node_times()
        node_args = [Y, ca.repmat(Pm, 1, N), ca.DM(t_s).T, ca.DM(t_l).T,
                     ca.DM(np.r_[np.zeros(N - 1), 1.0]).T]
        G, C = Fn.map(N, "serial")(*node_args)
        f_expr, g_expr = ca.sum2(C), ca.vec(G)
        Jb = Fj.map(N, "serial")(*node_args)
        gb = Fgr.map(N, "serial")(*node_args)
        Hb = Fh.map(N, "serial")(*node_args, ca.repmat(Lf, 1, N),
                                 ca.reshape(Lg, self._g_block, N))
        # local variable index -> global index (-1: a parameter, x0 or u_prev of node 0)
        gidx = np.empty((N, _NY), dtype=int)
        for k in range(N):
            prev = np.r_[18 * (k - 1) + np.arange(12), 18 * (k - 1) + 12 + np.arange(6)]
            gidx[k] = np.r_[prev if k > 0 else -np.ones(18, dtype=int),
                            18 * k + 12 + np.arange(6), 18 * k + np.arange(12)]
        grad = _scatter(gb, gidx, None, self._nw, 1, sym=False)
        jac = _scatter(Jb, gidx, self._g_block, self._g_block * N, self._nw, sym=False)
        hess = _scatter(Hb, gidx, None, self._nw, self._nw, sym=True)
        grad_f = ca.Function("nlp_grad_f", [W, Pm], [f_expr, ca.densify(grad)],
                             ["x", "p"], ["f", "grad_f_x"])
        jac_g = ca.Function("nlp_jac_g", [W, Pm], [g_expr, jac], ["x", "p"], ["g", "jac_g_x"])
        hess_l = ca.Function("nlp_hess_l", [W, Pm, Lf, Lg], [hess],
                             ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        opts: dict[str, Any] = {
            "print_time": False, "grad_f": grad_f, "jac_g": jac_g, "calc_lam_p": False,
            "no_nlp_grad": True,
            "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.max_iter": s.max_cold_iter, "ipopt.tol": s.tol,
            "ipopt.acceptable_tol": s.acceptable_tol,
            "ipopt.acceptable_iter": s.acceptable_iter,
            "ipopt.hessian_approximation": s.hessian,
            "ipopt.mu_strategy": s.mu_strategy,
            "ipopt.max_wall_time": s.max_cold_solve_time_s,
            "ipopt.linear_solver": "mumps",
        }
        if s.hessian == "exact":
            opts["hess_lag"] = hess_l
        nlp = {"x": W, "p": Pm, "f": f_expr, "g": g_expr}
        warm = dict(opts)
        warm.update({"ipopt.warm_start_init_point": "yes",
                     "ipopt.warm_start_bound_push": 1e-6,
                     "ipopt.warm_start_slack_bound_push": 1e-6,
                     "ipopt.warm_start_mult_bound_push": 1e-6,
                     "ipopt.mu_init": s.mu_init_warm,
                     "ipopt.max_wall_time": s.max_solve_time_s,
                     "ipopt.max_iter": s.max_iter})
        self._nlp, self._opts_cold, self._opts_warm = nlp, opts, warm
        self._solver_cold = ca.nlpsol("mpc_cold", "ipopt", nlp, opts)
        self._solver_warm = ca.nlpsol("mpc_warm", "ipopt", nlp, warm)
        (lbi, ubi), (lbe, ube) = self._path_bounds(True), self._path_bounds(False)
        self._lbg = np.tile(np.concatenate([np.zeros(12), np.tile(lbi, M - 1), lbe]), N)
        self._ubg = np.tile(np.concatenate([np.zeros(12), np.tile(ubi, M - 1), ube]), N)
        lbz, ubz = self._state_bounds()
        lbv = np.tile(np.concatenate([lbz, self._ubv_u(-1)]), N)
        ubv = np.tile(np.concatenate([ubz, self._ubv_u(+1)]), N)
        self._lbw, self._ubw = lbv, ubv

    def _ubv_u(self, sign: int) -> np.ndarray:
        e, f = self.env, self.s.moment_fraction
        if sign > 0:
            b = np.array([e.fx_max, e.fy_max, e.fz_max, f * e.l_max, f * e.m_max, f * e.n_max])
        else:
            b = np.array([e.fx_min, -e.fy_max, e.fz_min, -f * e.l_max, -f * e.m_max,
                          -f * e.n_max])
        return b / self._u_scale

    # --- helpers ------------------------------------------------------------------------------
    def reset(self) -> None:
        self._prev: _Solution | None = None
        self._prev_plan: Plan | None = None
        self._u_last = np.zeros(6)
        self._t_multistart = -math.inf
        self._t_solved = -math.inf
        self.horizon_policy.reset()

    def _unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        blk = w.reshape(self.s.nodes, 18)
        return blk[:, :12] * _X_SCALE, blk[:, 12:] * self._u_scale

    def _pack(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        return np.hstack([X / _X_SCALE, U / self._u_scale]).ravel()

    def _rollout(self, x0: np.ndarray, dt: float, roll: float, va: float,
                 pitch: float) -> np.ndarray:
        """Autopilot rollout at constant (roll, pitch, airspeed), node-averaged controls."""
        N, M = self.s.nodes, self.s.substeps
        h = dt / M
        X, U = np.empty((N, 12)), np.empty((N, 6))
        lo, hi = self._ubv_u(-1) * self._u_scale, self._ubv_u(1) * self._u_scale
        x = x0.copy()
        for k in range(N):
            uk = np.clip(self.autopilot.control(x, roll, pitch, va), lo, hi)
            for _ in range(M):
                x = rk4_step(x, uk, self.params, h)
            X[k], U[k] = x, uk
        return self._pack(X, U)

    def _shifted(self, t: float, dt: float, x0: np.ndarray) -> _Solution | None:
        """Previous solution moved to the new node times (primal and dual)."""
        pv = self._prev
        if pv is None:
            return None
        N = self.s.nodes
        tk_new = t + dt * np.arange(1, N + 1)                   # state node times
        tk_old = pv.t0 + pv.dt * np.arange(1, N + 1)
        tu_new = t + dt * np.arange(N)                           # control node times
        tu_old = pv.t0 + pv.dt * np.arange(N)
        X, U = self._unpack(pv.w)
        Xn = np.stack([np.interp(tk_new, tk_old, X[:, i]) for i in range(12)], axis=1)
        iu = np.clip(np.searchsorted(tu_old, tu_new + 1e-9, side="right") - 1, 0, N - 1)
        Un = U[iu]
        # tail beyond the old horizon: integrate with the held control
        for k in range(N):
            if tk_new[k] > tk_old[-1] + 1e-9:
                x = Xn[k - 1].copy() if k > 0 else x0.copy()
                for _ in range(self.s.substeps):
                    x = rk4_step(x, Un[k], self.params, dt / self.s.substeps)
                Xn[k] = x
        lx = pv.lam_x.reshape(N, 18)[iu].ravel()
        lg = pv.lam_g.reshape(N, self._g_block)[iu].ravel()
        return _Solution(t, dt, self._pack(Xn, Un), lx, lg)

    def _params(self, x0: np.ndarray, target: TargetState, t: float, dt: float,
                tau: float) -> np.ndarray:
        # target predicted at constant speed and heading from the estimate at target.t (§V)
        vn = target.speed * math.cos(target.heading)
        ve = target.speed * math.sin(target.heading)
        lag = t - target.t
        return np.concatenate([x0, [target.north + vn * lag, target.east + ve * lag,
                                    target.down, vn, ve, dt, tau], self._u_last])

    def _solve(self, solver: Any, w0: np.ndarray, p: np.ndarray, lam_x: np.ndarray | None,
               lam_g: np.ndarray | None) -> dict[str, Any]:
        args = dict(x0=w0, p=p, lbx=self._lbw, ubx=self._ubw, lbg=self._lbg, ubg=self._ubg)
        if lam_x is not None:
            args.update(lam_x0=lam_x, lam_g0=lam_g)
        r = solver(**args)
        st = solver.stats()
        g = np.asarray(r["g"]).ravel()
        viol = float(np.max(np.maximum(self._lbg - g, 0) + np.maximum(g - self._ubg, 0)))
        ok = st["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level") or (
            viol < self.s.accept_violation and st["return_status"] in (
                "Maximum_Iterations_Exceeded", "Maximum_WallTime_Exceeded"))
        status = st["return_status"] if ok else f"{st['return_status']} (viol {viol:.1e})"
        return {"w": np.asarray(r["x"]).ravel(), "f": float(r["f"]), "ok": ok, "viol": viol,
                "lam_x": np.asarray(r["lam_x"]).ravel(), "lam_g": np.asarray(r["lam_g"]).ravel(),
                "status": status, "iter": int(st["iter_count"]), "stats": st}

    # --- Planner protocol ---------------------------------------------------------------------
    def plan(self, t: float, own_state: np.ndarray, target: TargetState) -> Plan:
        t_start = time.perf_counter()
        s = self.s
        x0 = np.asarray(own_state, dtype=float)
        seen = bool(self.camera.sees(x0[:3], x0[6:9], target.p_ned))
        T = float(self.horizon_policy.update(t, np.array([target.north, target.east]), seen))
        dt = T / s.nodes
        if self._prev_plan is not None:
            self._u_last = np.asarray(self._prev_plan.control(t - 1e-6, x0), dtype=float)
        results: list[dict[str, Any]] = []
        iters, warm_status = 0, "none"
        try:
            warm = self._shifted(t, dt, x0)
            if warm is not None:
                r = self._solve(self._solver_warm, warm.w, self._params(x0, target, t, dt, s.tau),
                                warm.lam_x, warm.lam_g)
                iters += r["iter"]
                results.append(r)
                warm_status = r["status"]
            lost = (not seen and t - self._t_multistart >= s.lost_multistart_period_s)
            if warm is None or s.multistart == "always" or (s.multistart == "lost" and lost):
                self._t_multistart = t
                iters += self._multistart(x0, target, t, dt, results)
        except Exception as exc:  # noqa: BLE001 - a planner must never raise
            results.append({"ok": False, "status": f"exception: {exc}", "iter": 0})
        good = [r for r in results if r["ok"]]
        if good:
            best = min(good, key=lambda r: r["f"])
            self._prev = _Solution(t, dt, best["w"], best["lam_x"], best["lam_g"])
            X, U = self._unpack(best["w"])
            plan = Plan(t0=t, horizon_s=T, node_dt=dt, controls=U,
                        predicted_states=np.vstack([x0, X]),
                        stats=SolverStats(time_s=time.perf_counter() - t_start,
                                          iterations=iters, status=best["status"]),
                        info={"objective": best["f"], "starts": float(len(results)),
                              "warm_status": warm_status,
                              "seen": float(seen), "max_violation": best["viol"]})
            self._prev_plan = plan
            self._t_solved = t
            return plan
        # keep a nearly feasible iterate as the next warm start (it is usually close)
        near = [r for r in results if "w" in r and np.isfinite(r["viol"])
                and r["viol"] < s.keep_violation]
        self._prev = (_Solution(t, dt, near[0]["w"], near[0]["lam_x"], near[0]["lam_g"])
                      if near else None)
        status = results[-1]["status"] if results else "no solve"
        return self._fallback_plan(t, x0, target, t_start, iters, status)

    def _multistart(self, x0: np.ndarray, target: TargetState, t: float, dt: float,
                    results: list[dict[str, Any]]) -> int:
        """Cold solves from constant-bank autopilot rollouts (soft tau), each polished with
        the sharp visibility; appends to ``results`` and returns the iterations used."""
        s, iters = self.s, 0
        va = float(np.clip(np.linalg.norm(x0[3:6]), self.env.airspeed_min + 2,
                           self.env.airspeed_max - 2))
        p_cold = self._params(x0, target, t, dt, s.tau_cold)
        banks = s.bank_guesses if s.multistart != "never" else s.bank_guesses[:1]
        for bank in banks:
            r = self._solve(self._solver_cold, self._rollout(x0, dt, bank, va, 0.0), p_cold,
                            None, None)
            iters += r["iter"]
            if r["ok"]:  # polish with the sharp visibility
                r2 = self._solve(self._solver_warm, r["w"], self._params(x0, target, t, dt, s.tau),
                                 r["lam_x"], r["lam_g"])
                iters += r2["iter"]
                if r2["ok"]:
                    r = r2
            results.append(r)
        return iters

    def _fallback_plan(self, t: float, x0: np.ndarray, target: TargetState, t_start: float,
                       iters: int, status: str) -> Plan:
        pp = self._prev_plan
        if pp is not None and pp.controls is not None:
            k0 = int(round((t - pp.t0) / pp.node_dt))
            rest = pp.controls[k0:]
            if (len(rest) * pp.node_dt >= self.s.min_shift_horizon_s
                    and t - self._t_solved <= self.s.max_open_loop_s):
                t0 = pp.t0 + k0 * pp.node_dt
                self._prev_plan = Plan(t0=t0, horizon_s=len(rest) * pp.node_dt, node_dt=pp.node_dt,
                            controls=rest.copy(),
                            predicted_states=(pp.predicted_states[k0:]
                                              if pp.predicted_states is not None else None),
                            stats=SolverStats(time_s=time.perf_counter() - t_start,
                                              iterations=iters, status=f"shifted ({status})",
                                              success=False, fallback=True),
                            info={"fallback": 1.0})
                return self._prev_plan
        self._prev = None  # the fallback flies elsewhere: start afresh next time
        fb = self.fallback.plan(t, x0, target)
        return Plan(t0=fb.t0, horizon_s=fb.horizon_s, node_dt=fb.node_dt, controls=fb.controls,
                    predicted_states=fb.predicted_states, feedback=fb.feedback,
                    stats=SolverStats(time_s=time.perf_counter() - t_start, iterations=iters,
                                      status=f"fallback {self.fallback.name} ({status})",
                                      success=False, fallback=True),
                    info={"fallback": 2.0})


# --- assembly and code generation helpers -----------------------------------------------------
def _scatter(blocks: Any, gidx: np.ndarray, row_block: int | None, nrow: int, ncol: int,
             sym: bool) -> Any:
    """Sum per-node sparse blocks (a map output, horizontally stacked) into one sparse matrix.

    ``gidx[k, i]`` is the global variable index of node ``k``'s local variable ``i`` (-1 drops
    it). Blocks are node Jacobians (rows offset by ``k * row_block``), gradients (one column,
    ``row_block=None``, ``ncol=1``) or lower-triangular Hessians (``sym=True``: stored upper).
    """
    N = gidx.shape[0]
    sp = blocks.sparsity()
    nb = sp.nnz() // N
    r_all, c_all = np.array(sp.get_triplet())
    r_loc, c_loc = r_all[:nb], c_all[:nb]
    rows, cols, src = [], [], []
    for k in range(N):
        if sym:                         # Hessian: both local indices are variables
            a, b = gidx[k, r_loc], gidx[k, c_loc]
            keep = (a >= 0) & (b >= 0)
            rr, cc = np.minimum(a, b)[keep], np.maximum(a, b)[keep]
        elif ncol == 1:                 # gradient: rows are variables
            a = gidx[k, r_loc]
            keep = a >= 0
            rr, cc = a[keep], np.zeros(int(keep.sum()), dtype=int)
        else:                           # Jacobian: rows are constraints, columns variables
            b = gidx[k, c_loc]
            keep = b >= 0
            rr, cc = (k * row_block + r_loc)[keep], b[keep]
        rows.append(rr)
        cols.append(cc)
        src.append(k * nb + np.nonzero(keep)[0])
    rows, cols, src = np.concatenate(rows), np.concatenate(cols), np.concatenate(src)
    keys = cols.astype(np.int64) * nrow + rows
    uniq, dest = np.unique(keys, return_inverse=True)
    sp_out = ca.Sparsity.triplet(nrow, ncol, (uniq % nrow).tolist(), (uniq // nrow).tolist())
    A = ca.DM(ca.Sparsity.triplet(len(uniq), sp.nnz(), dest.tolist(), src.tolist()), 1.0)
    nz = ca.sparsity_cast(blocks, ca.Sparsity.dense(sp.nnz(), 1))
    return ca.sparsity_cast(ca.mtimes(A, nz), sp_out)


def _cache_dir() -> Path:
    d = Path(os.environ.get("BORESIGHT_CACHE_DIR",
                            Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
                            / "boresight" / "casadi"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def _compile(funcs: list[ca.Function], flags: str) -> list[ca.Function]:
    """C code of each function compiled with gcc (in parallel) into a content-addressed cache;
    the VM functions are returned unchanged if compilation fails."""
    try:
        jobs, out = [], []
        for f in funcs:
            cg = ca.CodeGenerator(f.name() + ".c", {"with_header": False})
            cg.add(f)
            code = cg.dump()
            key = hashlib.sha1((code + flags + ca.__version__).encode()).hexdigest()[:16]
            so = _cache_dir() / f"{f.name()}_{key}.so"
            if not so.exists():
                c_path = so.with_suffix(".c")
                c_path.write_text(code)
                tmp = so.with_suffix(f".{os.getpid()}.tmp")
                jobs.append((subprocess.Popen(["gcc", *flags.split(), "-fPIC", "-shared",
                                               str(c_path), "-o", str(tmp), "-lm"]), tmp, so))
            out.append((f.name(), so))
        for proc, tmp, so in jobs:
            if proc.wait() != 0:
                raise RuntimeError("gcc failed")
            os.replace(tmp, so)
            so.with_suffix(".c").unlink(missing_ok=True)
        return [ca.external(name, str(so)) for name, so in out]
    except Exception:  # noqa: BLE001 - fall back to the CasADi virtual machine
        return funcs
