"""The sweep folder: one atomic folder per case, and a summary rebuilt from them.

::

    <out>/.boresight                 marker: "boresight sweep" (see boresight.io)
    <out>/study.yaml                 the resolved study
    <out>/cases/<case_id>/           result.json, trajectory.npz, scenario.yaml, report.html
                                     (atomic)
    <out>/summary.csv                one row per case (and summary.parquet with pyarrow)
    <out>/figures/                   the study figures and tables
    <out>/report.html                the summary table (sortable), figures, links to the cases

A case folder appears only when complete (written by :func:`boresight.io.atomic_dir`), so a
crash or Ctrl-C never leaves a half result, and a finished case is never run again. Case
folders carry the marker ``boresight sweep-case``.

A sweep writes into an existing folder only if it is a sweep folder (:func:`check_sweep_folder`):
a user's folder is never filled with sweep files.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from boresight.io import (
    OutputFolderError,
    atomic_dir,
    atomic_file,
    check_output_dir,
    folder_kind,
    write_marker,
)
from boresight.studies.cases import Case

__all__ = ["case_dir", "check_sweep_folder", "mark_sweep_folder", "write_case", "read_result",
           "read_trajectory", "finished_ids", "summary_rows", "write_summary", "flatten",
           "remove_stale", "write_text_atomic", "STATUSES"]

STATUSES = ("ok", "failed", "invalid", "pending")
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def case_dir(out: Path, case_id: str) -> Path:
    return Path(out) / "cases" / case_id


def check_sweep_folder(out: Path, study: str | None = None) -> None:
    """Raise :class:`~boresight.io.OutputFolderError` unless a sweep may write into ``out``: it
    does not exist (and can be created), is empty, carries the sweep marker, or is an unmarked
    sweep folder of an older version (``study.yaml`` with ``cases/``, or ``.sweep.lock``).
    Writes nothing. ``study`` (its name): refuse a folder that holds another study's cases."""
    check_output_dir(out, "sweep")
    if study is not None and (out / "study.yaml").is_file():
        try:
            held = yaml.safe_load((out / "study.yaml").read_text()) or {}
        except (OSError, yaml.YAMLError):
            held = {}
        name = held.get("name") if isinstance(held, dict) else None
        if name is not None and name != study:
            raise OutputFolderError(f"{str(out)!r} holds the sweep of study {name!r}, not "
                                    f"{study!r}: give another --out (or remove that folder)")


def mark_sweep_folder(out: Path) -> None:
    """Give a sweep folder (checked by :func:`check_sweep_folder`) its marker, once."""
    if folder_kind(out) != "sweep":
        write_marker(out, "sweep")


def write_case(out: Path, case: Case, result: dict[str, Any],
               trajectory: dict[str, np.ndarray] | None) -> Path:
    """Write one case's folder atomically (replacing an older result of the same case)."""
    with atomic_dir(case_dir(out, case.case_id), "sweep-case") as tmp:
        os.chmod(tmp, 0o777 & ~_UMASK)  # mkdtemp makes it private
        if case.scenario_yaml is not None:
            (tmp / "scenario.yaml").write_text(case.scenario_yaml)
        if trajectory is not None:
            np.savez_compressed(tmp / "trajectory.npz", **trajectory)
        from boresight.studies.pages import write_case_report

        write_case_report(tmp, result, trajectory, case.scenario_yaml)
        with open(tmp / "result.json", "w") as fh:  # last: the case's result ends the folder
            json.dump(result, fh, indent=2, allow_nan=False)
            fh.write("\n")
    return case_dir(out, case.case_id)


def read_result(out: Path, case_id: str) -> dict[str, Any] | None:
    """The stored result of a case, or None if there is none (or it is unreadable)."""
    try:
        with open(case_dir(out, case_id) / "result.json") as fh:
            res = json.load(fh)
    except (OSError, ValueError):
        return None
    return res if isinstance(res, dict) and res.get("status") in STATUSES else None


def read_trajectory(out: Path, case_id: str) -> dict[str, np.ndarray] | None:
    try:
        with np.load(case_dir(out, case_id) / "trajectory.npz") as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError):
        return None


def finished_ids(out: Path, cases: list[Case], retry_failed: bool = False) -> set[str]:
    """Ids of the cases with a stored result (``ok`` only when ``retry_failed``)."""
    done = set()
    for c in cases:
        res = read_result(out, c.case_id)
        if res is not None and (res["status"] == "ok" or not retry_failed):
            done.add(c.case_id)
    return done


def remove_stale(out: Path) -> int:
    """Remove temporary case folders left by a killed sweep (call under the sweep lock)."""
    root = Path(out) / "cases"
    n = 0
    if root.is_dir():
        for p in root.iterdir():
            if p.name.startswith(".") and (p.name.endswith(".tmp") or ".old-" in p.name):
                shutil.rmtree(p, ignore_errors=True)
                n += 1
    return n


# --- summary ---------------------------------------------------------------------------------
def flatten(obj: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dict -> {dotted.name: leaf}; lists stay leaves."""
    out: dict[str, Any] = {}
    for k, v in obj.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out


def summary_rows(cases: list[Case], out: Path) -> list[dict[str, Any]]:
    """One row per case, from the stored results: case_id, status, the grid parameters (named by
    their paths, ``variant`` for variants), seed, the random draws, wall time, error, and the
    metrics flattened as ``metrics.<dotted name>``. Cases without a result are ``pending``."""
    rows = []
    for c in cases:
        res = read_result(out, c.case_id)
        row: dict[str, Any] = {"case_id": c.case_id,
                               "status": res["status"] if res else "pending"}
        row.update(c.params)
        row["seed"] = c.seed
        row.update(c.sampled)
        row["wall_time_s"] = res.get("wall_time_s") if res else None
        row["error"] = res.get("error") if res else None
        if res and res.get("metrics"):
            row.update(flatten(res["metrics"], "metrics."))
        rows.append(row)
    return rows


def _columns(rows: list[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(k for r in rows for k in r))


def _cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, dict | list):
        return json.dumps(v, separators=(",", ":"))
    if isinstance(v, float):
        return repr(v)
    return v


def write_text_atomic(path: Path, text: str) -> None:
    with atomic_file(path) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(text)


def _csv_text(rows: list[dict[str, Any]]) -> str:
    cols = _columns(rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    return buf.getvalue()


def _arrow_column(values: list[Any]) -> list[Any]:
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present):
        return values
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        if all(isinstance(v, int) for v in present):
            return values
        return [math.nan if v is None else float(v) for v in values]
    return [None if v is None else (v if isinstance(v, str) else json.dumps(v))
            for v in values]


def write_summary(out: Path, rows: list[dict[str, Any]]) -> list[Path]:
    """``summary.csv`` always, ``summary.parquet`` when pyarrow is importable."""
    out = Path(out)
    written = [out / "summary.csv"]
    write_text_atomic(written[0], _csv_text(rows))
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    cols = _columns(rows)
    table = pa.table({c: _arrow_column([r.get(c) for r in rows]) for c in cols})
    with atomic_file(out / "summary.parquet") as tmp:
        pq.write_table(table, str(tmp))
    written.append(out / "summary.parquet")
    return written
