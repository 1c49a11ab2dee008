"""Planner robustness to the start state: closed-loop runs of scenarios from four start states
(the scenario's own and three perturbations), with optional setting overrides. Writes one JSON
(default benchmarks/results/planner_starts.json) and prints one line per scenario.

    python benchmarks/planner_starts.py [--scenarios a,b] [--set key=value ...] [-j 2]
        [--random-starts N] [--out FILE]

``--random-starts N`` adds N seeded random start states per scenario (north -250..50 m, east
-150..150 m, any heading; the same N states for every scenario and every run): one closed
loop is chaotic enough that a change below ~0.01 in view needs more starts to be told apart.

Solves are capped by iterations, so the in-view figures do not depend on the machine's load
and runs may go in parallel (``-j``); the replan times do depend on it -- take them from
``benchmarks/planner.py`` on an idle machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from boresight import __version__  # noqa: E402
from boresight.io import write_json_atomic  # noqa: E402

#: the start perturbations: the scenario's own start, 30 m closer laterally, 50 m closer and
#: 30 m further out, and a 30-degree heading error
STARTS = {
    "scenario": [],
    "east-30": ["initial.east_m=-30"],
    "north-100-east-90": ["initial.north_m=-100", "initial.east_m=-90"],
    "heading-30": ["initial.heading_deg=30"],
}
DEFAULT = ["paper-straight", "paper-sine"]


def random_starts(n: int) -> dict[str, list[str]]:
    """``n`` seeded random start states (their overrides), named ``random-0`` ..."""
    import numpy as np

    out = {}
    for k in range(n):
        rng = np.random.default_rng(1000 + k)
        out[f"random-{k}"] = [f"initial.north_m={rng.uniform(-250, 50):.1f}",
                              f"initial.east_m={rng.uniform(-150, 150):.1f}",
                              f"initial.heading_deg={rng.uniform(-180, 180):.1f}"]
    return out


def one(args: tuple[str, str, list[str], dict[str, list[str]]]) -> dict:
    from boresight.pipeline import run_scenario

    name, start, overrides, starts = args
    res = run_scenario(name, ["estimator.kind=truth", *overrides, *starts[start]])
    m, replans = res.metrics, res.run.replans
    # a solve the wall-clock deadline stopped flies differently from an idle machine's: count
    # them, so a figure measured on a loaded machine can be told apart
    hits = int(sum(r.get("info_deadline_hit", 0.0) > 0 for r in replans))
    return {"scenario": name, "start": start, "fraction_in_view": m["fraction_in_view"],
            "failures": m["replan"]["failures"], "deadline_hits": hits,
            "median_ms": m["replan"]["median_ms"], "p95_ms": m["replan"]["p95_ms"],
            "largest_excess": {k: v for k, v in m["envelope_violations"].items() if v > 0},
            "tracking": m.get("tracking")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default=",".join(DEFAULT))
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="scenario override key=value (repeatable)")
    ap.add_argument("-j", "--workers", type=int, default=2)
    ap.add_argument("--random-starts", type=int, default=0, metavar="N",
                    help="add N seeded random start states per scenario")
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "planner_starts.json")
    a = ap.parse_args(argv)
    starts = {**STARTS, **random_starts(a.random_starts)}
    cases = [(s, st, a.overrides, starts) for s in a.scenarios.split(",") for st in starts]
    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as pool:
        results = list(pool.map(one, cases))
    summary = {}
    for s in a.scenarios.split(","):
        rs = [r for r in results if r["scenario"] == s]
        iv = [r["fraction_in_view"] for r in rs]
        summary[s] = {"mean": statistics.mean(iv), "min": min(iv), "max": max(iv),
                      "failures": sum(r["failures"] for r in rs),
                      "deadline_hits": sum(r["deadline_hits"] for r in rs)}
        print(f"{s:22s} {' '.join(a.overrides) or '(defaults)'}: in view mean "
              f"{summary[s]['mean']:.3f} [{', '.join(f'{v:.3f}' for v in iv)}] failures "
              f"{summary[s]['failures']} deadline hits {summary[s]['deadline_hits']}")
    write_json_atomic(a.out, {"benchmark": "planner_starts", "boresight_version": __version__,
                              "overrides": a.overrides, "starts": starts, "summary": summary,
                              "results": results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
