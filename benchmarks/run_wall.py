"""Wall time of one run and where it goes: plant, sensing, filter, planner, the rest of the
loop, and writing the run folder; and where the planner's IPOPT solves spent theirs (function
evaluations, the iteration watch, linear algebra and the rest). Writes one JSON (default
benchmarks/results/run_wall.json).

    python benchmarks/run_wall.py [--scenarios paper-sine,paper-straight] [--repeat 3]
                                  [--figures] [--set KEY=VALUE] [--out FILE]

Single thread. Each component is timed by wrapping the object that does it (the planner's
``plan``, the tracker's ``step``, the sensor's ``frame``, the plant's ``step``) with a
``perf_counter`` around the call; ``loop`` is the simulation's wall time minus those. The
solver is compiled (and cached) before the first timed run. Median and p95 over the repeats.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402


class _Timed:
    """Wraps ``obj.method`` and sums the time spent in it."""

    def __init__(self, obj: object, method: str) -> None:
        self.total = 0.0
        inner = getattr(obj, method)

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.total += time.perf_counter() - t0

        object.__setattr__(obj, method, timed)   # frozen dataclasses too


def one(name: str, figures: bool, overrides: list[str] | None = None) -> dict:
    from boresight.config import load_scenario
    from boresight.io import write_run
    from boresight.metrics import compute_metrics
    from boresight.plots import run_figures
    from boresight.sim.build import build_setup
    from boresight.sim.closed_loop import simulate

    sc = load_scenario(name, overrides or [])
    t0 = time.perf_counter()
    setup = build_setup(sc)
    build_s = time.perf_counter() - t0
    parts = {"planner": _Timed(setup.planner, "plan"), "plant": _Timed(setup.plant, "step")}
    if setup.tracker is not None:
        parts["filter"] = _Timed(setup.tracker, "step")
    if setup.sensor is not None:
        parts["sensing"] = _Timed(setup.sensor, "frame")
    t0 = time.perf_counter()
    run = simulate(setup)
    sim_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    metrics = compute_metrics(run)
    with tempfile.TemporaryDirectory() as tmp:
        write_run(Path(tmp) / "run", run, metrics, sc.to_yaml(),
                  run_figures if figures else None)
    write_s = time.perf_counter() - t0
    out = {k: v.total for k, v in parts.items()}
    out["loop"] = sim_s - sum(out.values())
    ipopt = {k[len("info_"):-len("_ms")]: 1e-3 * float(np.nansum([r.get(k, 0.0)
                                                                 for r in run.replans]))
             for k in ("info_ipopt_total_ms", "info_ipopt_eval_ms", "info_ipopt_watch_ms",
                       "info_ipopt_linalg_other_ms")}
    return {"scenario": name, "fraction_in_view": metrics["fraction_in_view"],
            "build_s": build_s, "simulate_s": sim_s, "write_s": write_s, "parts_s": out,
            "planner_ipopt_s": ipopt}


def reference_workload(repeat: int = 5) -> dict[str, float]:
    """The machine's speed now, on a fixed workload like a run's two halves (median of
    ``repeat``): ``python_s``, a pure-Python loop; ``ipopt_s``, IPOPT with MUMPS solving a
    100-variable chained Rosenbrock from a fixed start (exact Hessian, CasADi's own
    derivatives); ``memory_s``, summing a 64-MB array (memory bandwidth, past the caches).
    If a run's wall time drifts while these do not, the drift is not the processor's speed
    at large."""
    import casadi as ca

    x = ca.SX.sym("x", 100)
    f = ca.sum1(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1.0 - x[:-1]) ** 2)
    solver = ca.nlpsol("reference", "ipopt", {"x": x, "f": f},
                       {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"})
    x0 = np.tile([-1.2, 1.0], 50)
    big = np.ones(8 << 20)

    def timed(work) -> float:
        ts = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            work()
            ts.append(time.perf_counter() - t0)
        return float(np.median(ts))

    return {"python_s": timed(lambda: sum(i * i for i in range(300_000))),
            "ipopt_s": timed(lambda: solver(x0=x0)),
            "memory_s": timed(lambda: big.sum())}


def main(argv: list[str] | None = None) -> int:
    from boresight import __version__
    from boresight._native import machine_info
    from boresight.io import write_json_atomic

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default="paper-sine,paper-straight")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--figures", action="store_true", help="also time the PNG figures")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE", help="a scenario override for every run (repeatable)")
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "run_wall.json")
    a = ap.parse_args(argv)
    reference = {"before": reference_workload()}
    summary, rows = {}, []
    for name in a.scenarios.split(","):
        one(name, a.figures, a.overrides)          # compile and warm the caches
        rs = [one(name, a.figures, a.overrides) for _ in range(a.repeat)]
        rows += rs
        sim = np.array([r["simulate_s"] for r in rs])
        parts = {k: float(np.median([r["parts_s"][k] for r in rs])) for k in rs[0]["parts_s"]}
        summary[name] = {"simulate_s_median": float(np.median(sim)),
                         "simulate_s_p95": float(np.percentile(sim, 95)),
                         "write_s_median": float(np.median([r["write_s"] for r in rs])),
                         "parts_s_median": parts,
                         "planner_ipopt_s_median": {
                             k: float(np.median([r["planner_ipopt_s"][k] for r in rs]))
                             for k in rs[0]["planner_ipopt_s"]},
                         "fraction_in_view": rs[0]["fraction_in_view"]}
        s = summary[name]
        print(f"{name:16s} simulate median {s['simulate_s_median']:.2f} s (p95 "
              f"{s['simulate_s_p95']:.2f}), write {s['write_s_median']:.2f} s; "
              + ", ".join(f"{k} {v:.2f}" for k, v in parts.items()) + "; IPOPT "
              + ", ".join(f"{k} {v:.2f}" for k, v in s["planner_ipopt_s_median"].items()),
              flush=True)
    reference["after"] = reference_workload()
    print("reference workload (the machine's speed) before / after: " + ", ".join(
        f"{k} {1e3 * reference['before'][k]:.1f} / {1e3 * reference['after'][k]:.1f} ms"
        for k in reference["before"]))
    write_json_atomic(a.out, {"benchmark": "run_wall", "boresight_version": __version__,
                              "machine": {**machine_info(),
                                          "load_1min": os.getloadavg()[0]},
                              "single_thread": True, "overrides": a.overrides,
                              "reference_workload_s": reference, "summary": summary,
                              "runs": rows})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
