"""The filters against one another on one scenario over many seeds: the paper's Table 1 and
Fig. 5, under the scenario's sensing (``sensor.profile`` and its fields).

Every filter (EKF, UKF, IMM; ``truth`` flies the planner on the true target state, the
reference for time in view) flies the same scenario with the same seeds, hence the same target,
the same start cue, the same navigation errors and the same detector draws (the detector draws
the same amount of randomness every frame). The planner flies on each filter's own estimate, so
the trajectories may differ. Besides the Table 1 columns and the average NEES with its 95 %
chi-square bounds over the seeds, each row reports the per-step consistency: the share of
camera frames at which the NEES averaged over the seeds lies inside those bounds (and below,
above them).

A run that fails (in this process or in a worker process) stops the comparison with an
:class:`EstimatorRunError` naming the filter and seed; the other runs are cancelled.
"""

from __future__ import annotations

import contextlib
import math
import signal
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from boresight.estimation.evaluate import (
    average_nees_bounds,
    estimation_errors,
    motion_phases,
    nees,
    nees_by_phase,
)

__all__ = ["FilterRun", "EstimatorRunError", "run_filter_case", "FILTER_KINDS",
           "compare_estimators", "table_rows", "fig5"]

#: the estimators a comparison can fly
FILTER_KINDS = ("ekf", "ukf", "imm", "truth")

TABLE_COLUMNS = [
    ("north_error_m", "avg_n (m)", "std_n (m)"),
    ("east_error_m", "avg_e (m)", "std_e (m)"),
    ("speed_error_mps", "avg_v (m/s)", "std_v (m/s)"),
    ("heading_error_deg", "avg_psi (deg)", "std_psi (deg)"),
]


class EstimatorRunError(RuntimeError):
    """One (filter, seed) run of the comparison failed; the message is one line naming it."""


@dataclass
class FilterRun:
    """What one (filter, seed) closed-loop run leaves for the table."""

    kind: str
    seed: int
    t: np.ndarray
    truth: np.ndarray
    mean: np.ndarray
    cov: np.ndarray
    fraction_in_view: float
    rejected_fraction: float
    target_track: np.ndarray   # (N, 2) on the plant grid
    uav_track: np.ndarray      # (N, 2)
    reinitialisations: int = 0


def run_filter_case(args: tuple[str | None, list[str], str, int]) -> FilterRun:
    """Run ``scenario`` with ``estimator.kind=kind`` and ``seed``; picklable for a pool."""
    from boresight.pipeline import run_scenario

    scenario, overrides, kind, seed = args
    res = run_scenario(scenario, [*overrides, f"estimator.kind={kind}", f"seed={seed}"])
    run, m = res.run, res.metrics
    f = run.frames
    if f is None or f.t.size == 0:
        raise ValueError("the run took no camera frame")
    step = max(1, int(round(0.5 / res.scenario.sim.dt_s)))
    est = m["estimation"]
    return FilterRun(kind, seed, f.t, f.truth, f.mean, f.cov, m["fraction_in_view"],
                     est.get("rejected_fraction", 0.0), run.target[::step, :2],
                     run.x[::step, :2], est.get("reinitialisations", 0))


@dataclass(frozen=True)
class _Failure:
    kind: str
    seed: int
    message: str


def _one_line(exc: BaseException) -> str:
    msg = " ".join(str(exc).split())
    if isinstance(exc, ValueError) and msg:
        return msg
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__


def _guarded(args: tuple[str | None, list[str], str, int]) -> FilterRun | _Failure:
    """:func:`run_filter_case` with its failure as a value (a worker's traceback stays there)."""
    try:
        return run_filter_case(args)
    except Exception as exc:  # noqa: BLE001 - reported as one line by the parent
        return _Failure(args[2], args[3], _one_line(exc))


def _ignore_sigint() -> None:  # pragma: no cover - runs in the worker processes
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the running workers (their runs are abandoned)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()


def _failed(kind: str, seed: int, message: str) -> EstimatorRunError:
    return EstimatorRunError(f"{kind.upper()} seed {seed} failed: {message}")


def compare_estimators(scenario: str | None, overrides: list[str], seeds: int,
                       kinds: tuple[str, ...] = ("ekf", "ukf", "imm"), workers: int = 1,
                       progress: Any = None) -> dict[str, list[FilterRun]]:
    """All (kind, seed) runs, grouped by kind, in seed order.

    With ``workers > 1`` the runs go to a process pool (the workers ignore Ctrl-C; the parent
    stops them). The first failed run raises :class:`EstimatorRunError` and the rest are
    cancelled.
    """
    cases = [(scenario, list(overrides), k, s) for k in kinds for s in range(seeds)]
    done: dict[tuple[str, int], FilterRun] = {}

    def take(r: FilterRun | _Failure) -> None:
        if isinstance(r, _Failure):
            raise _failed(r.kind, r.seed, r.message)
        done[r.kind, r.seed] = r
        if progress:
            progress()

    if workers <= 1 or len(cases) <= 1:
        for case in cases:
            take(_guarded(case))
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(cases)),
                                 initializer=_ignore_sigint) as pool:
            try:
                futures = {pool.submit(_guarded, c): c for c in cases}
                for fut in as_completed(futures):
                    try:
                        r = fut.result()
                    except Exception as exc:  # noqa: BLE001 - e.g. a worker killed (OOM)
                        _, _, kind, seed = futures[fut]
                        raise _failed(kind, seed, f"the worker process died "
                                                  f"({_one_line(exc)})") from None
                    take(r)
            except KeyboardInterrupt:
                _stop(pool)
                raise
            except BaseException:
                # a failed run: let the running ones end (seconds) rather than kill them, so
                # the pool's own threads shut down in order
                pool.shutdown(wait=True, cancel_futures=True)
                raise
    return {k: [done[k, s] for s in range(seeds)] for k in kinds}


