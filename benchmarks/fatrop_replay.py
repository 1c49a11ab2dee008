"""FATROP against IPOPT on the MPC's own recorded NLPs: run a scenario once, record every
warm-started tracking NLP (as ``solver_replay.py`` does), restate each as the stage-wise optimal
control problem FATROP needs, and solve both from the same start. Single thread; writes one
JSON (default benchmarks/results/fatrop_replay.json).

    python benchmarks/fatrop_replay.py [--scenario ops-sine] [--repeat 2] [--set KEY=VALUE]
                                       [--out FILE]

FATROP (bundled with CasADi) is an interior-point solver whose linear algebra is a Riccati
recursion over the stages. It needs each stage's cost and constraints to depend only on that
stage's state and control, and the dynamics as ``x_{k+1} = f(x_k, u_k)``. The MPC's NLP has
the node-end states and the controls as variables, a rate penalty between consecutive controls
and rows at the node end, so the restatement is: state ``X_k = [s_k; v_{k-1}]`` (the 12 states
at node k's start and the previous control), control ``U_k = v_k``, ``X_0`` fixed by its
bounds, dynamics ``[F(s_k, v_k); v_k]`` with ``F`` the node's own RK4 integration, and stage
k's rows and cost the node function's with its end state replaced by ``F(s_k, v_k)`` (the same
at every feasible point; common subexpressions merged). The stage functions and their exact
derivatives are compiled like the planner's. CasADi's FATROP interface takes no multipliers, so
FATROP starts from the recorded primal point only (and its airspeed rows are scaled by 0.1: it
has no NLP scaling of its own).

Variants, NLP by NLP in turn (so a drifting machine slows all alike), after two untimed
rounds: the planner's IPOPT (primal-dual warm start, stops at the acceptable level); the same
IPOPT without the acceptable-level stop (it solves to ``tol`` as FATROP does); FATROP from the
primal start with the warm barrier parameter; FATROP from the same start with its defaults.
Reported: wall ms per solve (median, p95), iterations, ms per iteration, converged solves, and
how far each solution is from IPOPT's solved-to-tolerance one.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
from solver_replay import record_warm_nlps  # noqa: E402

from boresight import __version__  # noqa: E402
from boresight._native import compile_library  # noqa: E402
from boresight.io import write_json_atomic  # noqa: E402
from boresight.planning.mpc.codegen import scatter  # noqa: E402
from boresight.planning.mpc.layout import NG, NK, X_SCALE  # noqa: E402

NS, NU = 18, 6     # FATROP's stage state [s_k; v_{k-1}] and control v_k
AIRSPEED_ROW_SCALE = 0.1


def stage_functions(tr, row_scale: np.ndarray) -> list[ca.Function]:
    """Stage dynamics / rows / cost, their Jacobian, cost gradient and Lagrangian Hessian."""
    Fn = tr._node_function(False)
    X, U = ca.SX.sym("X", NS), ca.SX.sym("U", NU)
    P, Pk = ca.SX.sym("p", NG), ca.SX.sym("pk", NK)
    ts, tl, last = ca.SX.sym("ts"), ca.SX.sym("tl"), ca.SX.sym("last")
    s, vp = X[0:12], X[12:18]
    g0, _ = Fn(ca.vertcat(s, vp, U, ca.DM.zeros(12)), P, Pk, ts, tl, last)
    end = -g0[0:12]                                   # F(s_k, v_k), scaled: the defect at z = 0
    g, c = Fn(ca.vertcat(s, vp, U, end), P, Pk, ts, tl, last)
    dyn, rows = ca.vertcat(end, U), g[12:] * ca.DM(row_scale)
    xu, args = ca.vertcat(X, U), [X, U, P, Pk, ts, tl, last]
    lam_f, lam_d, lam_r = ca.SX.sym("lf"), ca.SX.sym("ld", NS), ca.SX.sym("lr", rows.numel())
    lag = lam_f * c - ca.dot(lam_d, dyn) + ca.dot(lam_r, rows)   # dynamics rows X_{k+1} - dyn
    H, gL = ca.hessian(lag, xu)
    cse = {"cse": True}
    return [ca.Function("fat_stage", args, [dyn, rows, c], cse),
            ca.Function("fat_stage_jac", args, [ca.jacobian(ca.vertcat(-dyn, rows), xu)], cse),
            ca.Function("fat_stage_grad", args, [ca.gradient(c, xu)], cse),
            ca.Function("fat_stage_hess", [*args, lam_f, lam_d, lam_r], [gL, H], cse)]


class StageNLP:
    """The MPC's tracking NLP restated for FATROP, and the maps between the two orders."""

    def __init__(self, tr) -> None:
        self.tr, N = tr, tr.N
        self.N, self.nrow = N, tr.g_block - 12
        self.scale = np.ones(self.nrow)
        self.scale[0:9 * (tr.M - 1) + 1:9] = AIRSPEED_ROW_SCALE   # the airspeed² rows
        fns = stage_functions(tr, self.scale)
        libs, _ = compile_library(fns, tr.s.solver.jit_flags)
        S, Sj, Sg, Sh = [ca.external(f.name(), str(so)) for f, so in zip(fns, libs, strict=True)]
        self.nw, nb = (NS + NU) * N + NS, NS + self.nrow
        W, Pm = ca.MX.sym("x", self.nw), ca.MX.sym("p", tr.np)
        B = ca.reshape(W[0:(NS + NU) * N], NS + NU, N)
        Xs, Us = B[0:NS, :], B[NS:, :]
        t_s, t_l = tr.node_times()
        a = [Xs, Us, ca.repmat(Pm[0:NG], 1, N), ca.reshape(Pm[NG:], NK, N), ca.DM(t_s).T,
             ca.DM(t_l).T, ca.DM(np.r_[np.zeros(N - 1), 1.0]).T]
        dyn, rows, c = S.map(N, "serial")(*a)
        f = ca.sum2(c)
        g = ca.vec(ca.vertcat(ca.horzcat(Xs[:, 1:], W[(NS + NU) * N:]) - dyn, rows))
        gidx = np.array([(NS + NU) * k + np.arange(NS + NU) for k in range(N)])
        r_i = np.concatenate([nb * k + np.arange(NS) for k in range(N)])
        c_i = np.concatenate([(NS + NU) * (k + 1) + np.arange(NS) for k in range(N)])
        ident = ca.DM(ca.Sparsity.triplet(nb * N, self.nw, r_i.tolist(), c_i.tolist()), 1.0)
        J = scatter(Sj.map(N, "serial")(*a), gidx, nb, nb * N, self.nw, sym=False) + ident
        grad = ca.densify(scatter(Sg.map(N, "serial")(*a), gidx, None, self.nw, 1, sym=False))
        Lf, Lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nb * N)
        LG = ca.reshape(Lg, nb, N)
        gLb, Hb = Sh.map(N, "serial")(*a, ca.repmat(Lf, 1, N), LG[0:NS, :], LG[NS:, :])
        gL = scatter(gLb, gidx, None, self.nw, 1, sym=False) + ca.mtimes(ident.T, Lg)
        self.nlp = {"x": W, "p": Pm, "f": f, "g": g}
        # FATROP's CasADi interface takes no derivative options: handed over through its cache
        self.cache = {
            "nlp_grad_f": ca.Function("nlp_grad_f", [W, Pm], [grad], ["x", "p"], ["grad_f_x"]),
            "nlp_jac_g": ca.Function("nlp_jac_g", [W, Pm], [g, J], ["x", "p"],
                                     ["g", "jac_g_x"]),
            "nlp_hess_l": ca.Function(
                "nlp_hess_l", [W, Pm, Lf, Lg],
                [ca.densify(gL), scatter(Hb, gidx, NS + NU, self.nw, self.nw, sym=False)],
                ["x", "p", "lam_f", "lam_g"], ["grad_gamma_x", "hess_gamma_x_x"]),
            "nlp_grad": ca.Function("nlp_grad", [W, Pm, Lf, Lg],
                                    [f, g, Lf * grad + ca.mtimes(J.T, Lg), ca.DM.zeros(tr.np)],
                                    ["x", "p", "lam_f", "lam_g"],
                                    ["f", "g", "grad_gamma_x", "grad_gamma_p"])}

    def solver(self, name: str, options: dict) -> ca.Function:
        N = self.N
        return ca.nlpsol(name, "fatrop", self.nlp, {
            "cache": dict(self.cache), "structure_detection": "manual", "N": N,
            "nx": [NS] * (N + 1), "nu": [NU] * N + [0], "ng": [self.nrow] * N + [0],
            "fatrop": {"print_level": 0, **options}, "print_time": False,
            "record_time": True, "calc_lam_p": False})

    def to_stages(self, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The MPC's variables ``[z_k; v_k]`` (node-end states, controls) in stage order
        ``X_0, U_0, ..., X_N`` with ``X_k = [s_k; v_{k-1}]``; ``x0`` and ``u_prev`` from ``p``."""
        blk = w.reshape(self.N, 18)
        S = np.vstack([p[0:12] / X_SCALE, blk[:, :12]])                 # s_0 .. s_N
        Vp = np.vstack([p[12:18] / self.tr.u_scale, blk[:, 12:]])       # v_{-1} .. v_{N-1}
        stages = np.hstack([S[:-1], Vp[:-1], blk[:, 12:]])              # (N, NS + NU)
        return np.r_[stages.ravel(), S[-1], Vp[-1]]

    def from_stages(self, x: np.ndarray) -> np.ndarray:
        stages = x[:(NS + NU) * self.N].reshape(self.N, NS + NU)
        ends = np.vstack([stages[1:, :12], x[(NS + NU) * self.N:][None, :12]])   # s_1 .. s_N
        return np.hstack([ends, stages[:, NS:]]).ravel()

    def bounds(self, w_bounds, p: np.ndarray) -> tuple[np.ndarray, ...]:
        N, tr, b = self.N, self.tr, w_bounds
        lbw, ubw = b.lbw.reshape(N, 18), b.ubw.reshape(N, 18)
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        lbx[0:18] = ubx[0:18] = np.r_[p[0:12] / X_SCALE, p[12:18] / tr.u_scale]
        for k in range(N):
            u, z = slice(24 * k + 18, 24 * k + 24), slice(24 * (k + 1), 24 * (k + 1) + 12)
            lbx[u], ubx[u], lbx[z], ubx[z] = lbw[k, 12:], ubw[k, 12:], lbw[k, :12], ubw[k, :12]
        lg, ug = np.zeros((N, NS + self.nrow)), np.zeros((N, NS + self.nrow))
        lg[:, NS:] = b.lbg.reshape(N, tr.g_block)[:, 12:] * self.scale
        ug[:, NS:] = b.ubg.reshape(N, tr.g_block)[:, 12:] * self.scale
        return lbx, ubx, lg.ravel(), ug.ravel()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="ops-sine")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE", help="a scenario override (repeatable)")
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "fatrop_replay.json")
    a = ap.parse_args(argv)
    built, records, planner = record_warm_nlps(a.scenario, a.overrides)
    tr, sv = planner.tr, planner.s.solver
    track = [k for k, (_, nlp, _) in built.items() if nlp is tr.variants[0]["nlp"]]
    records = [r for r in records if r[0] in track]
    (_, nlp, opts), = (built[k] for k in track)
    stages = StageNLP(tr)
    fatrop = {"tolerance": sv.tol, "tol_acceptable": sv.acceptable_tol,
              "acceptable_iter": sv.acceptable_iter, "max_iter": sv.max_iter}
    solvers = {"IPOPT, the planner's options": ca.nlpsol("ipopt", "ipopt", nlp, opts),
               "IPOPT solved to tol (no acceptable-level stop)": ca.nlpsol(
                   "ipopt_tol", "ipopt", nlp, {**opts, "ipopt.acceptable_iter": 0}),
               "FATROP from the primal start, warm barrier": stages.solver(
                   "fatrop_warm", {**fatrop, "mu_init": sv.mu_init_warm}),
               "FATROP from the primal start, its defaults": stages.solver(
                   "fatrop_default", fatrop)}
    out = {label: {"ms": [], "its": [], "w": [], "f": [], "ok": 0} for label in solvers}
    for n, (_, w0, p, lx, lg, b) in enumerate(records[:2] + records * a.repeat):
        for label, S in solvers.items():
            if label.startswith("IPOPT"):
                args = dict(x0=w0, p=p, lbx=b.lbw, ubx=b.ubw, lbg=b.lbg, ubg=b.ubg,
                            lam_x0=lx, lam_g0=lg)
            else:
                lbx, ubx, lbg, ubg = stages.bounds(b, p)
                args = dict(x0=stages.to_stages(w0, p), p=p, lbx=lbx, ubx=ubx, lbg=lbg,
                            ubg=ubg)
            t0 = time.perf_counter()
            r = S(**args)
            ms = 1e3 * (time.perf_counter() - t0)
            if n < 2:          # untimed: the first calls' set-up
                continue
            st, o = S.stats(), out[label]
            w = np.asarray(r["x"]).ravel()
            if label.startswith("FATROP"):      # 0 converged, 2 an acceptable point
                ok = st["fatrop"]["return_flag"] in (0, 2)
                w = stages.from_stages(w)
            else:
                ok = st["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
            o["ms"].append(ms)
            o["its"].append(int(st["iter_count"]))
            o["w"].append(w)
            o["f"].append(float(tr.variants[0]["fg"](w, p)[0]))
            o["ok"] += bool(ok)
    ref = out["IPOPT solved to tol (no acceptable-level stop)"]
    results = {}
    for label, o in out.items():
        ms, its = np.array(o["ms"]), np.array(o["its"])
        dv = [float(np.max(np.abs(x.reshape(tr.N, 18)[:, 12:] - y.reshape(tr.N, 18)[:, 12:])))
              for x, y in zip(o["w"], ref["w"], strict=True)]
        df = np.array(o["f"]) - np.array(ref["f"])
        results[label] = {
            "solves": len(ms), "converged": o["ok"], "median_ms": float(np.median(ms)),
            "p95_ms": float(np.percentile(ms, 95)), "iterations_median": float(np.median(its)),
            "iterations_p95": float(np.percentile(its, 95)),
            "ms_per_iteration": float(ms.sum() / max(its.sum(), 1)),
            "controls_from_solved_to_tol_median": float(np.median(dv)),
            "controls_from_solved_to_tol_p95": float(np.percentile(dv, 95)),
            "objective_minus_solved_to_tol_median": float(np.median(df)),
            "objective_worse_by_1e-3": int(np.sum(df > 1e-3))}
        r = results[label]
        print(f"{label:48s} {r['converged']}/{r['solves']} converged: median {r['median_ms']:.1f}"
              f" ms, p95 {r['p95_ms']:.1f} ms, {r['iterations_median']:.0f} (p95 "
              f"{r['iterations_p95']:.0f}) iterations x {r['ms_per_iteration']:.2f} ms; controls "
              f"within {r['controls_from_solved_to_tol_median']:.1e} (median) of IPOPT's to tol, "
              f"objective worse in {r['objective_worse_by_1e-3']}")
    write_json_atomic(a.out, {"benchmark": "fatrop_replay", "boresight_version": __version__,
                              "casadi_version": ca.__version__, "scenario": a.scenario,
                              "overrides": a.overrides, "nlps": len(records),
                              "repeat": a.repeat, "variants": results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
