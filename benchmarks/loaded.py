"""Real time on a busy computer: the same closed-loop runs idle and beside a CPU-bound process.

Each scenario is flown twice in a child process pinned to one core: alone, then with a busy loop
(another Python process spinning) pinned to the same core, so the planner gets about half of it.
The MPC's iteration caps decide what is flown and the replan deadline (a fraction of the replan
period) is only a safety net, so the two runs should fly the same replans -- the same iteration
counts, the same in-view fraction -- with every replan slower. Writes one JSON file (default
benchmarks/results/loaded.json) and prints one line per run.

    python benchmarks/loaded.py [--scenarios a,b] [--set key=value ...] [--core N] [--out FILE]

Per run: fraction_in_view, replan median/p95/max wall ms, the replans whose solve the deadline
stopped, the replans flown by the fallback guidance, and the iteration counts; per scenario
whether idle and loaded agree (in view to 3 decimals, every iteration count).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

DEFAULT = ["paper-sine", "ops-sine"]


def _busy(core: int) -> None:
    os.sched_setaffinity(0, {core})
    while True:
        pass


def _fly(args: tuple[str, list[str], int]) -> dict:
    name, overrides, core = args
    os.sched_setaffinity(0, {core})
    import numpy as np

    from boresight.pipeline import run_scenario

    res = run_scenario(name, overrides)
    run, m = res.run, res.metrics
    ms = np.array([r["time_ms"] for r in run.replans])
    return {
        "scenario": name, "fraction_in_view": m["fraction_in_view"],
        "median_ms": float(np.median(ms)), "p95_ms": float(np.percentile(ms, 95)),
        "max_ms": float(ms.max()), "max_after_first_ms": float(ms[1:].max()),
        "deadline_hits": int(sum(r.get("info_deadline_hit", 0.0) > 0 for r in run.replans)),
        "baseline_fallbacks": int(sum(str(r["status"]).startswith("fallback")
                                      for r in run.replans)),
        "not_solve_flown": m["replan"]["failures"],
        "iterations": [int(r["iterations"]) for r in run.replans],
        "wall_s": run.wall_time_s,
    }


def fly(name: str, overrides: list[str], core: int, loaded: bool) -> dict:
    ctx = mp.get_context("spawn")
    busy = None
    if loaded:
        busy = ctx.Process(target=_busy, args=(core,), daemon=True)
        busy.start()
    try:
        with ctx.Pool(1) as pool:
            out = pool.apply(_fly, ((name, overrides, core),))
    finally:
        if busy is not None:
            busy.terminate()
            busy.join()
    out["loaded"] = loaded
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default=",".join(DEFAULT))
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="scenario override key=value (repeatable)")
    ap.add_argument("--core", type=int, default=0, help="the core both processes share")
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "loaded.json")
    a = ap.parse_args(argv)
    from boresight import __version__
    from boresight._native import machine_info
    from boresight.io import write_json_atomic

    runs, summary = [], {}
    for name in a.scenarios.split(","):
        pair = [fly(name, a.overrides, a.core, loaded) for loaded in (False, True)]
        for r in pair:
            print(f"{name:16s} {'loaded' if r['loaded'] else 'idle  '} in view "
                  f"{r['fraction_in_view']:.3f}  replan median {r['median_ms']:6.1f} p95 "
                  f"{r['p95_ms']:6.1f} max {r['max_after_first_ms']:6.1f} ms (after the first)"
                  f"  deadline hits {r['deadline_hits']}  baseline {r['baseline_fallbacks']}",
                  flush=True)
        idle, busy = pair
        summary[name] = {
            "same_in_view_3dp": round(idle["fraction_in_view"], 3)
            == round(busy["fraction_in_view"], 3),
            "same_iterations": idle["iterations"] == busy["iterations"],
            "slowdown_median": busy["median_ms"] / max(idle["median_ms"], 1e-9),
            "deadline_hits_loaded": busy["deadline_hits"],
            "baseline_fallbacks_loaded": busy["baseline_fallbacks"]}
        print(f"{name:16s} same in view: {summary[name]['same_in_view_3dp']}, same iterations: "
              f"{summary[name]['same_iterations']}, "
              f"slowdown x{summary[name]['slowdown_median']:.1f}")
        runs += pair
    write_json_atomic(a.out, {
        "benchmark": "loaded", "boresight_version": __version__,
        "machine": machine_info(),
        "core": a.core, "overrides": a.overrides, "summary": summary, "runs": runs})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
