"""Sweep throughput: cases per minute on the local pool (1 and 2 workers) and on a Dask cluster
of 2 local workers (real ``dask scheduler`` / ``dask worker`` subprocesses on 127.0.0.1), and the
per-case overhead Dask adds. Writes JSON (default ``benchmarks/results/sweep.json``)::

    python benchmarks/sweep.py [--cases 12] [--duration 30] [--base paper-sine] [--out FILE]

Per executor: wall time of the whole sweep (pool start-up / client connection included),
throughput over the wall time and in steady state (first to last completion), the case compute
times recorded by the workers (median, p95) and the overhead per case,
``wall * workers / cases - mean case time`` (start-up, scheduling, transfer and recording).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from boresight._native import machine_info
from boresight.studies import LocalPool, expand_cases, read_result, run_sweep
from boresight.studies.dask_local import local_dask_cluster
from boresight.studies.runner import DaskExecutor
from boresight.studies.spec import Study


def bench_study(n_cases: int, duration_s: float, base: str = "paper-sine") -> Study:
    seeds = max(1, n_cases // 4)
    return Study(name="bench", base=base, grid={"camera.elevation_deg": [30, 60, 90, 120]},
                 seeds=list(range(seeds)), overrides=[f"duration_s={duration_s:g}"],
                 random_initial={"initial.heading_deg": {"low": -45, "high": 45}})


def measure(study: Study, executor, workers: int, label: str) -> dict:
    cases = expand_cases(study)
    stamps: list[float] = []
    with tempfile.TemporaryDirectory(prefix="boresight-bench-") as tmp:
        t0 = time.perf_counter()
        report = run_sweep(study, Path(tmp), executor=executor, cases=cases, figures=False,
                           progress=lambda ev, info: stamps.append(time.perf_counter())
                           if ev == "case" else None)
        wall = time.perf_counter() - t0
        times = np.array([read_result(Path(tmp), c.case_id)["wall_time_s"] for c in cases])
    assert report.counts["ok"] == len(cases), report.counts
    n = len(cases)
    steady = (n - 1) / (stamps[-1] - stamps[0]) * 60 if n > 1 and stamps[-1] > stamps[0] else None
    return {
        "executor": label, "workers": workers, "cases": n, "wall_s": wall,
        "cases_per_min_wall": n / wall * 60, "cases_per_min_steady": steady,
        "case_time_s": {"median": float(np.median(times)),
                        "p95": float(np.percentile(times, 95)),
                        "mean": float(times.mean())},
        "overhead_per_case_s": wall * workers / n - float(times.mean()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=12)
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per case")
    ap.add_argument("--base", default="paper-sine", help="base scenario of every case")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "sweep.json")
    args = ap.parse_args()
    study = bench_study(args.cases, args.duration, args.base)
    runs = [measure(study, LocalPool(1), 1, "local pool"),
            measure(study, LocalPool(2), 2, "local pool")]
    with local_dask_cluster(n_workers=2) as address:
        runs.append(measure(study, DaskExecutor(address), 2, "dask (2 local workers)"))
    local1, local2, dask = runs
    result = {
        "benchmark": "sweep",
        "machine": machine_info(),
        "study": {"base": study.base, "cases": local1["cases"], "duration_s": args.duration},
        "runs": runs,
        "speedup_1_to_2_workers": local1["wall_s"] / local2["wall_s"],
        "speedup_1_to_2_workers_steady": (local2["cases_per_min_steady"]
                                          / local1["cases_per_min_steady"]),
        "dask_overhead_per_case_s": dask["overhead_per_case_s"] - local2["overhead_per_case_s"],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    for r in runs:
        print(f"{r['executor']:>24} x{r['workers']}: {r['cases_per_min_wall']:6.1f} cases/min "
              f"(steady {r['cases_per_min_steady']:6.1f}), case median "
              f"{r['case_time_s']['median']:.2f} s, p95 {r['case_time_s']['p95']:.2f} s, "
              f"overhead {r['overhead_per_case_s']:+.3f} s/case")
    print(f"speedup 1->2 workers {result['speedup_1_to_2_workers']:.2f}x (steady "
          f"{result['speedup_1_to_2_workers_steady']:.2f}x); Dask adds "
          f"{result['dask_overhead_per_case_s']:+.3f} s/case; written {args.out}")


if __name__ == "__main__":
    main()
