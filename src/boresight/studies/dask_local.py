"""A throwaway Dask cluster on this machine: real ``dask scheduler`` and ``dask worker``
subprocesses on 127.0.0.1, torn down on exit (used by the tests and ``benchmarks/sweep.py``;
handy to try ``boresight sweep --scheduler`` without a cluster)::

    with local_dask_cluster(n_workers=2) as address:
        run_sweep(study, out, scheduler=address)
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

__all__ = ["local_dask_cluster", "free_port"]


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def _dask_command() -> list[str]:
    exe = Path(sys.executable).with_name("dask")
    if exe.exists():
        return [str(exe)]
    return [sys.executable, "-m", "dask"]  # pragma: no cover


def _stop(proc: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """SIGTERM the process group we started (the nanny and its worker), then SIGKILL."""
    if proc.poll() is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=timeout_s)


def _tail(path: Path) -> str:
    try:
        return " | ".join(path.read_text(errors="replace").strip().splitlines()[-5:])
    except OSError:
        return ""


@contextlib.contextmanager
def local_dask_cluster(n_workers: int = 2, nthreads: int = 1, host: str = "127.0.0.1",
                       timeout_s: float = 60.0) -> Iterator[str]:
    """Start a scheduler and ``n_workers`` single-threaded worker processes; yield the address.

    Everything started here is stopped on exit, also when the block raises.
    """
    from distributed import Client

    port = free_port(host)
    address = f"tcp://{host}:{port}"
    procs: list[subprocess.Popen] = []
    logs = Path(tempfile.mkdtemp(prefix="boresight-dask-"))
    try:
        with open(logs / "scheduler.log", "w") as log:
            procs.append(subprocess.Popen(
                [*_dask_command(), "scheduler", "--host", host, "--port", str(port),
                 "--no-dashboard"], stdout=log, stderr=subprocess.STDOUT,
                start_new_session=True))
        with open(logs / "worker.log", "w") as log:
            procs.append(subprocess.Popen(
                [*_dask_command(), "worker", address, "--nworkers", str(n_workers),
                 "--nthreads", str(nthreads), "--host", host, "--no-dashboard",
                 "--death-timeout", str(int(timeout_s))], stdout=log,
                stderr=subprocess.STDOUT, start_new_session=True))
        deadline = time.monotonic() + timeout_s
        while True:
            for p, name in zip(procs, ("scheduler", "worker"), strict=True):
                if p.poll() is not None:
                    raise RuntimeError(f"dask {name} exited with {p.returncode}: "
                                       f"{_tail(logs / f'{name}.log')}")
            try:
                with Client(address, timeout=5, set_as_default=False) as client:
                    client.wait_for_workers(n_workers, timeout=max(1.0, deadline -
                                                                  time.monotonic()))
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"dask cluster at {address} did not start in "
                                       f"{timeout_s:.0f} s: {_tail(logs / 'worker.log')}") from None
                time.sleep(0.2)
        yield address
    finally:
        for p in reversed(procs):
            _stop(p)
        for f in logs.iterdir():
            f.unlink()
        logs.rmdir()
