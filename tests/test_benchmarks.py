"""The benchmark scripts that reach into the planner still run against it (a wrapper that
falls out of step with the planner's calls makes every solve raise inside the planner, which
then flies its fallback, and the benchmark measures nothing)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from boresight._native import isa_flags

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
    # every variant solved the same recorded problems; a MUMPS ordering finds the same optima
    assert {v["nlps"] for v in variants.values()} == {own["nlps"]}
    assert own["max_solution_difference"] == 0.0
    assert variants["MUMPS AMD ordering"]["max_solution_difference"] < 1e-6


def test_fatrop_replay_restates_the_nlp_so_fatrop_finds_ipopts_solutions(tmp_path):
    """The stage-wise restatement is the same problem: from the same primal starts FATROP ends
    where IPOPT solved to tolerance ends (the planner's own IPOPT stops earlier, at the
    acceptable level, so it is further away)."""
    import casadi as ca

    if not ca.has_nlpsol("fatrop"):
        pytest.skip(f"CasADi {ca.__version__} was built without FATROP")
    out = tmp_path / "fatrop.json"
    assert _load("fatrop_replay").main(["--scenario", "ops-sine", "--set", "duration_s=6",
                                        "--repeat", "1", "--out", str(out)]) == 0
    v = json.loads(out.read_text())["variants"]
    tol = v["IPOPT solved to tol (no acceptable-level stop)"]
    warm = v["FATROP from the primal start, warm barrier"]
    assert tol["solves"] >= 4 and {x["solves"] for x in v.values()} == {tol["solves"]}
    assert tol["controls_from_solved_to_tol_median"] == 0.0
    assert warm["converged"] >= warm["solves"] - 1
    assert warm["controls_from_solved_to_tol_median"] < 1e-2
    assert abs(warm["objective_minus_solved_to_tol_median"]) < 1e-3
    assert tol["iterations_median"] >= v["IPOPT, the planner's options"]["iterations_median"]


def test_run_wall_splits_a_run_into_its_parts(tmp_path):
    out = tmp_path / "wall.json"
    assert _load("run_wall").main(["--scenarios", "paper-sine", "--repeat", "1",
                                   "--set", "duration_s=4", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    s = doc["summary"]["paper-sine"]
    assert doc["machine"]["isa_flags"] == isa_flags() and doc["machine"]["compiler"]
    parts = s["parts_s_median"]
    assert set(parts) == {"planner", "plant", "filter", "sensing", "loop"}
    assert all(v >= 0.0 for v in parts.values()) and parts["planner"] > 0.0
    assert sum(parts.values()) == pytest.approx(s["simulate_s_median"], rel=1e-9)
    assert s["planner_ipopt_s_median"]["ipopt_total"] > 0.0
    assert 0.0 <= s["fraction_in_view"] <= 1.0
    ref = doc["reference_workload_s"]              # the machine's speed before and after
    assert set(ref) == {"before", "after"}
    assert all(set(r) == {"python_s", "ipopt_s", "memory_s"} and min(r.values()) > 0.0
               for r in ref.values())


def test_offline_optimum_solves_a_short_run_and_checks_it_on_the_grid(tmp_path):
    out = tmp_path / "offline.json"
    assert _load("offline_optimum").main(["--scenarios", "paper-straight", "--duration", "6",
                                          "--tail", "2", "--set", "duration_s=6",
                                          "--out", str(out)]) == 0
    r = json.loads(out.read_text())["results"][0]
    assert r["nodes"] == 16 and r["duration_s"] == 6.0
    assert set(r["starts"]) == {"online flight", "rollout +0 deg", "rollout +35 deg",
                                "rollout -35 deg"}
    assert 0.0 <= r["offline_fraction_in_view"] <= 1.0
    assert r["offline_fraction_in_view"] == max(v["fraction_in_view"]
                                                for v in r["starts"].values())


def test_offline_optimum_in_a_steady_wind_plans_air_relative_and_lists_its_losses(tmp_path):
    from boresight.config import load_scenario
    from boresight.frames import R_bv
    from boresight.sim.build import build_setup
    from boresight.sim.closed_loop import simulate

    mod, wind = _load("offline_optimum"), "wind={speed_mps: 8, from_deg: 0, turbulence: none}"
    out = tmp_path / "offline.json"
    assert mod.main(["--scenarios", "paper-straight", "--duration", "6", "--tail", "2",
                     "--set", "duration_s=6", "--set", wind, "--out", str(out)]) == 0
    r = json.loads(out.read_text())["results"][0]
    assert r["steady_wind_ned_mps"] == pytest.approx([-8.0, 0.0, 0.0], abs=1e-9)
    for start in r["starts"].values():   # the losses add up to the time out of view
        lost = sum(d for _, d in start["losses_s"])
        assert lost == pytest.approx((1.0 - start["fraction_in_view"]) * 6.0, abs=0.051)
        assert all(0.0 <= t0 < 6.0 and d > 0.0 for t0, d in start["losses_s"])
    # the closed-loop flight as a start is air-relative: its ground velocity is the run's
    setup = build_setup(load_scenario("paper-straight", ["duration_s=6", wind]))
    run = simulate(setup)
    tr, _ = mod._nlp(setup, 0.5, 8.0)
    w_ned = np.array([-8.0, 0.0, 0.0])
    X, _ = tr.unpack(mod._from_run(run, setup, tr, 0.5, w_ned))
    for k in range(10):
        b = int(np.searchsorted(run.t, (k + 1) * 0.5 - 1e-9))
        ground_run = np.asarray(R_bv(*run.x[b, 6:9])) @ run.x[b, 3:6]
        ground_plan = np.asarray(R_bv(*X[k, 6:9])) @ X[k, 3:6] + w_ned
        assert ground_plan == pytest.approx(ground_run, abs=1e-9)
        assert np.linalg.norm(X[k, 3:6] - run.x[b, 3:6]) > 1.0   # not the ground velocity


def test_plan_tracking_finds_the_rigid_body_flying_its_plan_exactly(tmp_path):
    out = tmp_path / "tracking.json"
    assert _load("plan_tracking").main(["--scenarios", "paper-sine", "--set", "duration_s=6",
                                        "--set", "estimator.kind=truth",
                                        "--out", str(out)]) == 0
    r = json.loads(out.read_text())["results"][0]
    assert r["replans"] == 6
    # the paper's rigid body flies the plan's own forces: what was planned is what flew
    assert r["roll_error_rms_deg"] < 0.05 and r["xi_error_rms_deg"] < 0.05
    assert r["position_error_mean_m"] < 0.01
    assert r["first_node_out_unplanned"] == 0.0 and r["first_node_in_against_plan"] == 0.0


def test_planner_starts_records_each_flights_envelope_and_inner_loop(tmp_path, monkeypatch):
    """The four starts of the wing for 6 s: each flight's in-view fraction, fallbacks and the
    inner loop's tracking (an airframe flies setpoints), and the summary is the mean of its
    flights. (Imported by name: its worker processes unpickle its functions.)"""
    monkeypatch.syspath_prepend(str(BENCH))
    out = tmp_path / "starts.json"
    mod = importlib.import_module("planner_starts")
    assert mod.main(["--scenarios", "aero-sine", "-j", "1", "--set",
                                         "duration_s=6", "--set", "planner.mpc.jit=false",
                                         "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    rs = [r for r in res["results"] if r["scenario"] == "aero-sine"]
    assert len(rs) == 4 and {r["start"] for r in rs} >= {"scenario", "east-30"}
    for r in rs:
        assert 0.0 <= r["fraction_in_view"] <= 1.0 and r["failures"] >= 0
        tr = r["tracking"]
        assert 0.0 < tr["roll_rms_deg"] < 20.0 and 0.0 <= tr["surface_at_limit_fraction"] <= 1.0
    assert res["summary"]["aero-sine"]["mean"] == pytest.approx(
        np.mean([r["fraction_in_view"] for r in rs]))
