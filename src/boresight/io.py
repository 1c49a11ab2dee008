"""Output folders, and run folders: ``metrics.json``, ``timeseries.csv``, ``scenario.yaml`` and
figures, written atomically (everything goes to a hidden temporary folder beside the target, which
is renamed into place only when complete; on failure nothing is left behind).

Every folder boresight writes carries a marker file, ``.boresight``, holding one line
``boresight <kind>`` (``run``, ``estimators``, ``sweep``, ``sweep-case`` or ``flight``, the
companion's log of ``boresight fly``). boresight replaces
an existing folder only when it carries the marker of the same kind, is empty, or (written
before the markers existed) holds nothing but the files boresight writes there. Anything else,
a user's folder or a file, is refused with :class:`OutputFolderError` and left untouched.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from boresight.sim.record import Run

__all__ = ["MARKER", "OUTPUT_KINDS", "OutputFolderError", "check_output_dir", "folder_kind",
           "write_marker", "atomic_dir", "write_json_atomic", "timeseries_columns",
           "write_timeseries", "write_run"]

#: Name of the marker file in every folder boresight writes.
MARKER = ".boresight"
#: Folder kinds and how messages name them.
OUTPUT_KINDS = {"run": "run", "estimators": "estimator table", "sweep": "sweep",
                "sweep-case": "sweep case", "flight": "flight log"}
_MARKER_LINE = re.compile(r"boresight ([a-z][a-z0-9-]*)")
# Unmarked folders of older versions count as boresight's when they hold the ``needs`` files
# and nothing but files boresight writes there (a user's own file makes the folder theirs).
_UNMARKED = {
    "run": ({"metrics.json", "scenario.yaml"},
            {"metrics.json", "scenario.yaml", "timeseries.csv", "replans.json", "report.html",
             "animation.gif", "run.mcap"}, ".png"),
    "estimators": ({"table.json"}, {"table.json", "table.csv", "fig5.png"}, None),
    "sweep-case": ({"result.json"}, {"result.json", "trajectory.npz", "scenario.yaml",
                                     "report.html"}, None),
}
_UMASK = os.umask(0o022)
os.umask(_UMASK)


class OutputFolderError(ValueError):
    """An output path that boresight will not write to: a folder it did not write itself, a
    file, or a folder of another kind. The message is one line naming the path."""


def _label(kind: str) -> str:
    return OUTPUT_KINDS.get(kind, kind)


def _article(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"


def folder_kind(folder: Path) -> str | None:
    """The kind named by ``folder``'s marker file; None without one ('' if unreadable)."""
    marker = Path(folder) / MARKER
    if not marker.is_file():
        return None
    try:
        with open(marker, encoding="utf-8", errors="replace") as fh:
            line = fh.readline(200).strip()
    except OSError:
        return ""
    m = _MARKER_LINE.fullmatch(line)
    return m.group(1) if m else ""


