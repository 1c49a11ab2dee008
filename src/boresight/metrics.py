"""Run metrics: time in view, ground-point distance, replanning cost, envelope excess."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from boresight import __version__
from boresight.sim.closed_loop import Run

__all__ = ["compute_metrics"]


def _finite_stat(a: np.ndarray, fn) -> float | None:
    a = a[np.isfinite(a)]
    return float(fn(a)) if a.size else None


def compute_metrics(run: Run) -> dict[str, Any]:
    """The ``metrics.json`` object of a run.

    ``fraction_in_view`` is the share of plant steps with s = 1 (cone and range);
    ``envelope_violations`` the largest excess over each limit on the plant grid (0 = none).
    """
    s = run.setup
    times = np.array([r["time_ms"] for r in run.replans], dtype=float)
    failures = sum(1 for r in run.replans if not r["success"] or r["fallback"])
    gd = run.ground_distance
    cam = s.camera
    excess = s.envelope.excess(run.x.T, run.u[:, :3].T, run.u[:, 3:].T)
    return {
        "scenario": s.name,
        "boresight_version": __version__,
        "planner": s.planner.name,
        "objective_method": s.objective_method,
        "duration_s": float(run.t[-1]),
        "plant_dt_s": s.dt,
        "fraction_in_view": float(np.mean(run.visible)),
        "time_in_view_s": float(np.sum(run.visible[:-1]) * s.dt),
        "first_acquisition_s": (float(run.t[np.argmax(run.visible)])
                                if run.visible.any() else None),
        "replan": {
            "count": len(run.replans),
            "period_s": s.replan_period,
            "median_ms": float(np.median(times)) if times.size else 0.0,
            "p95_ms": float(np.percentile(times, 95)) if times.size else 0.0,
            "max_ms": float(np.max(times)) if times.size else 0.0,
            "failures": int(failures),
        },
        "ground_distance_m": {
            "mean": _finite_stat(gd, np.mean),
            "median": _finite_stat(gd, np.median),
            "defined_fraction": float(np.mean(np.isfinite(gd))),
        },
        "xi_deg": {"median": float(np.rad2deg(np.median(run.xi))),
                   "fov_half": math.degrees(cam.fov / 2.0)},
        "camera": {"elevation_deg": math.degrees(cam.elevation),
                   "azimuth_deg": math.degrees(cam.azimuth), "fov_deg": math.degrees(cam.fov),
                   "max_range_m": cam.max_range},
        "envelope_violations": excess,
        "envelope_ok": all(v <= 1e-9 for v in excess.values()),
        "wall_time_s": run.wall_time_s,
    }
