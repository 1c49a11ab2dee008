"""Receding-horizon (MPC) planner of Sun & Pack §III, §V and §VI.

Decision variables are the paper's inputs, the non-gravitational body forces and moments
``u = (fx, fy, fz, l, m, n)``, piecewise constant over ``N`` nodes of ``dt = T_hor / N``
seconds. Multiple shooting: the node states are variables too and each node is integrated with
``substeps`` steps of :func:`boresight.aircraft.rk4_step` on CasADi ``SX`` -- the plant's own
code. The flight envelope is imposed at every sub-step (not only at nodes) with margins, so it
holds on the plant's fine grid (findings, pitfalls 2-3). The stage reward is
:func:`boresight.objectives.stage_terms` (sharp tanh visibility, centring, shaping terms).

**One compiled solver serves every scenario.** Everything that describes the scenario is an NLP
*parameter*, not a baked constant: the horizon (``dt``), the camera mount (elevation,
azimuth), field of view, maximum range, the objective method (a 1..2 blend selector), all
reward weights, ``tau``, the envelope limits (the ``tan alpha`` / ``sin^2 beta`` rows are
parameters, every other limit is a bound) and the target prediction. Only the aircraft
(mass, inertia), ``nodes``, ``substeps`` and ``node_growth`` are compiled in, so the gcc build
(~60 s, cached on disk under ``~/.cache/boresight/casadi``) is paid once per machine; a
camera-placement sweep reuses it. Nothing is printed during the build; pass ``on_build`` to be
told (``"compiling ..."``), or call :func:`warmup` ahead of time. :attr:`MPCPlanner.build_time_s`
and :attr:`MPCPlanner.compiled_now` report what happened.

**Bounded solve time.** Each replan (i) re-simulates the shifted previous plan's controls from
the measured state with the planner's own integrator (a consistent, defect-free trajectory) and
rolls out constant-bank autopilot guesses (straight, left, right); (ii) scores every candidate
with the smooth objective evaluated numerically (plus a large penalty on any envelope excess on
the sub-step grid) and picks the best -- the shifted plan unless a guess beats it by
``switch_margin``; (iii) runs ONE IPOPT solve from it (primal + dual warm start for the shifted
plan) capped at ``max_iter`` iterations (``max_cold_iter`` from a guess) -- an iteration cap,
so a run is repeatable and does not depend on the machine's load; ``max_solve_time_s`` is only
a safety net against a pathological solve; (iv) if that solve did not converge, its controls are
re-simulated, the envelope is checked on the sub-steps, and the iterate is flown if it scores
better than the candidate it started from; otherwise the best candidate is flown. The
unconverged iterate (with its multipliers) is still the next warm start, so cold work is spread
over several replans. A planner never raises: on exceptions the shifted previous plan, then the
``fallback`` planner is flown (``SolverStats.fallback=True``).

**Recapture (§VI).** ``plan(..., estimate=)`` accepts the estimator's
:class:`~boresight.estimation.Estimate`. The target counts as *lost* when ``recapture`` is on,
an estimate is given, and either no measurement has been accepted for more than
``recapture_after_s`` seconds (``estimate.accepted`` is not ``True`` at the replans in between)
or the position covariance trace ``P_nn + P_ee`` exceeds ``recapture_trace_m2``. Then the
tracking reward of the mean is replaced by the expected visibility over the 9 sigma points of
:func:`boresight.estimation.ukf.sigma_point_forecast` at every node end (``sum_i w_i sigma_i
g_i``); the sigma-point positions per node are parameters of the same compiled solver (the
reward is evaluated at node ends only, which keeps it cheap).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from boresight.aircraft import AircraftParams, Envelope, rk4_step
from boresight.camera import Camera, optical_axis_ned
from boresight.estimation.base import Estimate
from boresight.estimation.models import ProcessModel
from boresight.objectives import (
    ObjectiveWeights,
    cos_xi_state,
    footprint_offset_sq,
    range_gate_smooth,
    range_penalty,
    slant_range,
    soft_range,
    stage_terms,
    visibility_smooth,
)
from boresight.planning._codegen import compile_functions, scatter
from boresight.planning.autopilot import Autopilot
from boresight.planning.base import Plan, Planner, SolverStats
from boresight.planning.horizon import FixedHorizon, HorizonPolicy
from boresight.target import TargetState

__all__ = ["MPCSettings", "MPCPlanner", "warmup"]

_X_SCALE = np.array([100.0, 100.0, 100.0, 20.0, 5.0, 5.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
#: input scaling (fixed, so the compiled code does not depend on the envelope)
_U_SCALE = np.array([60.0, 25.0, 400.0, 6.0, 6.0, 4.0])
_N_INTERIOR, _N_END = 6, 4  # envelope rows per sub-step inside a node / at a node end
_NY = 36  # node-function variables: z_{k-1}, v_{k-1}, v_k, z_k
_NSIG = 9  # sigma points of the 4-state target (2 n + 1)
_RANGE_INF = 1e4  # max_range used for a camera without a range limit
# global parameter layout (per-node sigma-point positions follow, 2 * _NSIG per node)
_PG = ["x0"] * 12 + ["u_prev"] * 6 + [
    "dt", "tau", "tau_rate", "elevation", "azimuth", "fov", "max_range", "method", "d0",
    "w_vis", "w_centring", "w_cos", "w_range", "w_term_cos", "w_term_range",
    "w_offset", "w_term_offset",
    "w_rates", "w_du", "w_vw", "tan_alpha_max", "tan_alpha_min", "sin2_beta",
    "tg_n", "tg_e", "tg_d", "tg_vn", "tg_ve", "rho", "w_recapture", "tau_recapture",
] + ["w_sigma"] * _NSIG
_NG = len(_PG)
_I = {name: _PG.index(name) for name in _PG}


@dataclass(frozen=True)
class MPCSettings:
    """Settings of :class:`MPCPlanner` (SI units, radians).

    nodes, substeps, node_growth : shooting nodes ``N``, RK4 sub-steps per node (envelope
        checked at each) and ratio of successive node lengths (1: uniform) -- compiled in.
    method : objective method (1: eq. 20 centring, 2: ground-point distance, eq. 26).
    weights : reward weights and shaping terms (:class:`~boresight.objectives.ObjectiveWeights`).
    tau, tau_cold : tanh sharpness of the visibility for warm-started / cold solves, at the
        start of the horizon.
    tau_rate : growth of tau along the horizon [1/s]: ``tau(t) = tau + tau_rate t``. Sharp near
        (what is flown), smoother far ahead, where the constant-velocity prediction is least
        sure and long nodes make a sharp reward hard to optimise.
    tau_uncertainty : with a filter's estimate, tau also grows with the predicted spread of the
        target: ``tau_uncertainty * sin(mu/2) * sqrt((v s_psi)^2 + s_v^2) / h`` per second
        (speed and heading standard deviations of the estimate, aircraft height ``h``), so the
        plan does not ride the edge of the view where an estimation error loses the target.
    d0 : Method-2 distance scale [m].
    w_rates, w_du, w_vw : penalties on body rates, on input changes (scaled) and on v, w.
    margin_angle, margin_airspeed, margin_altitude : tightening of the envelope limits.
    moment_fraction : fraction of the envelope's moment bounds the planner may use.
    guesses : when to roll out the ``bank_guesses``: "always" (every replan), "lost" (first
        call, target not in view, recapture, or after a rejected solve), "never".
    bank_guesses : constant-bank autopilot rollouts scored as candidates [rad].
    switch_margin : a guess replaces the shifted plan only if it scores better by this much.
    rollout_update : the rollouts update the autopilot control every this many sub-steps.
    max_iter, max_cold_iter, max_first_iter, tol, acceptable_tol, acceptable_iter, hessian,
        mu_strategy : IPOPT options (``max_iter`` caps warm-started solves, ``max_cold_iter``
        solves from a guess, ``max_first_iter`` each solve of the first-call multistart). The
        iteration caps bound a replan's work; they, not wall time, decide what is flown.
    max_solve_time_s, max_cold_solve_time_s : IPOPT wall-time safety caps of warm / cold
        solves; far above what the iteration caps take on an idle machine.
    mu_init_warm : IPOPT's initial barrier parameter for warm-started solves.
    first_multistart, max_first_solve_time_s : at the first call (and after the fallback
        planner flew) solve from every guess, each capped at this time, and keep the best (the
        only replan allowed to exceed ~80 ms).
    jit, jit_flags : compile the node functions with gcc (cached on disk).
    accept_excess_deg, accept_excess_mps, accept_excess_m : largest envelope excess on the
        sub-step grid (angles and rates / airspeed / altitude) of a plan that is flown.
    accept_defect : largest scaled shooting defect of an unconverged iterate that is flown.
    min_shift_horizon_s, max_open_loop_s : the shifted previous plan is a fallback (after an
        exception) only while it has this much horizon left and is at most this old.
    recapture : use the sigma-point expected visibility while the target is lost (see module).
    recapture_after_s, recapture_trace_m2 : the "lost" rule (see module doc).
    recapture_weight, tau_recapture : weight and tanh sharpness of the expected visibility.
    recapture_process : target process model of the sigma-point forecast.
    """

    nodes: int = 20
    substeps: int = 3
    node_growth: float = 1.0
    method: int = 1
    weights: ObjectiveWeights = field(default_factory=ObjectiveWeights)
    tau: float = 0.02
    tau_cold: float = 0.05
    tau_rate: float = 0.001
    tau_uncertainty: float = 1.5
    d0: float = 100.0
    w_rates: float = 0.05
    w_du: float = 0.02
    w_vw: float = 0.01
    margin_angle: float = math.radians(1.5)
    margin_airspeed: float = 0.5
    margin_altitude: float = 2.0
    moment_fraction: float = 0.5
    guesses: str = "lost"
    bank_guesses: tuple[float, ...] = (0.0, math.radians(35.0), -math.radians(35.0))
    switch_margin: float = 0.5
    rollout_update: int = 1
    max_iter: int = 60
    max_cold_iter: int = 60
    max_first_iter: int = 300
    tol: float = 1e-4
    acceptable_tol: float = 5e-2
    acceptable_iter: int = 1
    hessian: str = "exact"
    mu_strategy: str = "monotone"
    max_solve_time_s: float = 0.5
    max_cold_solve_time_s: float = 0.5
    mu_init_warm: float = 1e-3
    first_multistart: bool = True
    max_first_solve_time_s: float = 1.0
    jit: bool = True
    jit_flags: str = "-O1"
    accept_excess_deg: float = 0.5
    accept_excess_mps: float = 0.3
    accept_excess_m: float = 1.0
    accept_defect: float = 0.02
    min_shift_horizon_s: float = 2.0
    max_open_loop_s: float = 3.0
    recapture: bool = True
    recapture_after_s: float = 2.0
    recapture_trace_m2: float = 400.0
    recapture_weight: float = 1.0
    tau_recapture: float = 0.1
    recapture_process: ProcessModel = field(default_factory=ProcessModel)


@dataclass
class _Solution:
    t0: float
    dt: float
    w: np.ndarray
    lam_x: np.ndarray | None
    lam_g: np.ndarray | None


@dataclass
class _Candidate:
    name: str
    w: np.ndarray            # consistent (re-simulated) trajectory
    score: float
    ok: bool                 # envelope on the sub-step grid within the accept tolerances
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    bank: float | None = None  # a rollout: flown as the autopilot feedback at this bank
    va: float = 0.0
    defect: float = 0.0        # largest scaled shooting defect


class MPCPlanner:
    """Multiple-shooting NLP over body forces and moments, solved with IPOPT (see module doc).

    ``on_build(message)`` is called (instead of printing) before a gcc compilation starts.
    """

    name = "mpc"

    def __init__(self, params: AircraftParams, envelope: Envelope, camera: Camera,
                 settings: MPCSettings | None = None,
                 horizon_policy: HorizonPolicy | None = None,
                 fallback: Planner | None = None,
                 on_build: Callable[[str], None] | None = None) -> None:
        self.params, self.env, self.camera = params, envelope, camera
        self.s = settings or MPCSettings()
        if self.s.guesses not in ("always", "lost", "never"):
            raise ValueError(f"guesses must be 'always', 'lost' or 'never', got {self.s.guesses!r}")
        self.horizon_policy = horizon_policy or FixedHorizon(20.0)
        if fallback is None:
            from boresight.planning.baselines import BaselinePlanner

            fallback = BaselinePlanner(params, envelope, camera)
        self.fallback = fallback
        self.autopilot = Autopilot(params, envelope)
        self._u_scale = _U_SCALE
        t0 = time.perf_counter()
        self.compiled_now = False
        self._build(on_build)
        self.build_time_s = time.perf_counter() - t0
        self.reset()

    # --- NLP construction -----------------------------------------------------------------
    @staticmethod
    def _path(x: Any, P: Any, interior: bool) -> Any:
        """Envelope rows of one state: airspeed^2, two alpha rows, beta (all points) and, at
        sub-steps inside a node, roll and pitch (at the node ends these and the rates and
        altitude are plain variable bounds). The alpha/beta limits are parameters."""
        u, v, w = x[3], x[4], x[5]
        va2 = u**2 + v**2 + w**2
        rows = [va2, w - u * P[_I["tan_alpha_max"]], w - u * P[_I["tan_alpha_min"]],
                v**2 - P[_I["sin2_beta"]] * va2]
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

    def _node_function(self, recap: bool) -> ca.Function:
        """One shooting interval as an SX function (the NLP calls it N times).

        Inputs: ``y = (z_{k-1}, v_{k-1}, v_k, z_k)`` (scaled previous node state and control,
        this node's control and end state; 36), the global parameters, this node's sigma-point
        positions (2 x 9), the node's start time and length in units of ``dt``, and a 0/1 flag
        for the last node. Outputs: ``[defect (12); envelope rows at every sub-step]`` and the
        node's cost (running reward and penalties, input-change penalty, terminal terms on the
        last node and, in the ``recap`` variant, the recapture reward at the node end with the
        mean's tracking reward scaled by ``1 - rho``).
        """
        M = self.s.substeps
        xs = ca.DM(_X_SCALE)
        us = ca.DM(self._u_scale)
        y = ca.SX.sym("y", _NY)
        zp, vp, v, z = y[0:12], y[12:18], y[18:24], y[24:36]
        P, Pk = ca.SX.sym("p", _NG), ca.SX.sym("pk", 2 * _NSIG)
        t_start, t_len, last = ca.SX.sym("ts"), ca.SX.sym("tl"), ca.SX.sym("last")

        def g(name: str) -> Any:
            return P[_I[name]]

        dt, tau = g("dt"), g("tau")
        el, az, fov, rmax = g("elevation"), g("azimuth"), g("fov"), g("max_range")
        wt = ObjectiveWeights(visibility=g("w_vis"), centring=g("w_centring"), cos_xi=g("w_cos"),
                              range=g("w_range"), terminal_cos_xi=g("w_term_cos"),
                              terminal_range=g("w_term_range"), offset=g("w_offset"),
                              terminal_offset=g("w_term_offset"))
        rho = g("rho") if recap else 0.0
        h = dt * t_len / M
        uk = v * us
        xk = zp * xs

        def target_at(tj: Any) -> Any:
            return ca.vertcat(g("tg_n") + g("tg_vn") * tj, g("tg_e") + g("tg_ve") * tj,
                              g("tg_d"))

        rows, cost = [], g("w_du") * ca.sumsqr(v - vp)
        for j in range(M):
            xk = rk4_step(xk, uk, self.params, h)
            xe = z * xs if j == M - 1 else xk
            tj = dt * t_start + (j + 1) * h
            tr, sh = stage_terms(xe, target_at(tj), elevation=el,
                                 azimuth=az, fov=fov, max_range=rmax, method=g("method"),
                                 tau=tau + g("tau_rate") * tj, weights=wt, d0=g("d0"))
            cost = cost - h * ((1.0 - rho) * tr + sh) + h * g("w_rates") * ca.sumsqr(xe[9:12]) \
                + h * g("w_vw") * (xe[4] ** 2 + xe[5] ** 2)
            rows.append(self._path(xe, P, interior=j < M - 1))
        xN = z * xs
        # recapture: expected visibility over the sigma points at the node end (§VI)
        a = optical_axis_ned(xN[6], xN[7], xN[8], el, az)
        exp_vis = 0
        for i in range(_NSIG if recap else 0):
            d = ca.vertcat(Pk[2 * i] - xN[0], Pk[2 * i + 1] - xN[1], g("tg_d") - xN[2])
            rng = ca.sqrt(ca.sumsqr(d) + 1e-9)
            c = ca.dot(a, d) / rng
            exp_vis = exp_vis + P[_I["w_sigma"] + i] * visibility_smooth(
                c, fov, g("tau_recapture")) * range_gate_smooth(rng, rmax, 20.0)
        cost = cost - rho * g("w_recapture") * dt * t_len * exp_vis
        p_tN = target_at(dt * (t_start + t_len))
        cost = cost + last * (
            -wt.terminal_cos_xi * cos_xi_state(xN, p_tN, el, az)
            + wt.terminal_range * range_penalty(slant_range(xN, p_tN), soft_range(rmax))
            + wt.terminal_offset * footprint_offset_sq(xN, p_tN, el, az, fov))
        gv = ca.vertcat(z - xk / xs, *rows)   # shooting defect (scaled), then envelope rows
        return ca.Function("mpc_rnode" if recap else "mpc_node", [y, P, Pk, t_start, t_len, last],
                           [gv, cost])

    def _node_times(self) -> tuple[np.ndarray, np.ndarray]:
        """Node start times and lengths in units of ``dt = T_hor / N`` (they sum to N)."""
        N, gr = self.s.nodes, self.s.node_growth
        lens = gr ** np.arange(N)
        lens = lens * N / lens.sum()
        return np.concatenate([[0.0], np.cumsum(lens)[:-1]]), lens

    def _build(self, on_build: Callable[[str], None] | None) -> None:
        s = self.s
        N, M = s.nodes, s.substeps
        self._nw = 18 * N
        self._np = _NG + 2 * _NSIG * N
        self._g_block = 12 + _N_INTERIOR * (M - 1) + _N_END
        # plant integrator of one node (re-simulation) and one step (rollouts)
        xi, ui, hi = ca.SX.sym("x", 12), ca.SX.sym("u", 6), ca.SX.sym("h")
        xsub, xc = [], xi
        for _ in range(M):
            xc = rk4_step(xc, ui, self.params, hi / M)
            xsub.append(xc)
        Fint = ca.Function("mpc_int", [xi, ui, hi], [ca.horzcat(*xsub)])
        Fstep = ca.Function("mpc_step", [xi, ui, hi], [rk4_step(xi, ui, self.params, hi)])
        node_fns = [self._node_derivatives(False)]
        if s.recapture:
            node_fns.append(self._node_derivatives(True))
        if s.jit:
            flat = compile_functions([f for fs in node_fns for f in fs] + [Fint, Fstep],
                                     s.jit_flags, on_build, self)
            node_fns = [flat[4 * i:4 * i + 4] for i in range(len(node_fns))]
            Fint, Fstep = flat[-2:]
        self._int, self._step = Fint, Fstep
        (lbi, ubi), (lbe, ube) = self._path_bounds(True), self._path_bounds(False)
        self._lbg = np.tile(np.concatenate([np.zeros(12), np.tile(lbi, M - 1), lbe]), N)
        self._ubg = np.tile(np.concatenate([np.zeros(12), np.tile(ubi, M - 1), ube]), N)
        lbz, ubz = self._state_bounds()
        self._lbw = np.tile(np.concatenate([lbz, self._ubv_u(-1)]), N)
        self._ubw = np.tile(np.concatenate([ubz, self._ubv_u(+1)]), N)
        self._variants = [self._assemble(*fs) for fs in node_fns]

    def _node_derivatives(self, recap: bool) -> list[ca.Function]:
        """The node function, its constraint Jacobian, cost gradient and Lagrangian Hessian."""
        Fn = self._node_function(recap)
        pre = "mpc_rnode" if recap else "mpc_node"
        y, P, Pk, ts, tl, last = [Fn.sx_in(i) for i in range(6)]
        g_n, c_n = Fn(y, P, Pk, ts, tl, last)
        lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g_n.numel())
        Jg_n = ca.jacobian(g_n, y)
        H_n = ca.tril(ca.hessian(lam_f * c_n + ca.dot(lam_g, g_n), y)[0])
        args_sx = [y, P, Pk, ts, tl, last]
        Fj = ca.Function(pre + "_jac", args_sx, [Jg_n])
        Fgr = ca.Function(pre + "_grad", args_sx, [ca.gradient(c_n, y)])
        Fh = ca.Function(pre + "_hess", [*args_sx, lam_f, lam_g], [H_n])
        return [Fn, Fj, Fgr, Fh]

    def _assemble(self, Fn: Any, Fj: Any, Fgr: Any, Fh: Any) -> dict[str, Any]:
        """Outer (MX) assembly over the nodes: IPOPT solvers (warm / cold) and ``fg``."""
        s = self.s
        N = s.nodes
        # --- outer (MX) assembly over the nodes --------------------------------------------
        W, Pm = ca.MX.sym("x", self._nw), ca.MX.sym("p", self._np)
        Lf, Lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self._g_block * N)
        blk = ca.reshape(W, 18, N)
        Z, V = blk[0:12, :], blk[12:18, :]
        Pg = Pm[0:_NG]
        PK = ca.reshape(Pm[_NG:], 2 * _NSIG, N)
        x0s, ups = Pg[0:12] / ca.DM(_X_SCALE), Pg[12:18] / ca.DM(self._u_scale)
        Y = ca.vertcat(ca.horzcat(x0s, Z[:, 0:N - 1]), ca.horzcat(ups, V[:, 0:N - 1]), V, Z)
        t_s, t_l = self._node_times()
        node_args = [Y, ca.repmat(Pg, 1, N), PK, ca.DM(t_s).T, ca.DM(t_l).T,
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
        grad = scatter(gb, gidx, None, self._nw, 1, sym=False)
        jac = scatter(Jb, gidx, self._g_block, self._g_block * N, self._nw, sym=False)
        hess = scatter(Hb, gidx, None, self._nw, self._nw, sym=True)
        grad_f = ca.Function("nlp_grad_f", [W, Pm], [f_expr, ca.densify(grad)],
                             ["x", "p"], ["f", "grad_f_x"])
        jac_g = ca.Function("nlp_jac_g", [W, Pm], [g_expr, jac], ["x", "p"], ["g", "jac_g_x"])
        hess_l = ca.Function("nlp_hess_l", [W, Pm, Lf, Lg], [hess],
                             ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        fg = ca.Function("nlp_fg", [W, Pm], [f_expr, g_expr])
        opts: dict[str, Any] = {
            "print_time": False, "record_time": True, "grad_f": grad_f, "jac_g": jac_g,
            "calc_lam_p": False,
            "no_nlp_grad": True,
            "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.max_iter": s.max_cold_iter, "ipopt.tol": s.tol,
            "ipopt.acceptable_tol": s.acceptable_tol,
            "ipopt.acceptable_iter": s.acceptable_iter,
            "ipopt.hessian_approximation": s.hessian,
            "ipopt.mu_strategy": s.mu_strategy,
            "ipopt.max_wall_time": s.max_cold_solve_time_s,
            "ipopt.linear_solver": "mumps",
            # measured (benchmarks/solver_replay.py): ~15 % less time per iteration without
            # MUMPS's scaling, same iterations and solutions on these well-scaled variables
            "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0,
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
        first = dict(opts)
        first["ipopt.max_wall_time"] = s.max_first_solve_time_s
        first["ipopt.max_iter"] = s.max_first_iter
        return {"cold": ca.nlpsol("mpc_cold", "ipopt", nlp, opts),
                "first": ca.nlpsol("mpc_first", "ipopt", nlp, first),
                "warm": ca.nlpsol("mpc_warm", "ipopt", nlp, warm), "fg": fg}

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
        self._t_solved = -math.inf
        self._t_detect = -math.inf
        self._rejected = False
        self._tau_extra = 0.0   # tau growth from the estimate's uncertainty (this replan)
        self.horizon_policy.reset()

    def _unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        blk = w.reshape(self.s.nodes, 18)
        return blk[:, :12] * _X_SCALE, blk[:, 12:] * self._u_scale

    def _pack(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        return np.hstack([X / _X_SCALE, U / self._u_scale]).ravel()

    def _simulate(self, x0: np.ndarray, dt: float,
                  U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integrate the node controls ``U`` (the first ``len(U)`` nodes) with the planner's
        own integrator: packed states/controls and the sub-step states, (len(U) * M, 12)."""
        N = len(U)
        _, lens = self._node_times()
        lo, hi = self._ubv_u(-1) * self._u_scale, self._ubv_u(1) * self._u_scale
        X, Uo, subs = np.empty((N, 12)), np.clip(U, lo, hi), []
        x = np.asarray(x0, dtype=float)
        for k in range(N):
            xsub = np.asarray(self._int(x, Uo[k], dt * lens[k])).T
            subs.append(xsub)
            x = xsub[-1]
            X[k] = x
        return self._pack(X, Uo), np.vstack(subs)

    def _rollout(self, x0: np.ndarray, dt: float, bank: float,
                 va: float) -> tuple[np.ndarray, np.ndarray]:
        """Autopilot rollout at constant bank, level pitch and airspeed ``va`` with the control
        updated every ``rollout_update`` sub-steps: node-end states and node-averaged controls
        (packed; an initial guess, not exactly consistent) and the sub-step states."""
        N, M = self.s.nodes, self.s.substeps
        _, lens = self._node_times()
        lo, hi = self._ubv_u(-1) * self._u_scale, self._ubv_u(1) * self._u_scale
        X, U, subs = np.empty((N, 12)), np.zeros((N, 6)), []
        x = np.asarray(x0, dtype=float)
        for k in range(N):
            h = dt * lens[k] / M
            for j in range(M):
                if j % self.s.rollout_update == 0:
                    uk = np.clip(self.autopilot.control(x, bank, 0.0, va), lo, hi)
                x = np.asarray(self._step(x, uk, h)).ravel()
                U[k] += uk / M
                subs.append(x)
            X[k] = x
        return self._pack(X, U), np.array(subs)

    def _excess_ok(self, xsub: np.ndarray) -> tuple[bool, float]:
        """Envelope check on sub-step states: (within the accept tolerances, total excess)."""
        ex = self.env.excess(xsub.T)
        s = self.s
        bad, total = 0.0, 0.0
        for k, v in ex.items():
            if k.endswith("_N") or k.endswith("_Nm"):
                continue
            tol = (s.accept_excess_deg if k.endswith("_deg") or k.endswith("_degps") else
                   s.accept_excess_mps if k.endswith("_mps") else s.accept_excess_m)
            bad += max(v - tol, 0.0)
            total += v
        return bad == 0.0, total

    def _n_check(self, dt: float) -> int:
        """Nodes that cover what may be flown open loop (``max_open_loop_s`` + one replan)."""
        t_s, lens = self._node_times()
        ends = dt * (t_s + lens)
        return int(min(self.s.nodes, np.searchsorted(ends, self.s.max_open_loop_s + 1.0) + 1))

    def _score(self, var: dict[str, Any], name: str, w: np.ndarray, p: np.ndarray,
               x0: np.ndarray, dt: float, lam_x: np.ndarray | None = None,
               lam_g: np.ndarray | None = None, xsub: np.ndarray | None = None,
               bank: float | None = None, va: float = 0.0) -> _Candidate:
        """Smooth objective + penalty on path-row violations; envelope checked on the
        sub-steps of the first nodes re-simulated from ``x0`` (or on the given ``xsub``)."""
        f, g = var["fg"](w, p)
        g = np.asarray(g).ravel().reshape(self.s.nodes, self._g_block)
        lb = self._lbg.reshape(g.shape)
        ub = self._ubg.reshape(g.shape)
        viol = np.maximum(lb - g, 0.0) + np.maximum(g - ub, 0.0)
        defect = float(np.max(np.abs(g[:, :12])))
        scale = np.where(np.isfinite(lb), np.abs(lb), 0.0) + np.where(np.isfinite(ub),
                                                                      np.abs(ub), 0.0)
        path = viol[:, 12:] / np.maximum(scale[:, 12:], 1.0)
        if xsub is None:
            _, U = self._unpack(w)
            _, xsub = self._simulate(x0, dt, U[:self._n_check(dt)])
        ok, excess = self._excess_ok(xsub)
        return _Candidate(name, w, float(f) + 1e2 * float(np.sum(path)) + 1e3 * excess, ok,
                          lam_x, lam_g, bank, va, defect)

    def _shifted(self, t: float, dt: float, x0: np.ndarray) -> _Solution | None:
        """Previous solution moved to the new node times (primal and dual)."""
        pv = self._prev
        if pv is None:
            return None
        N, M = self.s.nodes, self.s.substeps
        t_s, lens = self._node_times()
        tk_new, tk_old = t + dt * (t_s + lens), pv.t0 + pv.dt * (t_s + lens)
        tu_new, tu_old = t + dt * t_s, pv.t0 + pv.dt * t_s
        X, U = self._unpack(pv.w)
        Xn = np.stack([np.interp(tk_new, tk_old, X[:, i]) for i in range(12)], axis=1)
        iu = np.clip(np.searchsorted(tu_old, tu_new + 1e-9, side="right") - 1, 0, N - 1)
        Un = U[iu]
        for k in range(N):   # tail beyond the old horizon: integrate with the held control
            if tk_new[k] > tk_old[-1] + 1e-9:
                x = Xn[k - 1] if k > 0 else x0
                Xn[k] = np.asarray(self._int(x, Un[k], dt * lens[k]))[:, M - 1]
        lx = pv.lam_x.reshape(N, 18)[iu].ravel() if pv.lam_x is not None else None
        lg = pv.lam_g.reshape(N, self._g_block)[iu].ravel() if pv.lam_g is not None else None
        return _Solution(t, dt, self._pack(Xn, Un), lx, lg)

    def _params(self, x0: np.ndarray, target: TargetState, t: float, dt: float,
                tau: float, sigma: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """The NLP parameter vector (layout ``_PG``, then the sigma-point positions)."""
        s, cam, e = self.s, self.camera, self.env
        # target predicted at constant speed and heading from the estimate at target.t (§V)
        vn = target.speed * math.cos(target.heading)
        ve = target.speed * math.sin(target.heading)
        lag = t - target.t
        w = s.weights
        rmax = cam.max_range if math.isfinite(cam.max_range) else _RANGE_INF
        ma = s.margin_angle
        pg = np.zeros(_NG)
        pg[0:12], pg[12:18] = x0, self._u_last
        vals = dict(dt=dt, tau=tau, tau_rate=s.tau_rate + self._tau_extra,
                    elevation=cam.elevation,
                    azimuth=cam.azimuth, fov=cam.fov, max_range=rmax, method=float(s.method),
                    d0=s.d0, w_vis=w.visibility,
                    w_centring=w.centring, w_cos=w.cos_xi, w_range=w.range,
                    w_term_cos=w.terminal_cos_xi, w_term_range=w.terminal_range,
                    w_offset=w.offset, w_term_offset=w.terminal_offset,
                    w_rates=s.w_rates, w_du=s.w_du, w_vw=s.w_vw,
                    tan_alpha_max=math.tan(e.alpha_max - ma),
                    tan_alpha_min=math.tan(e.alpha_min + ma),
                    sin2_beta=math.sin(e.beta_max - ma) ** 2,
                    tg_n=target.north + vn * lag, tg_e=target.east + ve * lag,
                    tg_d=target.down, tg_vn=vn, tg_ve=ve, rho=0.0,
                    w_recapture=s.recapture_weight, tau_recapture=s.tau_recapture)
        for k, v in vals.items():
            pg[_I[k]] = v
        pk = np.zeros((s.nodes, _NSIG, 2))
        if sigma is not None:
            pos, wts = sigma                    # (9, N, 2), (9,)
            pg[_I["rho"]] = 1.0
            pg[_I["w_sigma"]:_I["w_sigma"] + _NSIG] = wts
            pk = np.transpose(pos, (1, 0, 2))
        else:
            pk[:] = [pg[_I["tg_n"]], pg[_I["tg_e"]]]
        return np.concatenate([pg, pk.reshape(-1)])

    def _sigma(self, t: float, dt: float, estimate: Estimate) -> tuple[np.ndarray, np.ndarray]:
        """Sigma points of the predicted target distribution at the node ends."""
        from boresight.estimation.ukf import sigma_point_forecast

        t_s, lens = self._node_times()
        times = np.r_[max(t, estimate.t), max(t, estimate.t) + dt * (t_s + lens)]
        fc = sigma_point_forecast(estimate, times, self.s.recapture_process)
        return np.asarray(fc.positions)[:, 1:, :], np.asarray(fc.weights)

    def _tau_from_uncertainty(self, x0: np.ndarray, estimate: Estimate | None) -> float:
        """Extra growth of tau along the horizon from the estimate's speed and heading
        uncertainty: the predicted target's spread grows at ``sqrt((v s_psi)^2 + s_v^2)`` m/s,
        seen from the aircraft's height that is an angle rate, about ``sin(mu/2)`` times it in
        ``cos xi`` units; times ``tau_uncertainty``."""
        k = self.s.tau_uncertainty
        if k <= 0.0 or estimate is None:
            return 0.0
        P, v = np.asarray(estimate.cov), float(estimate.mean[2])
        rate = math.sqrt((v**2) * max(P[3, 3], 0.0) + max(P[2, 2], 0.0))
        h = max(-float(x0[2]), 10.0)
        return k * math.sin(self.camera.fov / 2.0) * rate / h

    def is_lost(self, t: float, estimate: Estimate | None) -> bool:
        """The documented "target lost" rule (module doc); updates the detection clock."""
        if estimate is None:
            return False
        if estimate.accepted is True:
            self._t_detect = t
        if not self.s.recapture:
            return False
        trace = float(estimate.cov[0, 0] + estimate.cov[1, 1])
        return t - self._t_detect > self.s.recapture_after_s or trace > self.s.recapture_trace_m2

    def _solve(self, solver: Any, w0: np.ndarray, p: np.ndarray, lam_x: np.ndarray | None,
               lam_g: np.ndarray | None) -> dict[str, Any]:
        args = dict(x0=w0, p=p, lbx=self._lbw, ubx=self._ubw, lbg=self._lbg, ubg=self._ubg)
        if lam_x is not None and lam_g is not None:
            args.update(lam_x0=lam_x, lam_g0=lam_g)
        r = solver(**args)
        st = solver.stats()
        g = np.asarray(r["g"]).ravel()
        viol = float(np.max(np.maximum(self._lbg - g, 0) + np.maximum(g - self._ubg, 0)))
        ok = st["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        return {"w": np.asarray(r["x"]).ravel(), "f": float(r["f"]), "ok": ok, "viol": viol,
                "lam_x": np.asarray(r["lam_x"]).ravel(), "lam_g": np.asarray(r["lam_g"]).ravel(),
                "status": st["return_status"], "iter": int(st["iter_count"]), "stats": st}

    # --- Planner protocol ---------------------------------------------------------------------
    def plan(self, t: float, own_state: np.ndarray, target: TargetState,
             estimate: Estimate | None = None) -> Plan:
        t_start = time.perf_counter()
        s = self.s
        x0 = np.asarray(own_state, dtype=float)
        seen = bool(self.camera.sees(x0[:3], x0[6:9], target.p_ned))
        lost = self.is_lost(t, estimate)
        T = float(self.horizon_policy.update(t, np.array([target.north, target.east]), seen))
        dt = T / s.nodes
        if self._prev_plan is not None:
            self._u_last = np.asarray(self._prev_plan.control(t - 1e-6, x0), dtype=float)
        iters, status = 0, "no solve"
        try:
            recap = lost and estimate is not None and len(self._variants) > 1
            var = self._variants[1 if recap else 0]
            sigma = self._sigma(t, dt, estimate) if recap else None
            self._tau_extra = self._tau_from_uncertainty(x0, estimate)
            p = self._params(x0, target, t, dt, s.tau, sigma)
            cands = self._candidates(var, t, dt, x0, p, seen, lost)
            best = min(cands, key=lambda c: c.score)
            start = best
            if cands[0].name == "shifted" and cands[0].score <= best.score + s.switch_margin:
                start = cands[0]
            warm = start.lam_x is not None
            p_cold = self._params(x0, target, t, dt, s.tau_cold, sigma)
            if self._prev is None and s.first_multistart:
                # first call (or after the fallback planner): every guess is solved (the
                # "first" solver, capped at max_first_solve_time_s each) and the best kept
                rs = [self._solve(var["first"], c.w, p_cold, None, None) for c in cands]
                good = [x for x in rs if x["ok"]] or rs
                r = min(good, key=lambda x: x["f"])
                r["iter"] = sum(x["iter"] for x in rs)
            else:
                r = self._solve(var["warm" if warm else "cold"], start.w,
                                p if warm else p_cold, start.lam_x, start.lam_g)
            iters, status = r["iter"], r["status"]
            flown, keep = None, False
            if np.all(np.isfinite(r["w"])):
                sol = self._score(var, "solve", r["w"], p, x0, dt, r["lam_x"], r["lam_g"])
                if sol.ok and (r["ok"] or (sol.defect < s.accept_defect
                                           and sol.score <= start.score)):
                    flown = sol
                # the iterate (even unconverged) is the next warm start: work carries over
                keep = r["ok"] or sol.defect < 0.1
                if keep:
                    self._prev = _Solution(t, dt, r["w"], r["lam_x"], r["lam_g"])
            if flown is None:
                usable = [c for c in cands if c.ok and (c.bank is not None
                                                         or c.defect < s.accept_defect)]
                if not usable:
                    raise RuntimeError(f"no candidate within the envelope ({status})")
                flown = min(usable, key=lambda c: c.score)
                if not keep:
                    self._prev = _Solution(t, dt, flown.w, flown.lam_x, flown.lam_g)
            self._rejected = flown.name != "solve"
            converged = flown.name == "solve" and r["ok"]
            info = {"objective": flown.score, "start": start.name, "flown": flown.name,
                    "seen": float(seen), "recapture": float(recap), "candidates": len(cands),
                    **_ipopt_split_ms(r.get("stats", {}))}
        except Exception as exc:  # noqa: BLE001 - a planner must never raise
            self._rejected = True
            return self._fallback_plan(t, x0, target, t_start, iters, f"exception: {exc}")
        X, U = self._unpack(flown.w)
        st = status if flown.name == "solve" else f"{flown.name} ({status})"
        feedback = None
        if flown.bank is not None:    # a rollout guess is flown as its own autopilot law
            ap, bank, va = self.autopilot, flown.bank, flown.va

            def feedback(tk: float, x: np.ndarray) -> np.ndarray:
                return ap.control(x, bank, 0.0, va)

        plan = Plan(t0=t, horizon_s=T, node_dt=dt, controls=U, feedback=feedback,
                    predicted_states=np.vstack([x0, X]),
                    stats=SolverStats(time_s=time.perf_counter() - t_start, iterations=iters,
                                      status=st, success=converged,
                                      fallback=flown.name != "solve"),
                    info=info)
        if s.node_growth != 1.0:   # Plan takes a uniform control grid
            lens = self._node_times()[1]
            plan.controls = _resample_uniform(U, dt, lens)
            plan.node_dt = dt * float(np.min(lens))
            plan.predicted_states = None
        self._prev_plan = plan
        self._t_solved = t
        return plan

    def _candidates(self, var: dict[str, Any], t: float, dt: float, x0: np.ndarray,
                    p: np.ndarray, seen: bool, lost: bool) -> list[_Candidate]:
        """Scored candidates: the shifted previous solution first, then autopilot rollouts."""
        s = self.s
        out = []
        sh = self._shifted(t, dt, x0)
        if sh is not None:
            out.append(self._score(var, "shifted", sh.w, p, x0, dt, sh.lam_x, sh.lam_g))
        if sh is None or s.guesses == "always" or (
                s.guesses == "lost" and (not seen or lost or self._rejected)):
            va = float(np.clip(np.linalg.norm(x0[3:6]), self.env.airspeed_min + 2,
                               self.env.airspeed_max - 2))
            for bank in s.bank_guesses if s.guesses != "never" else s.bank_guesses[:1]:
                w, xsub = self._rollout(x0, dt, bank, va)
                out.append(self._score(var, f"guess {math.degrees(bank):+.0f}", w, p, x0, dt,
                                       xsub=xsub, bank=bank, va=va))
        return out

    def _safe_open_loop(self, x0: np.ndarray, t: float, t0: float, node_dt: float,
                        controls: np.ndarray, dt: float = 0.02) -> bool:
        """Whether replaying ``controls`` from ``x0`` keeps the envelope (within the accept
        tolerances) on the plant's own grid for ``max_open_loop_s``: an old plan is flown only
        if it is still safe from where the aircraft really is."""
        x = np.array(x0, dtype=float)
        xs = [x]
        for k in range(int(round(self.s.max_open_loop_s / dt))):
            tk = t + k * dt
            j = int(np.clip((tk - t0) // node_dt, 0, len(controls) - 1))
            x = rk4_step(x, controls[j], self.params, dt)
            xs.append(x)
        ex = self.env.excess(np.array(xs).T)
        s = self.s
        lim = {"airspeed_mps": s.accept_excess_mps, "altitude_m": s.accept_excess_m}
        return all(v <= lim.get(k, s.accept_excess_deg) for k, v in ex.items())

    def _fallback_plan(self, t: float, x0: np.ndarray, target: TargetState, t_start: float,
                       iters: int, status: str) -> Plan:
        pp = self._prev_plan
        if pp is not None and pp.controls is not None:
            k0 = int(round((t - pp.t0) / pp.node_dt))
            rest = pp.controls[k0:]
            if (len(rest) * pp.node_dt >= self.s.min_shift_horizon_s
                    and t - self._t_solved <= self.s.max_open_loop_s
                    and (pp.feedback is not None or self._safe_open_loop(
                        x0, t, pp.t0 + k0 * pp.node_dt, pp.node_dt, rest))):
                t0 = pp.t0 + k0 * pp.node_dt
                self._prev_plan = Plan(t0=t0, horizon_s=len(rest) * pp.node_dt, node_dt=pp.node_dt,
                            controls=rest.copy(), feedback=pp.feedback,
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


def _ipopt_split_ms(st: dict[str, Any]) -> dict[str, float]:
    """Where one IPOPT solve spent its wall time [ms]: function evaluations (objective,
    constraints, their derivatives, Hessian), the rest (linear algebra and IPOPT itself), and
    the total."""
    if "t_wall_total" not in st:
        return {}
    evals = sum(float(v) for k, v in st.items() if k.startswith("t_wall_nlp_"))
    total = float(st["t_wall_total"])
    return {"ipopt_total_ms": 1e3 * total, "ipopt_eval_ms": 1e3 * evals,
            "ipopt_linalg_other_ms": 1e3 * max(total - evals, 0.0),
            "ipopt_iterations": float(st.get("iter_count", 0))}


def _resample_uniform(U: np.ndarray, dt: float, lens: np.ndarray) -> np.ndarray:
    """Controls of a non-uniform node grid on a uniform grid of ``dt * min(lens)``."""
    h = dt * float(np.min(lens))
    ends = dt * np.cumsum(lens)
    tk = h * np.arange(int(round(ends[-1] / h)))
    return U[np.clip(np.searchsorted(ends, tk + 1e-9, side="right"), 0, len(U) - 1)]


def warmup(params: AircraftParams | None = None, settings: MPCSettings | None = None,
           on_build: Callable[[str], None] | None = None) -> float:
    """Build (and, if not cached, compile) the solver for ``params``/``settings`` once, so
    later planners start instantly. Returns the build time [s]. Any envelope/camera works:
    they are NLP parameters."""
    pl = MPCPlanner(params or AircraftParams.aerosonde(), Envelope(),
                    Camera(elevation=math.radians(90.0), fov=math.radians(60.0)), settings,
                    on_build=on_build)
    return pl.build_time_s
