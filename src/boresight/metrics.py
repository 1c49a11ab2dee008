"""Run metrics: time in view, ground-point distance, replanning cost, envelope excess."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from boresight import __version__
from boresight._native import software_versions
from boresight.sim.record import Run

__all__ = ["compute_metrics", "estimation_metrics", "reacquisitions", "tracking_metrics"]

#: a gap in detections shorter than this is a miss, not a loss of the target [s]
LOSS_MIN_GAP_S = 1.0


def _flown_instead(replans: list[dict]) -> dict[str, int]:
    """What flew in the replans whose own solution did not: a candidate start (the shifted
    plan or a rollout, checked against the envelope), the previous plan replayed (checked safe
    from the real state), or the baseline guidance (the planner's ``info["fallback"]``: 1 or
    2)."""
    kinds = {"candidate": 0, "previous_plan": 0, "baseline": 0}
    for r in replans:
        if r["fallback"]:
            kinds[{1.0: "previous_plan", 2.0: "baseline"}.get(r.get("info_fallback"),
                                                               "candidate")] += 1
    return kinds


def failures_text(replan: dict) -> str:
    """``replan.failures`` in words: the count and, when there were any, what flew instead."""
    n = replan["failures"]
    by = {k: v for k, v in replan.get("flown_instead", {}).items() if v}
    if not n or not by:
        return str(n)
    return f"{n} (" + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in by.items()) + ")"


def _finite_stat(a: np.ndarray, fn) -> float | None:
    a = a[np.isfinite(a)]
    return float(fn(a)) if a.size else None


def compute_metrics(run: Run) -> dict[str, Any]:
    """The ``metrics.json`` object of a run.

    ``fraction_in_view`` is the share of plant steps with s = 1 (cone and range);
    ``envelope_violations`` the largest excess over each limit on the plant grid (0 = none).
    ``replan.failures`` counts replans whose solution was not flown (a candidate start, the
    shifted previous plan or the fallback guidance flew instead), ``replan.flown_instead``
    splits them by what flew (``candidate``, ``previous_plan``, ``baseline``);
    ``replan.unconverged`` those that flew a solver iterate stopped by its cap before
    convergence.
    """
    s = run.info
    times = np.array([r["time_ms"] for r in run.replans], dtype=float)
    failures = sum(1 for r in run.replans if r["fallback"])
    instead = _flown_instead(run.replans)
    unconverged = sum(1 for r in run.replans if not r["success"] and not r["fallback"])
    gd = run.ground_distance
    cam = s.camera
    # the envelope limits the flight relative to the air; forces and moments are limits of the
    # commanded-force plant only (an airframe's are what its surfaces make)
    forces = (run.u[:, :3].T, run.u[:, 3:].T) if run.surfaces is None else (None, None)
    excess = s.envelope.excess(run.x_air.T, *forces)
    return {
        "scenario": s.name,
        "boresight_version": __version__,
        "environment": software_versions(),
        "planner": s.planner,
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
            "flown_instead": instead,
            "unconverged": int(unconverged),
        },
        "ground_distance_m": {
            "mean": _finite_stat(gd, np.mean),
            "median": _finite_stat(gd, np.median),
            "defined_fraction": float(np.mean(np.isfinite(gd))),
        },
        "xi_deg": {"median": float(np.rad2deg(np.median(run.xi))),
                   "fov_half": math.degrees(cam.fov / 2.0)},
        "camera": {"elevation_deg": math.degrees(cam.mount.elevation),
                   "azimuth_deg": math.degrees(cam.mount.azimuth),
                   "fov_deg": math.degrees(cam.fov),
                   # null: no range limit, the paper's own visibility test (eq. 11)
                   "max_range_m": cam.max_range if math.isfinite(cam.max_range) else None,
                   "range_limited": math.isfinite(cam.max_range)},
        "envelope_violations": excess,
        "envelope_ok": all(v <= 1e-9 for v in excess.values()),
        "wall_time_s": run.wall_time_s,
        **({"planner_build": s.planner_build} if s.planner_build else {}),
        "plant": s.plant,
        "wind": dict(s.wind) if s.wind else {"speed_mps": 0.0, "turbulence": "none"},
        **tracking_metrics(run),
        **estimation_metrics(run),
    }


def tracking_metrics(run: Run) -> dict[str, Any]:
    """``tracking``: how the inner loop of an airframe with surfaces followed the plan's
    setpoints (RMS roll / pitch / airspeed error; None for the airspeed when the inner loop was
    given a throttle instead) and the share of time any surface sat at a deflection limit.
    Empty for the paper's rigid body (it flies the plan's forces)."""
    if run.setpoints is None or run.surfaces is None:
        return {}
    sp, x = run.setpoints, run.x_air
    err = sp - np.column_stack([x[:, 6], x[:, 7], np.linalg.norm(x[:, 3:6], axis=1)])
    known = np.isfinite(err).any(axis=0)    # an airspeed is not asked for when a throttle is
    rms = np.full(3, math.nan)
    rms[known] = np.sqrt(np.nanmean(err[:, known]**2, axis=0))
    lim = np.asarray(run.info.surface_limits, dtype=float)
    at = np.zeros(len(x), dtype=bool)
    if lim.size == 3:
        at = np.any(np.abs(run.surfaces[:, :3]) >= lim - 1e-6, axis=1)
    return {"tracking": {"roll_rms_deg": math.degrees(float(rms[0])),
                         "pitch_rms_deg": math.degrees(float(rms[1])),
                         "airspeed_rms_mps": float(rms[2]) if known[2] else None,
                         "surface_at_limit_fraction": float(np.mean(at))}}


def reacquisitions(t: np.ndarray, detected: np.ndarray,
                   min_gap: float = LOSS_MIN_GAP_S) -> list[dict[str, float | None]]:
    """Each loss of the target after its first detection: when it was lost (last detection),
    when it was seen again (``None`` if never) and the time in between. Gaps shorter than
    ``min_gap`` are single missed frames, not losses."""
    idx = np.flatnonzero(detected)
    out: list[dict[str, float | None]] = []
    if idx.size == 0:
        return out
    for a, b in zip(idx[:-1], idx[1:], strict=True):
        if t[b] - t[a] > min_gap:
            out.append({"lost_at_s": float(t[a]), "reacquired_at_s": float(t[b]),
                        "duration_s": float(t[b] - t[a])})
    if t[-1] - t[idx[-1]] > min_gap:
        out.append({"lost_at_s": float(t[idx[-1]]), "reacquired_at_s": None,
                    "duration_s": None})
    return out


def estimation_metrics(run: Run) -> dict[str, Any]:
    """``estimation`` (the paper's Table 1 columns, NEES, gating) and ``reacquisition``."""
    f = run.frames
    if f is None or f.t.size == 0:
        return {}
    from boresight.estimation import estimation_errors
    from boresight.sensor import DETECTION_KINDS

    detected = f.kind == DETECTION_KINDS.index("target")
    losses = reacquisitions(f.t, detected)
    durations = [d["duration_s"] for d in losses if d["duration_s"] is not None]
    out: dict[str, Any] = {
        "reacquisition": {
            "losses": losses,
            "count": len(losses),
            "never_reacquired": sum(1 for d in losses if d["duration_s"] is None),
            "median_s": float(np.median(durations)) if durations else None,
            "max_s": float(np.max(durations)) if durations else None,
        },
        "detections": {
            "frames": int(f.t.size),
            "frame_rate_hz": 1.0 / f.period,
            **{k: int(np.sum(f.kind == i)) for i, k in enumerate(DETECTION_KINDS)},
        },
    }
    if f.estimator == "truth":
        out["estimation"] = {"kind": "truth"}
        return out
    if not np.isfinite(f.mean).any():   # the filter ran elsewhere (on a companion computer)
        out["estimation"] = {"kind": f.estimator, "recorded": False}
        return out
    est = estimation_errors(f.truth, f.mean, f.cov)
    measured = f.accepted >= 0
    est["rejected_fraction"] = (float(np.mean(f.accepted[measured] == 0))
                                if measured.any() else 0.0)
    est["reinitialisations"] = len(f.reinit_times)
    est["kind"] = f.estimator
    out["estimation"] = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                         for k, v in est.items()}
    return out
