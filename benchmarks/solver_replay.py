"""Solver options on recorded NLPs: run a scenario once with the MPC, record every warm-started
NLP it solved (start point, multipliers, parameters), then solve the same NLPs again with IPOPT
option variants and compare time, iterations and objective. Single thread; writes one JSON
(default benchmarks/results/solver_replay.json).

    python benchmarks/solver_replay.py [--scenario paper-sine] [--set KEY=VALUE] [--only TEXT]
                                       [--out FILE]

Each recorded NLP is solved again on the NLP variant (tracking or recapture) that solved it,
by every option variant in turn (so a drift of the machine's speed slows all alike), after two
untimed rounds. Option variants: the planner's own options;
IPOPT's limited-memory (L-BFGS) Hessian; SPRAL instead of MUMPS; MUMPS orderings and scaling;
the adaptive barrier update; no check of each step; a slower decrease of the Hessian's
regularisation from one iteration to the next (IPOPT's ``perturb_dec_fact``); the convexified
Hessian (``planner.mpc.hessian: convexified``, the same NLP built with it). Every variant
solves the identical problems from the identical starts; each reports how far its solutions
(scaled variables) are from the planner's options'.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

import boresight.planning.mpc.planner as mpc_planner  # noqa: E402
import boresight.planning.mpc.solver as mpc_solver  # noqa: E402
from boresight import __version__  # noqa: E402
from boresight.config import load_scenario  # noqa: E402
from boresight.io import write_json_atomic  # noqa: E402
from boresight.planning.mpc.recovery import Bounds  # noqa: E402
from boresight.planning.mpc.transcription import Transcription  # noqa: E402
from boresight.sim.build import build_setup  # noqa: E402
from boresight.sim.closed_loop import simulate  # noqa: E402

VARIANTS = {
    "planner options (exact Hessian, MUMPS unscaled)": {},
    "MUMPS with its default scaling": {"ipopt.mumps_permuting_scaling": 7,
                                       "ipopt.mumps_scaling": 77},
    "limited-memory Hessian": {"ipopt.hessian_approximation": "limited-memory"},
    "SPRAL linear solver": {"ipopt.linear_solver": "spral"},
    "MUMPS AMD ordering": {"ipopt.mumps_pivot_order": 0},
    "MUMPS QAMD ordering": {"ipopt.mumps_pivot_order": 6},
    "adaptive barrier update": {"ipopt.mu_strategy": "adaptive"},
    "no check of each step (fast_step_computation)": {"ipopt.fast_step_computation": "yes"},
    "Hessian regularisation decrease 0.6 (perturb_dec_fact)": {"ipopt.perturb_dec_fact": 0.6},
    "Hessian regularisation decrease 0.8 (perturb_dec_fact)": {"ipopt.perturb_dec_fact": 0.8},
    "convexified Hessian (planner.mpc.hessian: convexified)": {"hess_lag": "convexified"},
}


def convexified_hessians(planner: Any, built: dict[int, tuple]) -> dict[int, Any]:
    """For each recorded solver, the convexified Hessian of its NLP variant: the same NLP
    built with ``hessian: convexified`` (its objective, constraints and derivatives are the
    recorded one's; only ``hess_lag`` differs)."""
    tr = planner.tr
    twin = Transcription(tr.params, tr.env, dataclasses.replace(
        tr.s, solver=dataclasses.replace(tr.s.solver, hessian="convexified")))
    index = {id(v["nlp"]): i for i, v in enumerate(tr.variants)}
    return {key: twin.variants[index[id(nlp)]]["hess_l"] for key, (_, nlp, _) in built.items()}


def record_warm_nlps(scenario: str, overrides: list[str]) -> tuple[dict[int, tuple], list, Any]:
    """Fly ``scenario`` once on the true target with the exact Hessian (the reference every
    variant is measured against; ``overrides`` may change it) and record every warm-started NLP
    the MPC solved: ``built`` maps each warm solver (by object id) to ``(solver, nlp, options)`` -- the
    planner has one NLP variant for tracking and one for recapture, and their solvers share
    names -- and each record is ``(solver id, w0, p, lam_x, lam_g, bounds)``; and the planner
    that flew. The options' iteration watch is reset to no deadline (the run's last one has
    passed)."""
    built: dict[int, tuple] = {}
    nlpsol = ca.nlpsol

    def capture(name, plugin, nlp, opts):
        solver = nlpsol(name, plugin, nlp, opts)
        if name == "mpc_warm":
            built[id(solver)] = (solver, nlp, dict(opts))
        return solver

    records = []
    solve = mpc_solver.solve

    def record(solver, tr, w0, p, lam_x=None, lam_g=None, bounds=None, *args, **kwargs):
        if id(solver) in built:
            b = bounds if bounds is not None else Bounds(tr.lbw, tr.ubw, tr.lbg, tr.ubg)
            records.append((id(solver), w0.copy(), p.copy(), lam_x.copy(), lam_g.copy(), b))
        return solve(solver, tr, w0, p, lam_x, lam_g, bounds, *args, **kwargs)

    mpc_solver.ca.nlpsol, mpc_planner.solve = capture, record
    try:
        setup = build_setup(load_scenario(
            scenario, ["estimator.kind=truth", "planner.mpc.hessian=exact", *overrides]))
        simulate(setup)
    finally:
        mpc_solver.ca.nlpsol, mpc_planner.solve = nlpsol, solve
    for _, _, opts in built.values():
        opts["iteration_callback"].reset(math.inf)
    return built, records, setup.planner


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-sine")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE", help="a scenario override (repeatable)")
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "solver_replay.json")
    ap.add_argument("--only", action="append", default=[], metavar="TEXT",
                    help="replay only the variants whose label contains TEXT (repeatable; "
                    "the planner's own options are always replayed)")
    a = ap.parse_args(argv)
    variants = {label: extra for n, (label, extra) in enumerate(VARIANTS.items())
                if n == 0 or not a.only or any(t in label for t in a.only)}

    built, records, planner = record_warm_nlps(a.scenario, a.overrides)
    nlpsol = ca.nlpsol
    convex = convexified_hessians(planner, built)

    def options(key: int, opts: dict, extra: dict) -> dict:
        if extra.get("hess_lag") == "convexified":
            extra = {**extra, "hess_lag": convex[key]}
        return {**opts, **extra}

    # every variant's solvers, then the records round-robin over the variants, so that a
    # machine whose speed drifts during the replay slows every variant alike
    solvers = {label: {key: nlpsol(f"replay{j}_{i}", "ipopt", nlp, options(key, opts, extra))
                       for i, (key, (_, nlp, opts)) in enumerate(built.items())}
               for j, (label, extra) in enumerate(variants.items())}
    out = {label: {"ms": [], "its": [], "f": [], "x": [], "ok": 0, "hess_ms": []}
           for label in variants}
    for n, (key, w0, p, lx, lg, b) in enumerate(records[:2] + records):
        for label in variants:
            solver = solvers[label][key]
            t0 = time.perf_counter()
            r = solver(x0=w0, p=p, lbx=b.lbw, ubx=b.ubw, lbg=b.lbg, ubg=b.ubg,
                       lam_x0=lx, lam_g0=lg)
            ms = 1e3 * (time.perf_counter() - t0)
            if n < 2:                   # untimed: the first calls' set-up
                continue
            st, o = solver.stats(), out[label]
            o["ms"].append(ms)
            o["its"].append(st["iter_count"])
            o["hess_ms"].append(1e3 * float(st.get("t_wall_nlp_hess_l", 0.0)))
            o["f"].append(float(r["f"]))
            o["x"].append(np.asarray(r["x"]).ravel())
            o["ok"] += st["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    ref = out[next(iter(variants))]["x"]    # the planner's own options
    results: dict[str, dict] = {}
    for label, o in out.items():
        ms_a, its_a = np.array(o["ms"]), np.array(o["its"])
        dx = max(float(np.max(np.abs(x - x0))) for x, x0 in zip(o["x"], ref, strict=True))
        results[label] = {"nlps": len(ms_a), "converged": o["ok"],
                          "median_ms": float(np.median(ms_a)),
                          "p95_ms": float(np.percentile(ms_a, 95)),
                          "iterations_mean": float(its_a.mean()),
                          "iterations_p95": float(np.percentile(its_a, 95)),
                          "hessian_ms_per_iteration": float(np.sum(o["hess_ms"])
                                                            / max(its_a.sum(), 1)),
                          "ms_per_iteration": float(ms_a.sum() / max(its_a.sum(), 1)),
                          "objective_mean": float(np.mean(o["f"])),
                          "max_solution_difference": dx}
        r = results[label]
        print(f"{label:40s} {r['nlps']} NLPs, {r['converged']} converged: median "
              f"{r['median_ms']:.1f} ms, p95 {r['p95_ms']:.1f} ms, {r['iterations_mean']:.1f} "
              f"iterations x {r['ms_per_iteration']:.2f} ms, objective {r['objective_mean']:.3f}, "
              f"solutions within {dx:.1e} of the planner's")
    write_json_atomic(a.out, {"benchmark": "solver_replay", "boresight_version": __version__,
                              "scenario": a.scenario, "overrides": a.overrides,
                              "variants": results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