@contextlib.contextmanager
def atomic_file(path: Path) -> Iterator[Path]:
    """A temporary file beside ``path`` (hidden, ``.tmp``) for the block to write; it becomes
    ``path`` in one ``os.replace`` when the block ends, and is removed if the block raises:
    ``path`` is the complete new file or what it was before. The parent folder is created; the
    file gets the usual permissions (``0o666`` less the umask), not the temporary's private
    ones."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_marker(folder: Path, kind: str) -> None:
    """Write the marker of ``kind`` into ``folder`` (atomically)."""
    if kind not in OUTPUT_KINDS:
        raise ValueError(f"unknown output folder kind {kind!r}")
    with atomic_file(Path(folder) / MARKER) as tmp:
        tmp.write_text(f"boresight {kind}\n", encoding="utf-8")


def _unmarked_is_ours(folder: Path, kind: str, names: set[str]) -> bool:
    if kind == "sweep":  # an older sweep, or one stopped between its lock and its marker
        return ".sweep.lock" in names or ("study.yaml" in names and (folder / "cases").is_dir())
    if kind not in _UNMARKED:
        return False
    needs, known, suffix = _UNMARKED[kind]
    if not needs <= names:
        return False
    return all((n in known or (suffix is not None and n.endswith(suffix)))
               and (folder / n).is_file() and not (folder / n).is_symlink() for n in names)


def _check_writable(folder: Path, shown: str) -> None:
    """Raise :class:`OutputFolderError` unless a file can be made in ``folder`` (tried: a
    permission bit does not tell, e.g. for root on a read-only or virtual file system)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".boresight-probe.", dir=folder)
    except OSError as exc:
        raise OutputFolderError(f"cannot create {shown!r}: cannot write in {str(folder)!r} "
                                f"({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)


def check_output_dir(final: Path, kind: str) -> None:
    """Raise :class:`OutputFolderError` unless boresight may write ``final`` as a ``kind``
    folder: it does not exist (and can be created), is an empty folder, or is a boresight
    folder of that kind (see the module docstring). Writes nothing.

    A sweep folder is not replaced but resumed in place, so an unmarked one of an older
    version (``study.yaml`` with ``cases/``, or ``.sweep.lock``) may hold other files too.
    """
    if kind not in OUTPUT_KINDS:
        raise ValueError(f"unknown output folder kind {kind!r}")
    refusal = "a sweep will not write into it" if kind == "sweep" else "it will not be replaced"
    shown = str(final)
    final = Path(os.path.abspath(final))
    if final.parent == final:
        raise OutputFolderError(f"{shown!r} is not a boresight output folder; {refusal}")
    if not os.path.lexists(final):
        parent = final.parent
        while not os.path.lexists(parent) and parent.parent != parent:
            parent = parent.parent
        if not parent.is_dir():
            raise OutputFolderError(f"cannot create {shown!r}: {str(parent)!r} is a file, "
                                    "not a folder")
        _check_writable(parent, shown)
        return
    if not final.is_dir():
        raise OutputFolderError(f"{shown!r} is a file, not a boresight output folder; "
                                f"{refusal}")
    try:
        names = {p.name for p in final.iterdir()}
    except OSError as exc:
        raise OutputFolderError(f"{shown!r}: cannot read the folder "
                                f"({exc.strerror or exc})") from None
    if not names:
        _check_writable(final, shown)
        return
    found = folder_kind(final)
    if found == kind:
        return
    if found:
        raise OutputFolderError(f"{shown!r} is a boresight {_label(found)} folder, not "
                                f"{_article(_label(kind))} {_label(kind)} folder; {refusal}")
    if found is None and _unmarked_is_ours(final, kind, names):
        return
    what = "sweep" if kind == "sweep" else "output"
    raise OutputFolderError(f"{shown!r} is not a boresight {what} folder (it holds other "
                            f"files); {refusal}")


@contextlib.contextmanager
def atomic_dir(final: Path, kind: str) -> Iterator[Path]:
    """Yield a temporary folder that becomes ``final`` when the block ends without error.

    The new folder carries the marker of ``kind``. An existing ``final`` is replaced only after
    the new folder is complete, and only if :func:`check_output_dir` allows it (checked before
    the block and again just before the swap); otherwise :class:`OutputFolderError` is raised
    and nothing is written.
    """
    check_output_dir(final, kind)
    final = Path(os.path.abspath(final))
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent))
    try:
        write_marker(tmp, kind)
        yield tmp
        check_output_dir(final, kind)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    try:
        if os.path.lexists(final):
            old = final.with_name(f".{final.name}.old-{os.getpid()}")
            os.replace(final, old)
        os.replace(tmp, final)
    except BaseException:
        if old is not None and not os.path.lexists(final):
            with contextlib.suppress(OSError):
                os.replace(old, final)
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        if old.is_symlink():  # a link to a folder of that kind: the link goes, not its target
            old.unlink()
        else:
            shutil.rmtree(old, ignore_errors=True)


def write_json_atomic(path: Path, obj: Any) -> None:
    """Write JSON to ``path`` through a temporary file and ``os.replace``."""
    with atomic_file(path) as tmp, open(tmp, "w") as fh:
        json.dump(obj, fh, indent=2, allow_nan=False)
        fh.write("\n")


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
    if run.wind is not None and np.any(run.wind):
        cols += [(n, run.wind[:, i]) for i, n in enumerate(["wind_n_mps", "wind_e_mps",
                                                             "wind_d_mps"])]
        cols += [("airspeed_mps", np.linalg.norm(run.x_air[:, 3:6], axis=1))]
    if run.surfaces is not None:
        cols += [(n, run.surfaces[:, i]) for i, n in enumerate(
            ["elevator_rad", "aileron_rad", "rudder_rad", "throttle"])]
        cols += [(n, run.setpoints[:, i]) for i, n in enumerate(
            ["roll_cmd_rad", "pitch_cmd_rad", "airspeed_cmd_mps"])]
    return cols


def write_timeseries(path: Path, run: Run) -> None:
    cols = timeseries_columns(run)
    data = np.column_stack([c for _, c in cols]).astype(float)
    header = ",".join(n for n, _ in cols)
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.9g")


def write_run(out: Path, run: Run, metrics: dict[str, Any], scenario_yaml: str,
              figures: Callable[[Run, Path], list[Path]] | None = None) -> Path:
    """Write a complete run folder atomically and return its path."""
    with atomic_dir(out, "run") as tmp:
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

        write_report(tmp, metrics, scenario_yaml, run.info.description, run)
    return Path(out)
