"""The same cases through a real Dask cluster (``dask scheduler`` + ``dask worker``
subprocesses on 127.0.0.1) give the same summary as the local process pool."""

import csv
import os
import subprocess
import sys

import pytest

pytest.importorskip("distributed")

from boresight.studies.dask_local import local_dask_cluster  # noqa: E402

# columns that depend on wall time, not on the case
WALL = {"wall_time_s", "metrics.wall_time_s", "metrics.replan.median_ms",
        "metrics.replan.p95_ms", "metrics.replan.max_ms"}

STUDY = """\
name: tiny
base: sine
grid:
  camera.elevation_deg: [60, 90, 120]
seeds: 2
random_initial:
  initial.heading_deg: {low: -30, high: 30}
overrides: ["duration_s=5"]
figures: [placement]
"""


@pytest.fixture(scope="module")
def dask_address():
    """A real scheduler and two worker processes; stopped in the finalizer, even on failure."""
    with local_dask_cluster(n_workers=2, timeout_s=90) as address:
        yield address


def sweep_cli(*args):
    env = {**os.environ, "COLUMNS": "120"}
    return subprocess.run([sys.executable, "-m", "boresight.cli_sweep", *args],
                          capture_output=True, text=True, env=env, timeout=240)


def rows(out):
    with open(out / "summary.csv", newline="") as fh:
        return [{k: v for k, v in r.items() if k not in WALL} for r in csv.DictReader(fh)]


def test_dask_sweep_equals_local_pool(tmp_path, dask_address):
    study = tmp_path / "tiny.yaml"
    study.write_text(STUDY)
    r = sweep_cli(str(study), "--out", str(tmp_path / "dask"), "--scheduler", dask_address)
    assert r.returncode == 0, r.stderr
    assert f"dask ({dask_address})" in r.stderr
    r = sweep_cli(str(study), "--out", str(tmp_path / "local"), "--workers", "2")
    assert r.returncode == 0, r.stderr
    a, b = rows(tmp_path / "dask"), rows(tmp_path / "local")
    assert len(a) == 6 and all(x["status"] == "ok" for x in a)
    assert a == b  # every metric that does not depend on wall time, bit for bit
    assert len({x["metrics.fraction_in_view"] for x in a}) > 1  # the cases really differ
    # both wrote the figure from their own records
    assert (tmp_path / "dask" / "figures" / "placement.png").exists()
    # rerunning through Dask reuses everything
    r = sweep_cli(str(study), "--out", str(tmp_path / "dask"), "--scheduler", dask_address)
    assert r.returncode == 0 and "6 (6 reused, 0 run now)" in r.stdout + r.stderr
