"""Planner benchmark: closed-loop runs of the built-in paper scenarios with the MPC and with the
baseline guidance, single thread. Writes one JSON file (default benchmarks/results/planner.json).

    python benchmarks/planner.py [--estimator truth|ukf|ekf|imm|scenario] [--scenarios a,b]
                                 [--planners mpc,baseline] [--set key=value ...] [--seeds N]
                                 [--out FILE]

``--estimator scenario`` keeps each scenario's own estimator (the operational scenarios fly on
a filter's estimate).

Per scenario and planner: fraction_in_view, replan median/p95/max ms, failures (fallbacks) and
what flew instead (a candidate, the previous plan, the baseline),
the largest envelope excess per limit, mean iterations, and any solver timing the planner
reports (IPOPT's function-evaluation / linear-algebra split when available). With ``--seeds N``
every case is flown with ``seed=0..N-1`` (the sensor's noise, the filter's cue, a seeded target)
and the JSON adds each scenario's means over the seeds.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from boresight import __version__  # noqa: E402
from boresight._native import machine_info  # noqa: E402
from boresight.io import write_json_atomic  # noqa: E402
from boresight.pipeline import run_scenario  # noqa: E402

DEFAULT = ["paper-straight", "paper-horizon-30", "paper-horizon-40", "paper-sine",
           "paper-straight-m1", "paper-horizon-30-m1", "paper-horizon-40-m1", "paper-sine-m1",
           "side-mpc"]


def one(name: str, planner: str, estimator: str, extra: list[str] | None = None) -> dict:
    sets = [f"planner.kind={planner}", *(extra or [])]
    if estimator != "scenario":
        sets.append(f"estimator.kind={estimator}")
    res = run_scenario(name, sets)
    run, m, build_s = res.run, res.metrics, res.build_s
    info_keys = sorted({k for r in run.replans for k in r if k.startswith("info_")})
    info = {}
    for k in info_keys:
        vals = np.array([r.get(k, np.nan) for r in run.replans], dtype=float)
        if np.isfinite(vals).any():
            info[k[5:]] = float(np.nanmedian(vals))
    excess = {k: v for k, v in m["envelope_violations"].items() if v > 0}
    return {
        "scenario": name, "planner": planner, "estimator": estimator,
        "fraction_in_view": m["fraction_in_view"],
        "median_ms": m["replan"]["median_ms"], "p95_ms": m["replan"]["p95_ms"],
        "max_ms": m["replan"]["max_ms"], "failures": m["replan"]["failures"],
        "flown_instead": m["replan"]["flown_instead"],
        "iterations_mean": float(np.mean([r["iterations"] for r in run.replans])),
        "later_max_ms": float(max((r["time_ms"] for r in run.replans[1:]), default=0.0)),
        "deadline_hits": int(sum(r.get("info_deadline_hit", 0.0) > 0 for r in run.replans)),
        "largest_excess": excess, "build_s": build_s, "wall_s": run.wall_time_s,
        "solver_info_median": info,
    }


def seed_means(rows: list[dict]) -> list[dict]:
    """Per scenario and planner: the means over the seeds of in view and replan times."""
    out = []
    for key in dict.fromkeys((r["scenario"], r["planner"]) for r in rows):
        rs = [r for r in rows if (r["scenario"], r["planner"]) == key]
        out.append({"scenario": key[0], "planner": key[1], "seeds": len(rs),
                    **{f"{k}_mean": float(np.mean([r[k] for r in rs]))
                       for k in ("fraction_in_view", "median_ms", "p95_ms", "later_max_ms")},
                    "fraction_in_view_min": float(min(r["fraction_in_view"] for r in rs)),
                    "failures": int(sum(r["failures"] for r in rs)),
                    "baseline_flown": int(sum(r["flown_instead"]["baseline"] for r in rs))})
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default=",".join(DEFAULT))
    ap.add_argument("--estimator", default="truth", choices=["truth", "ukf", "ekf", "imm",
                                                                  "scenario"])
    ap.add_argument("--planners", default="mpc,baseline")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scenario override for every run (repeatable)")
    ap.add_argument("--seeds", type=int, default=0, help="fly seeds 0..N-1 (default: the "
                    "scenario's own seed)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/planner.json"))
    a = ap.parse_args()
    rows = []
    seeds = list(range(a.seeds)) if a.seeds > 0 else [None]
    for name in a.scenarios.split(","):
        for planner, seed in ((p, k) for p in a.planners.split(",") for k in seeds):
            extra = a.set if seed is None else [*a.set, f"seed={seed}"]
            r = one(name, planner, a.estimator, extra)
            if seed is not None:
                r["seed"] = seed
            rows.append(r)
            tag = "" if seed is None else f"seed {seed} "
            print(f"{name:22s} {planner:8s} {tag}in view {r['fraction_in_view']:.3f}  median "
                  f"{r['median_ms']:6.1f} ms  p95 {r['p95_ms']:6.1f} ms  max {r['max_ms']:6.1f}"
                  f"  later max {r['later_max_ms']:6.1f}  failures {r['failures']:3d}"
                  f" (baseline {r['flown_instead']['baseline']})"
                  f"  deadline {r['deadline_hits']}  excess {r['largest_excess']}", flush=True)
    write_json_atomic(a.out, {
        "benchmark": "planner", "boresight_version": __version__,
        "machine": machine_info(),
        "single_thread": True, "estimator": a.estimator, "overrides": a.set, "results": rows,
        **({"means": seed_means(rows)} if a.seeds > 0 else {})})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
