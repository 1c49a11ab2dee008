"""Run a study: one code path builds and records the cases; only the executor differs.

Executors: a local process pool (default, ``workers`` processes), a Dask distributed cluster
(``scheduler="tcp://host:port"``, dask imported only then), or in-process (``workers=0``, for
debugging). Each executor maps :func:`~boresight.studies.execute.execute_case` over the cases
and yields the outcomes as they finish; the parent writes each one atomically.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterator
from concurrent.futures import CancelledError, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from boresight.studies.cases import Case, expand_cases
from boresight.studies.execute import execute_case
from boresight.studies.spec import Study
from boresight.studies.store import (
    check_sweep_folder,
    finished_ids,
    mark_sweep_folder,
    remove_stale,
    summary_rows,
    write_case,
    write_summary,
    write_text_atomic,
)

__all__ = ["SweepError", "SweepReport", "run_sweep", "LocalPool", "DaskExecutor", "InProcess",
           "make_executor"]

Outcome = tuple[dict[str, Any], Any]
#: (case, outcome or None, executor error or None)
Completion = tuple[Case, Outcome | None, BaseException | None]
Progress = Callable[[str, dict[str, Any]], None]


class SweepError(RuntimeError):
    """The sweep cannot run (folder locked, scheduler unreachable, ...); one line."""


@dataclass
class SweepReport:
    """What a sweep did. ``lost`` cases hit an executor error (a worker died) and were not
    recorded: a rerun runs them again."""

    out: Path
    total: int
    skipped: int = 0
    ran: int = 0
    lost: int = 0
    interrupted: bool = False
    counts: dict[str, int] = field(default_factory=dict)   # status -> cases, over all cases
    written: list[Path] = field(default_factory=list)      # summary files and figures
    lost_errors: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def complete(self) -> bool:
        return self.counts.get("pending", 0) == 0 and not self.interrupted


# --- executors -------------------------------------------------------------------------------
def _ignore_sigint() -> None:  # pragma: no cover - runs in the worker processes
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class InProcess:
    """Run the cases one after the other in this process."""

    name = "in-process"

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def map(self, fn: Callable[[Case], Outcome], cases: list[Case]) -> Iterator[Completion]:
        for c in cases:
            yield c, fn(c), None

    def cancel(self) -> None:
        return None


class LocalPool:
    """A ``ProcessPoolExecutor`` of ``workers`` spawned processes (they ignore SIGINT; the
    parent cancels and stops them on Ctrl-C)."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, workers or os.cpu_count() or 1)
        self.name = f"local pool ({self.workers} worker{'s' * (self.workers > 1)})"
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> LocalPool:
        self._pool = ProcessPoolExecutor(max_workers=self.workers, initializer=_ignore_sigint,
                                         mp_context=multiprocessing.get_context("spawn"))
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)

    def map(self, fn: Callable[[Case], Outcome], cases: list[Case]) -> Iterator[Completion]:
        assert self._pool is not None
        futures = {self._pool.submit(fn, c): c for c in cases}
        for fut in as_completed(futures):
            try:
                yield futures[fut], fut.result(), None
            except (Exception, CancelledError) as exc:  # noqa: BLE001 - e.g. BrokenProcessPool
                yield futures[fut], None, exc

    def cancel(self) -> None:
        if self._pool is None:
            return
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:  # the running cases are abandoned, not recorded
            with contextlib.suppress(Exception):
                p.terminate()


