"""Wind benchmark: time in view over wind speed x direction x turbulence x plant, with
wind-aware and wind-blind planning. Writes one JSON (default benchmarks/results/wind.json).

    python benchmarks/wind.py [-j 2] [--scenarios paper-sine,paper-straight,side-mpc]
                              [--plants rigid-body,aerosonde] [--paper-envelope]
                              [--set KEY=VALUE] [--out FILE]

Every case is a full closed loop with the MPC on the true target state (so the wind, not the
filter, is what changes), its solves capped by iterations only (a 10-s wall-time cap, so the
figures do not depend on the machine's load). The aerosonde flies with the envelope it can fly
(airspeed 20-32 m/s, angle of attack up to 15 deg, side force up to 3 N: coordinated
turns), and so does the rigid body it is compared with; on that envelope a down-looking camera
flies the turn-back planner settings of the aero-* built-ins (``TURN_BACK``), and on an
airframe the planned normal force is capped at the wing's lift as the aero-* built-ins do
(``LIFT_CAP``), a down camera on it the aero-* built-ins' 12-s horizon (``AIRFRAME_DOWN``),
the Aerosonde their 60-deg bank limit (``AEROSONDE_BANK``)
and a side camera aero-side's fine near nodes and pursuit guess (``SIDE_FINE``);
``--set`` overrides come last (they win over all).
``--paper-envelope`` flies the rigid body with the paper's (15 m/s) as well.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

AIRFRAME_ENVELOPE = ["aircraft.envelope.airspeed_min_mps=20", "aircraft.envelope.fy_max_N=3",
                     "aircraft.envelope.alpha_max_deg=15", "initial.airspeed_mps=22"]
#: the turn-back planner settings of the aero-* built-ins (and the ops-* ones), for a down-looking
#: camera on the airframe envelope: a fixed 16-s horizon with 8 half-length near nodes and a
#: heavier terminal aim (README, "Plants, wind and the inner loop")
TURN_BACK = ["planner.horizon={kind: fixed, fixed_s: 16}", "planner.mpc.nodes=20",
             "planner.mpc.fine_nodes=8", "objective.weights.terminal_cos_xi=4",
             "objective.weights.terminal_offset=0.3"]
#: an airframe's planner caps the planned normal force at the wing's lift, as the aero-*
#: built-ins do (the rigid body has no lift curve)
LIFT_CAP = ["planner.mpc.lift_cap=true"]
#: a down camera on an airframe flies the aero-* built-ins' shorter horizon
AIRFRAME_DOWN = ["planner.horizon.fixed_s=12"]
#: the Aerosonde flies the aero-* built-ins' 60-deg bank limit (either camera)
AEROSONDE_BANK = ["aircraft.envelope.roll_max_deg=60"]
#: a side camera on an airframe flies aero-side's fine near nodes and pursuit guess
SIDE_FINE = ["planner.mpc.fine_nodes=8", "planner.mpc.pursuit_guess=true"]
WINDS = [(0.0, 0.0, "none")] + [(5.0, d, "light") for d in (0, 90, 180, 270)] + \
        [(10.0, d, "moderate") for d in (0, 90, 180, 270)]


def one(case: tuple[str, str, float, float, str, str, bool]) -> dict:
    from boresight.config import load_scenario
    from boresight.pipeline import run_scenario

    scenario, plant, speed, from_deg, turb, planner_wind, paper_env, extra = case
    ov = ["estimator.kind=truth", f"plant.kind={plant}", f"planner.wind={planner_wind}",
          "planner.mpc.max_solve_time_s=10",
          f"wind={{speed_mps: {speed}, from_deg: {from_deg}, turbulence: {turb}}}"]
    if not paper_env:
        ov += AIRFRAME_ENVELOPE
        if load_scenario(scenario).camera.elevation_deg > 45.0:   # a down-looking camera
            ov += TURN_BACK
        if plant != "rigid-body":
            ov += LIFT_CAP
            if load_scenario(scenario).camera.elevation_deg <= 45.0:
                ov += SIDE_FINE
            else:
                ov += AIRFRAME_DOWN
            if plant == "aerosonde":
                ov += AEROSONDE_BANK
    ov += list(extra)
    m = run_scenario(scenario, ov).metrics
    return {"scenario": scenario, "plant": plant, "wind_mps": speed, "from_deg": from_deg,
            "turbulence": turb, "planner_wind": planner_wind, "paper_envelope": paper_env,
            "fraction_in_view": m["fraction_in_view"], "failures": m["replan"]["failures"],
            "excess": {k: v for k, v in m["envelope_violations"].items() if v > 0},
            "tracking": m.get("tracking")}


def main(argv: list[str] | None = None) -> int:
    from boresight import __version__
    from boresight._native import machine_info
    from boresight.io import write_json_atomic

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default="paper-sine,paper-straight,side-mpc")
    ap.add_argument("--plants", default="rigid-body,aerosonde")
    ap.add_argument("--paper-envelope", action="store_true")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE", help="a scenario override for every case (repeatable)")
    ap.add_argument("-j", "--workers", type=int, default=2)
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "wind.json")
    a = ap.parse_args(argv)
    cases = []
    for sc, plant, (speed, d, turb) in itertools.product(a.scenarios.split(","),
                                                         a.plants.split(","), WINDS):
        cases.append((sc, plant, speed, d, turb, "estimate", a.paper_envelope, a.overrides))
        if speed >= 10.0:
            cases.append((sc, plant, speed, d, turb, "none", a.paper_envelope, a.overrides))
    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as pool:
        rows = list(pool.map(one, cases))
    for r in rows:
        print(f"{r['scenario']:15s} {r['plant']:10s} {r['wind_mps']:4.0f} m/s from "
              f"{r['from_deg']:3.0f} {r['turbulence']:8s} planner {r['planner_wind']:8s} in view "
              f"{r['fraction_in_view']:.3f} failures {r['failures']}", flush=True)
    write_json_atomic(a.out, {"benchmark": "wind", "boresight_version": __version__,
                              "overrides": a.overrides,
                              "machine": machine_info(),
                              "results": rows})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
