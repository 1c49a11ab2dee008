"""Does the aircraft fly the plan, and are the losses planned? Flies each scenario once and
compares, at every replan, the plan's state at its first node end with the state the plant
really reached then: roll and pitch error, position error, and the off-axis angle xi of the
true target from both. A time out of view is *planned* when the plan already had the target
outside the cone there, *unplanned* when the plan had it inside and the flight lost it. Writes
one JSON (default benchmarks/results/plan_tracking.json).

    python benchmarks/plan_tracking.py [--scenarios aero-sine,aero-straight] [--set KEY=VALUE]
                                       [--out FILE]

Single thread; the planner sees whatever the scenario's filter gives it, the angles are taken
against the true target.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def one(name: str, overrides: list[str]) -> dict:
    from boresight.camera import off_axis_angle
    from boresight.config import load_scenario
    from boresight.metrics import compute_metrics
    from boresight.sim.build import build_setup
    from boresight.sim.closed_loop import simulate

    setup = build_setup(load_scenario(name, overrides))
    planner, plans = setup.planner, []
    inner = planner.plan

    def plan(t, *args, **kwargs):
        p = inner(t, *args, **kwargs)
        plans.append((t, p))
        return p

    object.__setattr__(planner, "plan", plan)
    run = simulate(setup)
    mount, half = planner.camera.mount, planner.camera.fov / 2.0
    rows = []
    for t, p in plans:
        X = p.predicted_states
        if X is None or len(X) < 2:
            continue
        tk = p.predicted_t[1] if p.predicted_t is not None else t + p.node_dt
        k = int(np.searchsorted(run.t, tk - 1e-9))
        if k >= len(run.t):
            continue
        flown, planned, target = run.x[k], X[1], run.target[k, :3]
        rows.append((off_axis_angle(planned[:3], planned[6:9], target, mount),
                     off_axis_angle(flown[:3], flown[6:9], target, mount),
                     planned[6] - flown[6], planned[7] - flown[7],
                     float(np.linalg.norm(planned[:3] - flown[:3]))))
    r = np.array(rows)
    xi_p, xi_f = r[:, 0] > half, r[:, 1] > half
    deg = math.degrees
    return {"scenario": name, "overrides": overrides, "replans": len(r),
            "fraction_in_view": compute_metrics(run)["fraction_in_view"],
            "first_node_out_planned": float(np.mean(xi_p & xi_f)),
            "first_node_out_unplanned": float(np.mean(~xi_p & xi_f)),
            "first_node_in_against_plan": float(np.mean(xi_p & ~xi_f)),
            "xi_error_rms_deg": deg(float(np.sqrt(np.mean((r[:, 0] - r[:, 1]) ** 2)))),
            "roll_error_rms_deg": deg(float(np.sqrt(np.mean(r[:, 2] ** 2)))),
            "pitch_error_rms_deg": deg(float(np.sqrt(np.mean(r[:, 3] ** 2)))),
            "position_error_mean_m": float(np.mean(r[:, 4]))}


def main(argv: list[str] | None = None) -> int:
    from boresight import __version__
    from boresight.io import write_json_atomic

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default="aero-sine,aero-straight")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE", help="a scenario override for every run (repeatable)")
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "plan_tracking.json")
    a = ap.parse_args(argv)
    results = [one(s, a.overrides) for s in a.scenarios.split(",")]
    for r in results:
        print(f"{r['scenario']:15s} in view {r['fraction_in_view']:.3f}; first node out of view "
              f"planned {r['first_node_out_planned']:.2f}, unplanned "
              f"{r['first_node_out_unplanned']:.2f}; xi error RMS {r['xi_error_rms_deg']:.1f} deg, "
              f"roll {r['roll_error_rms_deg']:.1f} deg, pitch {r['pitch_error_rms_deg']:.1f} deg, "
              f"position {r['position_error_mean_m']:.2f} m")
    write_json_atomic(a.out, {"benchmark": "plan_tracking", "boresight_version": __version__,
                              "results": results})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
