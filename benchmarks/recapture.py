"""Recapture after cover: for every case of a finished sweep of a scenario with occlusions (e.g.
``boresight sweep recapture``), the loss of the target that overlaps its time under cover, and
how long after it left cover it was seen again. Prints one line per variant and writes JSON
(default benchmarks/results/recapture.json).

    boresight sweep recapture -j 2 --out sweeps/recapture
    python benchmarks/recapture.py sweeps/recapture [--out FILE]

"Under cover" is taken from the case's own trajectory (``trajectory.npz``, 0.2-s samples of the
target) and the occlusion discs of its ``scenario.yaml``; a loss never reacquired counts as
the rest of the run (reported separately as ``never``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np
import yaml

from boresight.io import write_json_atomic


def cover_interval(case: Path) -> tuple[float, float] | None:
    """First and last time the target is inside any occlusion disc of the case."""
    sc = yaml.safe_load((case / "scenario.yaml").read_text())
    tr = np.load(case / "trajectory.npz")
    inside = np.zeros(tr["t_s"].shape, dtype=bool)
    for o in sc.get("occlusions") or []:
        inside |= np.hypot(tr["target_n_m"] - o["north_m"],
                           tr["target_e_m"] - o["east_m"]) <= o["radius_m"]
    if not inside.any():
        return None
    t = tr["t_s"][inside]
    return float(t[0]), float(t[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "recapture.json")
    a = ap.parse_args(argv)
    rows = []
    for res in sorted(a.sweep.glob("cases/*/result.json")):
        r = json.loads(res.read_text())
        if r.get("status") != "ok":
            continue
        cov = cover_interval(res.parent)
        if cov is None:
            continue
        m = r["metrics"]
        end = m["duration_s"]
        hit = [loss for loss in m["reacquisition"]["losses"]
               if loss["lost_at_s"] <= cov[1]
               and (loss["reacquired_at_s"] or end) >= cov[0]]
        loss = max(hit, key=lambda x: (x["reacquired_at_s"] or end)) if hit else None
        found = None if loss is None else loss["reacquired_at_s"]
        rows.append({"variant": r["params"].get("variant", "-"), "seed": r["seed"],
                     "fraction_in_view": m["fraction_in_view"], "cover_s": list(cov),
                     "reacquired_at_s": found,
                     "after_cover_s": (max((found if found is not None else end) - cov[1], 0.0)
                                       if loss else 0.0),
                     "never": loss is not None and found is None})
    out = {}
    for v in sorted({r["variant"] for r in rows}):
        rs = [r for r in rows if r["variant"] == v]
        after = [r["after_cover_s"] for r in rs]
        out[v] = {"cases": len(rs), "after_cover_s_median": statistics.median(after),
                  "after_cover_s_p75": float(np.percentile(after, 75)),
                  "after_cover_s_max": max(after),
                  "after_cover_s_mean": statistics.mean(after),
                  "never": sum(r["never"] for r in rs),
                  "fraction_in_view_mean": statistics.mean(r["fraction_in_view"] for r in rs)}
        print(f"{v:16s} {len(rs)} cases: seen again after cover median "
              f"{out[v]['after_cover_s_median']:.1f} s, 75th percentile "
              f"{out[v]['after_cover_s_p75']:.1f} s, worst {out[v]['after_cover_s_max']:.1f} s, "
              f"mean {out[v]['after_cover_s_mean']:.1f} s"
              f", never {out[v]['never']}; in view {out[v]['fraction_in_view_mean']:.3f}")
    write_json_atomic(a.out, {"benchmark": "recapture", "sweep": a.sweep.name,
                              "summary": out, "cases": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
