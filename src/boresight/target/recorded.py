"""Target motion replayed from recorded (time, position) samples, e.g. a CSV file."""

from __future__ import annotations

import csv
from collections.abc import Callable
from importlib import resources
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from boresight.target.state import FloatArray, TargetMotion, TargetTrack, as_times

__all__ = ["RecordedTrack", "TrackFileError"]

_REQUIRED = ("t", "north", "east")
_OPTIONAL = ("down",)


class TrackFileError(ValueError):
    """A recorded track (file or arrays) is missing, unreadable or malformed.

    The message is a single line naming the source and what is wrong.
    """


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _validate(
    columns: dict[str, FloatArray], source: str, label: Callable[[int], str]
) -> None:
    """Check shapes, finiteness and strictly increasing time; raise TrackFileError."""
    n = None
    for name, arr in columns.items():
        if arr.ndim != 1:
            raise TrackFileError(f"{source}: '{name}' must be 1-D, got shape {arr.shape}")
        if n is None:
            n = arr.shape[0]
        elif arr.shape[0] != n:
            raise TrackFileError(
                f"{source}: arrays must have equal length ('t' has {n}, '{name}' has "
                f"{arr.shape[0]})"
            )
    if n is None or n < 2:
        raise TrackFileError(f"{source}: need at least 2 samples, found {n or 0}")
    for name, arr in columns.items():
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            i = int(bad[0])
            raise TrackFileError(
                f"{source}: {label(i)}: non-finite value {arr[i]!r} (NaN/inf) in '{name}'"
            )
    t = columns["t"]
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise TrackFileError(
            f"{source}: {label(i)}: time not strictly increasing "
            f"(t={float(t[i])!r} after t={float(t[i - 1])!r})"
        )


def _read_csv(path: Path) -> dict[str, FloatArray]:
    """Parse and validate a track CSV into column arrays (see RecordedTrack.from_csv)."""
    src = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise TrackFileError(f"{src}: file not found") from None
    except IsADirectoryError:
        raise TrackFileError(f"{src}: cannot read file (it is a directory)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TrackFileError(
            f"{src}: cannot read file ({type(exc).__name__}: {_one_line(exc)})"
        ) from None
    if not text.strip():
        raise TrackFileError(f"{src}: file is empty")

    reader = csv.reader(text.splitlines())
    header: list[str] | None = None
    index: dict[str, int] = {}
    values: dict[str, list[float]] = {}
    lines: list[int] = []
    for row in reader:
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = [h.strip() for h in row]
            keys = [h.lower() for h in header]
            for name in _REQUIRED + _OPTIONAL:
                if keys.count(name) > 1:
                    raise TrackFileError(f"{src}: duplicate column '{name}' in header")
                if name in keys:
                    index[name] = keys.index(name)
                elif name in _REQUIRED:
                    raise TrackFileError(
                        f"{src}: missing required column '{name}' "
                        f"(columns found: {', '.join(header)})"
                    )
            values = {name: [] for name in index}
            continue
        r = len(lines) + 1
        where = f"row {r} (line {reader.line_num})"
        for name, j in index.items():
            if j >= len(row):
                raise TrackFileError(
                    f"{src}: {where}: missing value for column '{name}' "
                    f"(row has {len(row)} fields, header has {len(header)})"
                )
            cell = row[j].strip()
            try:
                x = float(cell)
            except ValueError:
                raise TrackFileError(
                    f"{src}: {where}: non-numeric value {cell!r} in column '{name}'"
                ) from None
            if not np.isfinite(x):
                raise TrackFileError(
                    f"{src}: {where}: non-finite value {cell!r} (NaN/inf) in column '{name}'"
                )
            values[name].append(x)
        lines.append(reader.line_num)
    if header is None:  # only comments / blank lines
        raise TrackFileError(f"{src}: file is empty")
    if len(lines) < 2:
        raise TrackFileError(f"{src}: need at least 2 data rows, found {len(lines)}")
    columns = {name: np.asarray(v, dtype=float) for name, v in values.items()}
    _validate(columns, src, lambda i: f"row {i + 1} (line {lines[i]})")
    return columns


