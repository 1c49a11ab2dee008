"""The MPC's nonlinear program: multiple shooting over body forces and moments (paper §III).

Decision variables are the paper's inputs, the non-gravitational body forces and moments
``u = (fx, fy, fz, l, m, n)``, piecewise constant over ``N`` nodes of ``dt = T_hor / N`` seconds
(scaled). The node states are variables too; each node is integrated with ``substeps`` steps of
:func:`boresight.aircraft.rk4_step` on CasADi ``SX`` -- the plant's own code -- and the stage
reward is :func:`boresight.objectives.stage_terms` (the objectives' own code).

**Where the envelope is imposed.** At every sub-step inside a node: airspeed, angle of attack,
sideslip, roll, pitch and the body rates (constraint rows). At every node end: airspeed, angle of
attack, sideslip (rows) and roll, pitch, the three body rates and altitude (variable bounds). The
forces and moments are variable bounds (moments at ``moment_fraction`` of the envelope's). So the
altitude, which changes slowly, holds at the node ends only; the planner checks every candidate
it flies on the sub-step grid (:mod:`boresight.planning.mpc.receding`) and the run reports the
largest excess on the plant's own grid.

**One compiled solver serves every scenario.** Everything that describes the scenario is an NLP
*parameter* (layout :data:`PARAMETERS`): the node length ``dt``, the camera mount, field of view
and range, the objective method (a 1..2 blend selector), every weight, ``tau``, the alpha/beta
limits, the steady wind of the air-relative model (eq. 1 with ``+ wind``: the state's body
velocity is relative to the air), an airframe's lift curve (:mod:`.lift`: a penalty holding the
planned normal force to the lift at the planned angle of attack, weight 0 for the paper's rigid
body, and optionally a row per sub-step capping it at the lift at the angle-of-attack limit)
and, per node (:data:`NODE_PARAMETERS`), the predicted target -- its position at the node's
start and velocity over the node, whatever predicted it (:mod:`boresight.planning.mpc.recapture`)
-- the reward's sharpness and, while the target is lost, the sigma points of its predicted
distribution. Only the aircraft (mass, inertia), ``nodes``, ``substeps``, ``node_growth`` and
whether there are lift rows are compiled in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable
from typing import Any

import casadi as ca
import numpy as np

from boresight._backend import vector
from boresight.aircraft import AircraftParams, Envelope, rk4_step
from boresight.camera import Camera, Mount, cos_off_axis
from boresight.objectives import (
    Objective,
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
from boresight.planning.mpc.assembly import assemble, split_hessian
from boresight.planning.mpc.codegen import built_once, compile_cached, compiler_key
from boresight.planning.mpc.layout import (
    INDEX,
    NG,
    NK,
    NODE_INDEX,
    NSIG,
    RANGE_INF,
    X_SCALE,
    NodeTargets,
    input_scale,
)
from boresight.planning.mpc.lift import lift_capacity, lift_defect
from boresight.planning.mpc.settings import MPCSettings

__all__ = ["Transcription"]

_N_INTERIOR, _N_END = 9, 4  # envelope rows per sub-step inside a node / at a node end
_NY = 36  # node-function variables: z_{k-1}, v_{k-1}, v_k, z_k


class Transcription:
    """The NLP functions of one planner (aircraft and NLP shape compiled in).

    Attributes: ``variants`` (the plain NLP and, with recapture, the one whose reward is the
    expected visibility over sigma points; each a dict of the CasADi functions ``nlp``,
    ``grad_f``, ``jac_g``, ``hess_l``, ``fg``), the variable and constraint bounds, and the
    planner's own integrators ``integrate`` (one node, every sub-step) and ``step``.
    """

    def __init__(self, params: AircraftParams, envelope: Envelope, settings: MPCSettings,
                 on_build: Callable[[str], None] | None = None) -> None:
        self.params, self.env, self.s = params, envelope, settings
        self.u_scale = input_scale(params)
        self._node_times: tuple[np.ndarray, np.ndarray] | None = None
        ts = settings.transcription
        self.N, self.M = ts.nodes, ts.substeps
        N, M = self.N, self.M
        self.nw = 18 * N
        self.np = NG + NK * N
        # an airframe's lift may cap the planned normal force: one row per sub-step
        self.n_lift = M if ts.lift is not None and ts.lift_cap else 0
        self.g_block = 12 + _N_INTERIOR * (M - 1) + _N_END + self.n_lift
        key = (params, N, M, ts.node_growth, ts.fine_nodes, ts.fine_split, compiler_key(),
               settings.recapture.enabled, settings.solver.jit, settings.solver.jit_flags,
               self.n_lift, settings.solver.hessian == "convexified")
        built, made = built_once(key, lambda: self._functions(key, on_build))
        self.integrate, self.step, self.variants, compiled, self.codegen_error = built
        self.compiled_now = made and compiled
        (lbi, ubi), (lbe, ube) = self.envelope_bounds(True), self.envelope_bounds(False)
        lbl, ubl = np.zeros(self.n_lift), np.full(self.n_lift, np.inf)
        self.lbg = np.tile(np.concatenate([np.zeros(12), np.tile(lbi, M - 1), lbe, lbl]), N)
        self.ubg = np.tile(np.concatenate([np.zeros(12), np.tile(ubi, M - 1), ube, ubl]), N)
        lbz, ubz = self._state_bounds()
        self.lbw = np.tile(np.concatenate([lbz, self.u_bounds(-1) / self.u_scale]), N)
        self.ubw = np.tile(np.concatenate([ubz, self.u_bounds(+1) / self.u_scale]), N)

    def _functions(self, key: Hashable,
                   on_build: Callable[[str], None] | None) -> tuple[Any, ...]:
        """What is compiled in (shared by every planner of this shape ``key``,
        :func:`built_once`): the node integrator and step, the NLP variants, whether gcc ran
        and why not. A shape compiled before, by any process, is loaded from its libraries
        without building the symbolic functions (:func:`compile_cached`)."""
        M, params, settings = self.M, self.params, self.s
        n_var = 2 if settings.recapture.enabled else 1

        def make() -> list[ca.Function]:
            xi, ui = ca.SX.sym("x", 12), ca.SX.sym("u", 6)
            hi, wi = ca.SX.sym("h"), ca.SX.sym("w", 3)
            xsub, xc = [], xi
            for _ in range(M):
                xc = rk4_step(xc, ui, params, hi / M, wi)
                xsub.append(xc)
            Fint = ca.Function("mpc_int", [xi, ui, hi, wi], [ca.horzcat(*xsub)])
            Fstep = ca.Function("mpc_step", [xi, ui, hi, wi], [rk4_step(xi, ui, params, hi, wi)])
            node_fns = [f for recap in (False, True)[:n_var]
                        for f in self._node_derivatives(recap)]
            return [*node_fns, Fint, Fstep]

        compiled_now, error = False, None
        if settings.solver.jit:
            flat, compiled_now, error = compile_cached(key, make, settings.solver.jit_flags,
                                                       on_build, native_calls=2)
        else:
            flat = make()
        node_fns = [flat[4 * i:4 * i + 4] for i in range(n_var)]
        Fint, Fstep = flat[-2:]
        convex = settings.solver.hessian == "convexified"
        return (Fint, Fstep, [assemble(self, *fs, convex) for fs in node_fns], compiled_now,
                error)

    # --- the envelope --------------------------------------------------------------------
    @staticmethod
    def envelope_rows(x: Any, P: Any, interior: bool) -> Any:
        """Envelope rows of one state: airspeed^2, two alpha rows, beta (all points) and, at
        sub-steps inside a node, roll, pitch and the three body rates (at the node ends these
        and the altitude are plain variable bounds). The alpha/beta limits are parameters.
        On CasADi symbols in the NLP, on numbers for a start's excess (:mod:`.recovery`)."""
        u, v, w = x[3], x[4], x[5]
        va2 = u**2 + v**2 + w**2
        rows = [va2, w - u * P[INDEX["tan_alpha_max"]], w - u * P[INDEX["tan_alpha_min"]],
                v**2 - P[INDEX["sin2_beta"]] * va2]
        if interior:
            rows += [x[6], x[7], x[9], x[10], x[11]]
        return vector(*rows)

    def envelope_bounds(self, interior: bool) -> tuple[np.ndarray, np.ndarray]:
        e, ts = self.env, self.s.transcription
        ma, inf = ts.margin_angle, np.inf
        lb = [(e.airspeed_min + ts.margin_airspeed) ** 2, -inf, 0.0, -inf]
        ub = [(e.airspeed_max - ts.margin_airspeed) ** 2, 0.0, inf, 0.0]
        if interior:
            ub += [e.roll_max - ma, e.pitch_max - ma, e.p_max - ma, e.q_max - ma, e.r_max - ma]
            lb += [-b for b in ub[4:]]
        return np.array(lb), np.array(ub)

    def _state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Scaled bounds of the node states (roll, pitch, body rates, altitude)."""
        e, ts = self.env, self.s.transcription
        ma = ts.margin_angle
        lb, ub = np.full(12, -np.inf), np.full(12, np.inf)
        ub[6:8] = [e.roll_max - ma, e.pitch_max - ma]
        ub[9:12] = [e.p_max - ma, e.q_max - ma, e.r_max - ma]
        lb[6:8], lb[9:12] = -ub[6:8], -ub[9:12]
        lb[2] = -(e.altitude_max - ts.margin_altitude)
        ub[2] = -(e.altitude_min + ts.margin_altitude)
        lb[3] = 1.0  # forward flight (alpha rows also keep u > 0)
        return lb / X_SCALE, ub / X_SCALE

    def u_bounds(self, sign: int) -> np.ndarray:
        """Upper (+1) or lower (-1) control bounds [N, N m] (unscaled)."""
        e, f = self.env, self.s.transcription.moment_fraction
        if sign > 0:
            return np.array([e.fx_max, e.fy_max, e.fz_max, f * e.l_max, f * e.m_max,
                             f * e.n_max])
        return np.array([e.fx_min, -e.fy_max, e.fz_min, -f * e.l_max, -f * e.m_max,
                         -f * e.n_max])

    # --- one shooting interval -----------------------------------------------------------
    def _node_function(self, recap: bool, parts: bool = False) -> ca.Function:
        """One shooting interval as an SX function (the NLP calls it N times).

        Inputs: ``y = (z_{k-1}, v_{k-1}, v_k, z_k)`` (scaled previous node state and control,
        this node's control and end state; 36), the global parameters, this node's parameters
        (:data:`NODE_PARAMETERS`: the target's predicted position and velocity, tau, the
        recapture weight rho and the sigma-point positions), the node's start time and length in
        units of ``dt``, and a 0/1 flag for the last node. Outputs: ``[defect (12); envelope
        rows at every sub-step; an airframe's lift rows]`` and the node's cost (running reward
        and penalties, input-change penalty, terminal terms on the last node and, in the
        ``recap`` variant, the recapture reward at the node end with the mean's tracking reward
        scaled by ``1 - rho``). With ``parts`` the cost comes as its three parts instead: the
        input-change penalty, the terms inside the node and those at its end
        (:func:`.assembly.split_hessian`).
        """
        M = self.M
        xs, us = ca.DM(X_SCALE), ca.DM(self.u_scale)
        y = ca.SX.sym("y", _NY)
        zp, vp, v, z = y[0:12], y[12:18], y[18:24], y[24:36]
        P, Pk = ca.SX.sym("p", NG), ca.SX.sym("pk", NK)
        t_start, t_len, last = ca.SX.sym("ts"), ca.SX.sym("tl"), ca.SX.sym("last")

        def g(name: str) -> Any:
            return P[INDEX[name]]

        def k(name: str) -> Any:
            return Pk[NODE_INDEX[name]]

        dt = g("dt")
        cam = Camera(Mount(g("elevation"), g("azimuth")), fov=g("fov"), max_range=g("max_range"))
        mount, fov, rmax = cam.mount, cam.fov, cam.max_range
        wt = ObjectiveWeights(visibility=g("w_vis"), centring=g("w_centring"), cos_xi=g("w_cos"),
                              range=g("w_range"), terminal_cos_xi=g("w_term_cos"),
                              terminal_range=g("w_term_range"), offset=g("w_offset"),
                              terminal_offset=g("w_term_offset"))
        objective = Objective(method=g("method"), d0=g("d0"), weights=wt)
        rho = k("rho") if recap else 0.0
        h = dt * t_len / M
        uk = v * us
        xk = zp * xs
        wind = ca.vertcat(g("wind_n"), g("wind_e"), g("wind_d"))  # air-relative model (eq. 1)
        t0 = dt * t_start   # the node's start [s after the horizon's start]

        def target_at(tj: Any) -> Any:   # the predicted target, straight over one node
            return ca.vertcat(k("tg_n") + k("tg_vn") * (tj - t0),
                              k("tg_e") + k("tg_ve") * (tj - t0), g("tg_d"))

        rows, lift_rows, cost = [], [], g("w_du") * ca.sumsqr(v - vp)
        part = [cost, 0.0, 0.0]   # the cost's input-change, inside-node and node-end terms
        unit = float(self.u_scale[2]) / 8.0
        for j in range(M):
            xk = rk4_step(xk, uk, self.params, h, wind)
            xe = z * xs if j == M - 1 else xk
            tj = dt * t_start + (j + 1) * h
            tr, sh = stage_terms(xe, target_at(tj), cam, objective,
                                 k("tau") + g("tau_rate") * (tj - t0))
            terms = (h * ((1.0 - rho) * tr + sh), h * g("w_rates") * ca.sumsqr(xe[9:12]),
                     h * g("w_vw") * (xe[4] ** 2 + g("c_w") * xe[5] ** 2),
                     h * g("w_lift") * lift_defect(xe, uk, P, unit) ** 2)
            cost = cost - terms[0] + terms[1] + terms[2] + terms[3]
            part[1 + (j == M - 1)] += -terms[0] + terms[1] + terms[2] + terms[3]
            rows.append(self.envelope_rows(xe, P, interior=j < M - 1))
            if self.n_lift:
                lift_rows.append(lift_capacity(xe, uk, P, unit))
        xN = z * xs
        # recapture: expected visibility over the sigma points at the node end (§VI)
        exp_vis = 0
        for i in range(NSIG if recap else 0):
            p_i = (Pk[NODE_INDEX["sigma"] + 2 * i], Pk[NODE_INDEX["sigma"] + 2 * i + 1],
                   g("tg_d"))
            c = cos_off_axis((xN[0], xN[1], xN[2]), (xN[6], xN[7], xN[8]), p_i, mount)
            exp_vis = exp_vis + P[INDEX["w_sigma"] + i] * visibility_smooth(
                c, fov, g("tau_recapture")) * range_gate_smooth(slant_range(xN, p_i), rmax, 20.0)
        recapture = rho * g("w_recapture") * dt * t_len * exp_vis
        cost = cost - recapture
        p_tN = target_at(dt * (t_start + t_len))
        terminal = last * (
            -wt.terminal_cos_xi * cos_xi_state(xN, p_tN, mount)
            + wt.terminal_range * range_penalty(slant_range(xN, p_tN), soft_range(rmax))
            + wt.terminal_offset * footprint_offset_sq(xN, p_tN, mount, fov))
        cost = cost + terminal
        part[2] += terminal - recapture
        # shooting defect (scaled), envelope rows, the lift rows of an airframe
        gv = ca.vertcat(z - xk / xs, *rows, *lift_rows)
        name = "mpc_rnode" if recap else "mpc_node"
        return ca.Function(name + "_parts" * parts, [y, P, Pk, t_start, t_len, last],
                           [gv, *part] if parts else [gv, cost])

    def node_times(self) -> tuple[np.ndarray, np.ndarray]:
        """Node start times and lengths in units of ``dt = T_hor / N`` (they sum to N): the
        first ``fine_nodes`` are ``1 / fine_split`` of the others, and the lengths grow by
        ``node_growth`` from node to node. Computed once (read-only arrays)."""
        if self._node_times is None:
            ts = self.s.transcription
            N, gr = self.N, ts.node_growth
            lens = gr ** np.arange(N)
            lens[:ts.fine_nodes] /= ts.fine_split
            lens = lens * N / lens.sum()
            starts = np.concatenate([[0.0], np.cumsum(lens)[:-1]])
            for a in (starts, lens):
                a.flags.writeable = False
            self._node_times = (starts, lens)
        return self._node_times

    def _node_derivatives(self, recap: bool) -> list[ca.Function]:
        """The node function, its constraint Jacobian, cost gradient and Lagrangian Hessian
        (convexified: its split blocks, :func:`.assembly.split_hessian`)."""
        Fn = self._node_function(recap)
        pre = "mpc_rnode" if recap else "mpc_node"
        y, P, Pk, ts, tl, last = [Fn.sx_in(i) for i in range(6)]
        g_n, c_n = Fn(y, P, Pk, ts, tl, last)
        lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g_n.numel())
        Jg_n = ca.jacobian(g_n, y)
        args_sx = [y, P, Pk, ts, tl, last]
        Fj = ca.Function(pre + "_jac", args_sx, [Jg_n])
        Fgr = ca.Function(pre + "_grad", args_sx, [ca.gradient(c_n, y)])
        if self.s.solver.hessian == "convexified":
            n_end = 12 + _N_INTERIOR * (self.M - 1)   # the node end's rows: its envelope
            end_rows = list(range(n_end, n_end + _N_END)) + [self.g_block - 1] * (self.n_lift > 0)
            return [Fn, Fj, Fgr, split_hessian(self._node_function(recap, True),
                                               np.array(end_rows))]
        H_n = ca.tril(ca.hessian(lam_f * c_n + ca.dot(lam_g, g_n), y)[0])
        return [Fn, Fj, Fgr, ca.Function(pre + "_hess", [*args_sx, lam_f, lam_g], [H_n])]

    # --- variables and parameters --------------------------------------------------------
    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        blk = w.reshape(self.N, 18)
        return blk[:, :12] * X_SCALE, blk[:, 12:] * self.u_scale

    def pack(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        return np.hstack([X / X_SCALE, U / self.u_scale]).ravel()

    def parameters(self, x0: np.ndarray, u_prev: np.ndarray, path: NodeTargets, dt: float,
                   tau: float, tau_rate: float, camera: Camera,
                   wind: np.ndarray | None = None) -> np.ndarray:
        """The NLP parameter vector (layout :data:`PARAMETERS`, then :data:`NODE_PARAMETERS`
        per node).

        ``path`` is the predicted target per node; tau at a node's start is ``tau + tau_rate
        t_k + path.tau_extra[k]`` and grows at ``tau_rate`` within the node; ``wind`` is the
        steady wind of the air-relative model [m/s, NED] (None: none).
        """
        s = self.s
        e, ts, obj, rc = self.env, s.transcription, s.objective, s.recapture
        w = obj.weights
        rmax = camera.max_range if math.isfinite(camera.max_range) else RANGE_INF
        ma = ts.margin_angle
        pg = np.zeros(NG)
        pg[0:12], pg[12:18] = x0, u_prev
        vals = dict(dt=dt, tau_rate=tau_rate, elevation=camera.mount.elevation,
                    azimuth=camera.mount.azimuth, fov=camera.fov, max_range=rmax,
                    method=float(obj.method), d0=obj.d0, w_vis=w.visibility,
                    w_centring=w.centring, w_cos=w.cos_xi, w_range=w.range,
                    w_term_cos=w.terminal_cos_xi, w_term_range=w.terminal_range,
                    w_offset=w.offset, w_term_offset=w.terminal_offset,
                    w_rates=ts.w_rates, w_du=ts.w_du, w_vw=ts.w_vw,
                    tan_alpha_max=math.tan(e.alpha_max - ma),
                    tan_alpha_min=math.tan(e.alpha_min + ma),
                    sin2_beta=math.sin(e.beta_max - ma) ** 2,
                    tg_d=path.down, w_recapture=rc.weight, tau_recapture=rc.tau)
        if wind is not None:
            vals.update(wind_n=wind[0], wind_e=wind[1], wind_d=wind[2])
        if ts.lift is not None:   # the angle of attack follows the lift: no penalty on w
            vals.update(w_lift=ts.w_lift, lift_k0=ts.lift[0], lift_k1=ts.lift[1], c_w=0.0)
        else:
            vals.update(c_w=1.0)
        for key, v in vals.items():
            pg[INDEX[key]] = v
        t_s, _ = self.node_times()
        pk = np.zeros((self.N, NK))
        pk[:, 0:2], pk[:, 2:4] = path.pos, path.vel
        pk[:, NODE_INDEX["tau"]] = tau + tau_rate * dt * t_s + path.tau_extra
        sig = NODE_INDEX["sigma"]
        if path.sigma is not None:
            pk[:, NODE_INDEX["rho"]] = path.rho
            pg[INDEX["w_sigma"]:INDEX["w_sigma"] + NSIG] = path.weights
            pk[:, sig:] = np.transpose(path.sigma, (1, 0, 2)).reshape(self.N, 2 * NSIG)
        else:
            pk[:, sig:] = np.tile(path.pos + path.vel * (dt * self.node_times()[1])[:, None],
                                  NSIG)
        return np.concatenate([pg, pk.reshape(-1)])