class DaskExecutor:
    """The cases as futures on a running Dask distributed scheduler."""

    def __init__(self, address: str, connect_timeout_s: float = 10.0,
                 worker_timeout_s: float = 30.0) -> None:
        self.address = address
        self.name = f"dask ({address})"
        self._timeouts = (connect_timeout_s, worker_timeout_s)
        self._client: Any = None
        self._futures: list[Any] = []

    def __enter__(self) -> DaskExecutor:
        try:
            from distributed import Client
        except ImportError:
            raise SweepError("--scheduler needs Dask: pip install 'boresight[dask]'") from None
        _check_address(self.address)
        try:
            self._client = Client(self.address, timeout=self._timeouts[0],
                                  set_as_default=False)
        except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError, ...
            raise SweepError(f"cannot reach the Dask scheduler at {self.address!r}: "
                             f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
        try:
            self._client.wait_for_workers(1, timeout=self._timeouts[1])
        except Exception:  # noqa: BLE001
            self._client.close()
            raise SweepError(f"the Dask scheduler at {self.address!r} has no workers "
                             f"(waited {self._timeouts[1]:.0f} s)") from None
        return self

    def __exit__(self, *exc: object) -> None:
        if self._client is not None:
            with contextlib.suppress(Exception):
                self._client.close()

    def map(self, fn: Callable[[Case], Outcome], cases: list[Case]) -> Iterator[Completion]:
        from distributed import as_completed as dask_completed

        self._futures = self._client.map(fn, cases, pure=False)
        by_key = {f.key: c for f, c in zip(self._futures, cases, strict=True)}
        for fut in dask_completed(self._futures, loop=self._client.loop):
            case = by_key[fut.key]
            if fut.status == "finished":
                yield case, fut.result(), None
            else:
                yield case, None, fut.exception() or CancelledError(fut.status)
            fut.release()

    def cancel(self) -> None:
        if self._client is not None and self._futures:
            with contextlib.suppress(Exception):
                self._client.cancel(self._futures)


def _check_address(address: str) -> None:
    """``HOST:PORT`` or ``SCHEME://HOST:PORT`` (a port 1-65535), checked before Dask sees it
    (a client that fails on a malformed address lingers and times out at exit)."""
    scheme, sep, rest = address.rpartition("://")
    host, colon, port = rest.rpartition(":")
    if (sep and scheme not in ("tcp", "tls", "ws", "wss", "ucx")) or not colon or not host \
            or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise SweepError(f"the Dask scheduler address {address!r} is not HOST:PORT or "
                         "tcp://HOST:PORT (a port 1-65535), e.g. tcp://127.0.0.1:8786")


def make_executor(workers: int | None = None, scheduler: str | None = None):
    """Dask when ``scheduler`` is given, in-process for ``workers == 0``, else a local pool."""
    if scheduler:
        return DaskExecutor(scheduler)
    if workers == 0:
        return InProcess()
    return LocalPool(workers)


# --- the sweep -------------------------------------------------------------------------------
@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    """One sweep at a time per folder (the lock dies with the process)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: no locking
        yield
        return
    fh = open(out / ".sweep.lock", "a+")  # noqa: SIM115 - held for the whole sweep
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise SweepError(f"another sweep is writing to {str(out)!r}") from None
        yield
    finally:
        fh.close()


def run_sweep(study: Study, out: Path, *, workers: int | None = None,
              scheduler: str | None = None, executor: Any = None, figures: bool = True,
              retry_failed: bool = False, cases: list[Case] | None = None,
              progress: Progress | None = None) -> SweepReport:
    """Run every case of ``study`` not yet recorded under ``out`` and rebuild the summary.

    Parameters
    ----------
    workers, scheduler : choose the executor (see :func:`make_executor`) unless ``executor``
        is given.
    figures : write the study's figures (only when every case has a result).
    retry_failed : run again cases recorded as failed or invalid.
    cases : the cases to run (default: ``expand_cases(study)``).
    progress : called as ``progress(event, info)`` with events ``start`` (total, skipped,
        executor), ``case`` (case_id, status, wall_time_s) and ``lost`` (case_id, error).

    A KeyboardInterrupt stops the sweep: running cases are abandoned (not recorded), the summary
    is still written and the report says ``interrupted``.

    Raises :class:`~boresight.io.OutputFolderError` (nothing written) when ``out`` exists and is
    not a sweep folder (see :func:`~boresight.studies.store.check_sweep_folder`).
    """
    wall0 = time.perf_counter()
    out = Path(out)
    check_sweep_folder(out, study.name)
    cases = expand_cases(study) if cases is None else cases
    report = SweepReport(out=out, total=len(cases))
    notify = progress or (lambda event, info: None)
    ex = executor if executor is not None else make_executor(workers, scheduler)
    # the executor (a Dask scheduler may be unreachable) before anything is written
    with ex if any(c.valid for c in cases) else contextlib.nullcontext():
        out.mkdir(parents=True, exist_ok=True)
        _sweep_into(study, out, cases, ex, figures, retry_failed, report, notify)
    report.wall_time_s = time.perf_counter() - wall0
    return report


def _sweep_into(study: Study, out: Path, cases: list[Case], ex: Any, figures: bool,
                retry_failed: bool, report: SweepReport, notify: Progress) -> None:
    """:func:`run_sweep` once its executor is up: record the cases, then the summary."""
    with _locked(out):
        mark_sweep_folder(out)
        remove_stale(out)
        write_text_atomic(out / "study.yaml", study.to_yaml())
        done = finished_ids(out, cases, retry_failed=retry_failed)
        todo = [c for c in cases if c.case_id not in done]
        report.skipped = len(cases) - len(todo)
        runnable = [c for c in todo if c.valid]
        notify("start", {"total": len(cases), "skipped": report.skipped,
                         "executor": getattr(ex, "name", type(ex).__name__)})
        try:
            for c in todo:
                if not c.valid:  # recorded at once, nothing to run
                    _record(out, c, execute_case(c), report, notify)
            try:
                for case, outcome, err in (ex.map(execute_case, runnable) if runnable
                                           else ()):
                    if err is not None:
                        report.lost += 1
                        msg = f"{type(err).__name__}: {err}"
                        report.lost_errors.append(msg)
                        notify("lost", {"case_id": case.case_id, "error": msg})
                    else:
                        _record(out, case, outcome, report, notify)
            except BaseException:
                ex.cancel()
                raise
        except KeyboardInterrupt:
            report.interrupted = True
        rows = summary_rows(cases, out)
        report.counts = {s: sum(r["status"] == s for r in rows)
                         for s in ("ok", "failed", "invalid", "pending")}
        report.written = write_summary(out, rows)
        if figures and study.figures and report.complete:
            from boresight.studies.figures import study_figures

            report.written += study_figures(study, cases, out)
        from boresight.studies.pages import write_sweep_report

        report.written.append(write_sweep_report(
            out, study.name, rows,
            [*study.grid, *(["variant"] if study.variants else []), *study.random_initial]))


def _record(out: Path, case: Case, outcome: Outcome, report: SweepReport,
            notify: Progress) -> None:
    result, trajectory = outcome
    write_case(out, case, result, trajectory)
    report.ran += 1
    notify("case", {"case_id": case.case_id, "status": result["status"],
                    "wall_time_s": result.get("wall_time_s")})
