"""Run folders: ``metrics.json``, ``timeseries.csv``, ``scenario.yaml`` and figures, written
atomically (everything goes to a hidden temporary folder beside the target, which is renamed
into place only when complete; on failure nothing is left behind)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from boresight.sim.closed_loop import Run

__all__ = ["atomic_dir", "write_json_atomic", "timeseries_columns", "write_timeseries",
           "write_run"]


@contextlib.contextmanager
def atomic_dir(final: Path) -> Iterator[Path]:
    """Yield a temporary folder that becomes ``final`` when the block ends without error.

    An existing ``final`` is replaced only after the new folder is complete.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.old-{os.getpid()}")
        os.replace(final, old)
    os.replace(tmp, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_json_atomic(path: Path, obj: Any) -> None:
    """Write JSON to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(obj, fh, indent=2, allow_nan=False)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def timeseries_columns(run: Run) -> list[tuple[str, np.ndarray]]:
    """Named columns (name carries the unit) of the plant-grid time series."""
    x, u, tg = run.x, run.u, run.target
    cols: list[tuple[str, np.ndarray]] = [("t_s", run.t)]
    names = ["pn_m", "pe_m", "pd_m", "u_mps", "v_mps", "w_mps", "phi_rad", "theta_rad",
             "psi_rad", "p_radps", "q_radps", "r_radps"]
    cols += [(n, x[:, i]) for i, n in enumerate(names)]
    cols += [(n, u[:, i]) for i, n in enumerate(["fx_N", "fy_N", "fz_N", "l_Nm", "m_Nm",
                                                 "n_Nm"])]
    cols += [("target_n_m", tg[:, 0]), ("target_e_m", tg[:, 1]), ("target_d_m", tg[:, 2]),
             ("target_speed_mps", tg[:, 3]), ("target_heading_rad", tg[:, 4]),
             ("xi_rad", run.xi), ("in_view", run.visible.astype(int)),
             ("slant_range_m", run.slant_range), ("ground_n_m", run.ground[:, 0]),
             ("ground_e_m", run.ground[:, 1]), ("ground_distance_m", run.ground_distance),
             ("horizon_s", run.horizon)]
    return cols


def write_timeseries(path: Path, run: Run) -> None:
    cols = timeseries_columns(run)
    data = np.column_stack([c for _, c in cols]).astype(float)
    header = ",".join(n for n, _ in cols)
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.9g")


def write_run(out: Path, run: Run, metrics: dict[str, Any], scenario_yaml: str,
              figures: Callable[[Run, Path], list[Path]] | None = None) -> Path:
    """Write a complete run folder atomically and return its path."""
    with atomic_dir(out) as tmp:
        (tmp / "scenario.yaml").write_text(scenario_yaml)
        write_timeseries(tmp / "timeseries.csv", run)
        replans = [{k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                    for k, v in r.items()} for r in run.replans]
        with open(tmp / "replans.json", "w") as fh:
            json.dump(replans, fh, indent=1)
        if figures is not None:
            figures(run, tmp)
        with open(tmp / "metrics.json", "w") as fh:
            json.dump(metrics, fh, indent=2, allow_nan=False)
            fh.write("\n")
        from boresight.report import write_report

        write_report(tmp, metrics, scenario_yaml, getattr(run.setup, "description", ""))
    return Path(out)
