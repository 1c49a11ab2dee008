"""The data the interactive ``report.html`` embeds: the run record on a coarser time grid, with
the camera's view precomputed (:mod:`boresight.view`), so the page only draws.

Sizes are capped whatever the run's length: at most :data:`MAX_SAMPLES` time samples (every
0.1 s when that fits), :data:`MAX_FRAMES` camera frames and :data:`MAX_PLANS` predicted paths of
at most :data:`PLAN_POINTS` points; numbers are rounded to what a screen shows (0.1 m, 0.01 deg,
0.1 px). A 100-s run at 0.02 s gives 1001 samples.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import boresight.view as view
from boresight.sensor import DETECTION_KINDS
from boresight.sim.record import Run

__all__ = ["run_data", "trajectory_data", "MAX_SAMPLES", "MAX_FRAMES", "MAX_PLANS",
           "PLAN_POINTS", "SAMPLE_PERIOD_S"]

MAX_SAMPLES = 1500
MAX_FRAMES = 3000
MAX_PLANS = 600
PLAN_POINTS = 40
#: the finest time step of the page's samples [s]
SAMPLE_PERIOD_S = 0.1
FOOTPRINT_RAYS = 16


def _num(a: Any, nd: int) -> list[float | None]:
    """A flat list rounded to ``nd`` decimals, None for non-finite values."""
    arr = np.round(np.asarray(a, dtype=float).ravel(), nd)
    return [None if not math.isfinite(v) else (int(v) if nd == 0 else v) for v in arr.tolist()]


def _stride(n: int, cap: int, base: int = 1) -> int:
    return max(base, math.ceil(n / cap))


def sample_index(t: np.ndarray, dt: float) -> np.ndarray:
    """Indices of the page's time samples: every 0.1 s (or coarser, to stay under
    :data:`MAX_SAMPLES`), always with the last sample."""
    n = len(t)
    idx = np.arange(0, n, _stride(n, MAX_SAMPLES, max(1, round(SAMPLE_PERIOD_S / dt))))
    return idx if idx[-1] == n - 1 else np.r_[idx, n - 1]


def _camera(run: Run) -> dict[str, Any]:
    cam = run.info.camera
    cx, cy, r = view.fov_circle_px(cam)
    return {"w": cam.width_px, "h": cam.height_px, "cx": cx, "cy": cy, "r": round(r, 1),
            "fov_deg": round(math.degrees(cam.fov), 3),
            "max_range_m": cam.max_range if math.isfinite(cam.max_range) else None,
            "elevation_deg": round(math.degrees(cam.mount.elevation), 2),
            "azimuth_deg": round(math.degrees(cam.mount.azimuth), 2)}


def _frames(run: Run) -> dict[str, Any] | None:
    f = run.frames
    if f is None or f.t.size == 0:
        return None
    j = np.arange(0, f.t.size, _stride(f.t.size, MAX_FRAMES))
    z = f.z if f.z is not None else np.full((f.t.size, 2), np.nan)
    out: dict[str, Any] = {"t": _num(f.t[j], 3), "u": _num(z[j, 0], 1), "v": _num(z[j, 1], 1),
                           "kind": _num(f.kind[j], 0), "accepted": _num(f.accepted[j], 0),
                           "kinds": list(DETECTION_KINDS), "estimator": f.estimator}
    if f.estimator != "truth" and np.isfinite(f.mean).any():   # estimates recorded
        err = f.mean[j, 0:2] - f.truth[j, 0:2]
        sd = np.sqrt(np.maximum(f.cov[j][:, [0, 1], [0, 1]], 0.0))
        out.update(mean_n=_num(f.mean[j, 0], 1), mean_e=_num(f.mean[j, 1], 1),
                   err_n=_num(err[:, 0], 2), err_e=_num(err[:, 1], 2),
                   sd_n=_num(sd[:, 0], 2), sd_e=_num(sd[:, 1], 2),
                   cov_ne=_num(f.cov[j, 0, 1], 2), nis=_num(f.nis[j], 2))
    return out


def _plans(run: Run) -> dict[str, Any]:
    n = len(run.replans)
    j = range(0, n, _stride(n, MAX_PLANS)) if n else range(0)
    rp = [run.replans[i] for i in j]
    paths = []
    for i in j:
        path = run.predicted[i][1] if i < len(run.predicted) else np.zeros((0, 4))
        k = np.arange(0, len(path), _stride(len(path), PLAN_POINTS)) if len(path) else []
        if len(path) and k[-1] != len(path) - 1:
            k = np.r_[k, len(path) - 1]
        pts = path[k] if len(path) else np.zeros((0, 4))
        paths.append(_num(np.column_stack([pts[:, 2], pts[:, 1], -pts[:, 3]]), 1))
    return {"t": _num([r["t"] for r in rp], 3), "ms": _num([r["time_ms"] for r in rp], 2),
            "status": [str(r["status"]) for r in rp],
            "fallback": [bool(r["fallback"]) for r in rp],
            "horizon": _num([r["horizon_s"] for r in rp], 2), "paths": paths}


def _camera_view(run: Run, idx: np.ndarray) -> dict[str, Any]:
    """Per sample: the footprint on the ground, the ground grid in the image, the target's
    pixel."""
    cam = run.info.camera
    x = run.x
    reach = view.view_reach(x[:, 0:3], cam)
    spacing = view.grid_spacing(reach)
    polys = view.footprints(x[idx, 0:3], x[idx, 6:9], cam, FOOTPRINT_RAYS, max_range=reach)
    fps = [_num(poly[:, ::-1], 1) for poly in polys]           # east, north pairs
    grids = [_num(seg, 0) for seg in view.ground_grids_px(x[idx, 0:3], x[idx, 6:9], cam,
                                                          spacing, reach)]
    pix = view.target_pixels(x[idx, 0:3], x[idx, 6:9], run.target[idx, 0:3], cam)
    return {"footprint": fps, "grid": grids, "grid_spacing_m": spacing,
            "pix_u": _num(pix[:, 0], 1), "pix_v": _num(pix[:, 1], 1)}


def run_data(run: Run) -> dict[str, Any]:
    """Everything the page draws, as JSON-ready lists (see the module docstring)."""
    s = run.info
    idx = sample_index(run.t, s.dt)
    x = run.x[idx]
    data: dict[str, Any] = {
        "kind": "run", "name": s.name, "description": s.description, "planner": s.planner,
        "camera": _camera(run), "roll_max_deg": round(math.degrees(s.envelope.roll_max), 2),
        "t": _num(run.t[idx], 3),
        "n": _num(x[:, 0], 1), "e": _num(x[:, 1], 1), "alt": _num(-x[:, 2], 1),
        "roll": _num(np.degrees(x[:, 6]), 2), "pitch": _num(np.degrees(x[:, 7]), 2),
        "yaw": _num(np.degrees(x[:, 8]), 2),
        "airspeed": _num(np.linalg.norm(x[:, 3:6], axis=1), 2),
        "tn": _num(run.target[idx, 0], 1), "te": _num(run.target[idx, 1], 1),
        "xi": _num(np.degrees(run.xi[idx]), 2),
        "visible": [int(v) for v in run.visible[idx]],
        "gn": _num(run.ground[idx, 0], 1), "ge": _num(run.ground[idx, 1], 1),
        "horizon": _num(run.horizon[idx], 2),
        "replans": _plans(run),
    }
    data.update(_camera_view(run, idx))
    frames = _frames(run)
    if frames is not None:
        data["frames"] = frames
    return data


def trajectory_data(name: str, traj: dict[str, np.ndarray]) -> dict[str, Any]:
    """The page's data for a stored sweep case (its compact trajectory: positions, altitude,
    roll, target and visibility; no camera or filter record)."""
    t = np.asarray(traj["t_s"], dtype=float)
    j = np.arange(0, t.size, _stride(t.size, MAX_SAMPLES))
    if j.size and j[-1] != t.size - 1:
        j = np.r_[j, t.size - 1]

    def col(key: str, nd: int, scale: float = 1.0):
        return _num(np.asarray(traj[key], dtype=float)[j] * scale, nd) if key in traj else None

    data = {"kind": "case", "name": name, "t": _num(t[j], 3),
            "n": col("pn_m", 1), "e": col("pe_m", 1), "alt": col("alt_m", 1),
            "roll": col("roll_rad", 2, 180.0 / math.pi), "tn": col("target_n_m", 1),
            "te": col("target_e_m", 1),
            "visible": None if "visible" not in traj else
            [int(v) for v in np.asarray(traj["visible"])[j]]}
    return {k: v for k, v in data.items() if v is not None}