class RecordedTrack(TargetMotion):
    """Target motion replayed from time-stamped positions, interpolated piecewise linearly.

    The position is interpolated linearly between samples; the speed and heading are those
    of the constant velocity of the segment containing ``t`` (at a sample time, the segment
    starting there; at the last sample, the last segment). A segment without motion keeps the
    heading of the previous moving segment (or the next one, for leading stationary
    segments). Before the first sample and after the last, the target holds the end
    position with speed 0 and the heading of the nearest segment. The ``down`` coordinate is
    interpolated too, but speed and heading are horizontal (paper §VI model).

    Parameters
    ----------
    t : array_like
        Sample times [s], strictly increasing, at least 2.
    north, east : array_like
        NED positions [m] at the sample times.
    down : array_like, optional
        Down coordinates [m]; ``None`` means ``0.0`` (ground plane).

    Raises
    ------
    TrackFileError
        If the arrays have unequal lengths, fewer than 2 samples, non-finite values, or the
        time is not strictly increasing.
    """

    def __init__(
        self, t: ArrayLike, north: ArrayLike, east: ArrayLike, down: ArrayLike | None = None
    ) -> None:
        cols = {"t": t, "north": north, "east": east}
        if down is not None:
            cols["down"] = down
        arrays: dict[str, FloatArray] = {}
        for name, value in cols.items():
            try:
                arrays[name] = np.asarray(value, dtype=float)
            except (TypeError, ValueError) as exc:
                raise TrackFileError(
                    f"RecordedTrack: non-numeric values in '{name}' ({_one_line(exc)})"
                ) from None
        _validate(arrays, "RecordedTrack", lambda i: f"sample {i}")
        self._t = arrays["t"]
        self._n = arrays["north"]
        self._e = arrays["east"]
        self._d = arrays.get("down", np.zeros_like(self._t))
        h = np.diff(self._t)
        vn, ve = np.diff(self._n) / h, np.diff(self._e) / h
        self._seg_speed = np.hypot(vn, ve)
        self._seg_heading = self._fill_headings(np.arctan2(ve, vn), self._seg_speed > 0.0)

    @staticmethod
    def _fill_headings(heading: FloatArray, moving: np.ndarray) -> FloatArray:
        """Give stationary segments the heading of the previous (else next) moving one."""
        if not moving.any():
            return np.zeros_like(heading)
        idx = np.where(moving, np.arange(heading.size), -1)
        idx = np.maximum.accumulate(idx)
        idx[idx < 0] = int(np.flatnonzero(moving)[0])
        return heading[idx]

    @classmethod
    def from_csv(cls, path: str | PathLike[str]) -> RecordedTrack:
        """Load a track from a CSV file.

        The file needs a header row with columns ``t``, ``north``, ``east`` and optionally
        ``down`` (any order, case-insensitive, surrounding whitespace allowed; other columns
        are ignored). Blank lines and lines starting with ``#`` are skipped.

        Parameters
        ----------
        path : str or os.PathLike
            CSV file path.

        Returns
        -------
        RecordedTrack
            The loaded track.

        Raises
        ------
        TrackFileError
            With a one-line message naming the file and the problem: missing/unreadable
            file, empty file, missing required column, non-numeric or NaN/inf value,
            fewer than 2 rows, time not strictly increasing.
        """
        cols = _read_csv(Path(path))
        return cls(cols["t"], cols["north"], cols["east"], cols.get("down"))

    def trimmed(self, start_s: float) -> RecordedTrack:
        """The part from ``t0 + start_s`` on, re-timed to start at t = 0."""
        keep = self._t >= self._t[0] + start_s - 1e-9
        if keep.sum() < 2:
            raise TrackFileError(f"track: fewer than 2 samples after start_s = {start_s}")
        t = self._t[keep]
        return RecordedTrack(t - t[0], self._n[keep], self._e[keep], self._d[keep])

    @classmethod
    def sample(cls) -> RecordedTrack:
        """The bundled example car track (``data/sample_track.csv``, 0-120 s every 2 s)."""
        ref = resources.files("boresight.target") / "data" / "sample_track.csv"
        with resources.as_file(ref) as p:
            return cls.from_csv(p)

    def to_csv(self, path: str | PathLike[str]) -> None:
        """Write the samples as CSV (``t,north,east,down``) with round-trip precision."""
        data = np.column_stack([self._t, self._n, self._e, self._d])
        np.savetxt(path, data, delimiter=",", header="t,north,east,down", comments="",
                   fmt="%.17g")

    @property
    def t0(self) -> float:
        """Time of the first sample [s]."""
        return float(self._t[0])

    @property
    def t_end(self) -> float:
        """Time of the last sample [s]."""
        return float(self._t[-1])

    @property
    def duration(self) -> float:
        """Recorded time span, last minus first sample time [s]."""
        return float(self._t[-1] - self._t[0])

    def states(self, t: ArrayLike) -> TargetTrack:
        """Target states at the times ``t`` (see :meth:`TargetMotion.states`)."""
        t = as_times(t)
        k = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, self._t.size - 2)
        inside = (t >= self._t[0]) & (t <= self._t[-1])
        return TargetTrack(
            t=t,
            north=np.interp(t, self._t, self._n),
            east=np.interp(t, self._t, self._e),
            down=np.interp(t, self._t, self._d),
            speed=np.where(inside, self._seg_speed[k], 0.0),
            heading=self._seg_heading[k].copy(),
        )