def table_rows(runs: dict[str, list[FilterRun]]) -> list[dict[str, Any]]:
    """One row per filter: Table 1 columns pooled over all frames of all seeds, the average
    NEES with its 95 % chi-square bounds, the share of frames whose seed-averaged NEES lies
    inside (below, above) them, time in view and the gated fraction. A ``truth`` row has time
    in view only; with it, every row also gives its time in view minus the truth's."""
    rows = []
    truth_view = (float(np.mean([r.fraction_in_view for r in runs["truth"]]))
                  if "truth" in runs else None)
    for kind, rs in runs.items():
        row: dict[str, Any] = {"filter": kind.upper(), "seeds": len(rs)}
        if kind != "truth":
            row.update(_error_columns(rs))
        row.update({
            "fraction_in_view_mean": float(np.mean([r.fraction_in_view for r in rs])),
            "fraction_in_view_min": float(np.min([r.fraction_in_view for r in rs])),
        })
        if truth_view is not None:
            row["fraction_in_view_minus_truth"] = row["fraction_in_view_mean"] - truth_view
        rows.append({k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                     for k, v in row.items()})
    return rows


def _error_columns(rs: list[FilterRun]) -> dict[str, Any]:
    truth = np.concatenate([r.truth for r in rs])
    mean = np.concatenate([r.mean for r in rs])
    cov = np.concatenate([r.cov for r in rs])
    err = estimation_errors(truth, mean, cov)
    n = min(r.t.size for r in rs)
    per_run = [nees(r.truth, r.mean, r.cov) for r in rs]      # each run's NEES, once
    steps = np.stack([v[:n] for v in per_run])
    per_time = np.nanmean(steps, axis=0)
    lo, hi = average_nees_bounds(len(rs))
    # each step against the bounds of the runs that have a NEES there (all, after the first fix)
    counts = np.isfinite(steps).sum(axis=0)
    bounds = {k: average_nees_bounds(int(k)) for k in np.unique(counts[counts > 0])}
    lo_t = np.array([bounds[k][0] if k > 0 else np.nan for k in counts])
    hi_t = np.array([bounds[k][1] if k > 0 else np.nan for k in counts])
    row: dict[str, Any] = {}
    for key, a, s in TABLE_COLUMNS:
        row[a], row[s] = err[key]["mean"], err[key]["std"]
    row.update({
        "nees_mean": err["nees_mean"],
        "nees_bounds_95": [lo, hi],
        "nees_time_fraction_in_bounds": float(np.mean((per_time >= lo_t) & (per_time <= hi_t))),
        "nees_time_fraction_below": float(np.mean(per_time < lo_t)),
        "nees_time_fraction_above": float(np.mean(per_time > hi_t)),
        "rejected_fraction_mean": float(np.mean([r.rejected_fraction for r in rs])),
        "reinitialisations_mean": float(np.mean([r.reinitialisations for r in rs])),
        "position_error_m_mean": float(np.mean(np.hypot(*(mean[:, :2] - truth[:, :2]).T))),
        "nees_by_phase": nees_by_phase(
            np.concatenate([motion_phases(r.t, r.truth) for r in rs]), np.concatenate(per_run)),
    })
    return row


def fig5(runs: dict[str, list[FilterRun]], path: Path) -> None:
    """Fig. 5-style figure for seed 0: estimated vs true track per filter, errors over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = [k for k in runs if k != "truth"]
    if not kinds:
        return
    fig, axes = plt.subplots(2, len(kinds), figsize=(6.5 * len(kinds), 9), squeeze=False)
    for j, kind in enumerate(kinds):
        r = runs[kind][0]
        ax = axes[0, j]
        ax.plot(r.truth[:, 1], r.truth[:, 0], color="tab:red", lw=2, label="true target")
        ax.plot(r.mean[:, 1], r.mean[:, 0], color="tab:blue", lw=1, ls="--",
                label=f"{kind.upper()} estimate")
        ax.plot(r.uav_track[:, 1], r.uav_track[:, 0], color="0.6", lw=0.8, label="UAV")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
        ax.set_title(f"{kind.upper()}: target position estimate (seed {r.seed})")
        ax.legend(fontsize=8)
        ax = axes[1, j]
        e = r.mean - r.truth
        ax.plot(r.t, e[:, 0], label="north [m]")
        ax.plot(r.t, e[:, 1], label="east [m]")
        ax.plot(r.t, e[:, 2], label="speed [m/s]")
        ax.plot(r.t, np.degrees((e[:, 3] + np.pi) % (2 * np.pi) - np.pi) / 10,
                label="heading [deg/10]")
        ax.set_xlabel("time [s]")
        ax.set_title(f"{kind.upper()}: estimation error")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    from boresight.plots import save_png

    save_png(fig, path, 100)
    plt.close(fig)
