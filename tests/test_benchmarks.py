"""The benchmark scripts that reach into the planner still run against it (a wrapper that
falls out of step with the planner's calls makes every solve raise inside the planner, which
then flies its fallback, and the benchmark measures nothing)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", BENCH / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_solver_replay_records_and_replays_the_planners_warm_nlps(tmp_path):
    out = tmp_path / "replay.json"
    assert _load("solver_replay").main(["--set", "duration_s=6", "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    variants = res["variants"]
    own = variants["planner options (exact Hessian, MUMPS unscaled)"]
    assert own["nlps"] >= 4 and own["converged"] == own["nlps"]
    assert own["iterations_mean"] >= 1.0 and own["median_ms"] > 0.0
    # every variant solved the same recorded problems
    assert {v["nlps"] for v in variants.values()} == {own["nlps"]}
