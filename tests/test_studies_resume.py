"""Killing a sweep midway (Ctrl-C or SIGKILL) loses nothing finished; a rerun does only the
rest."""

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

STUDY = """\
name: resume
base: straight
grid:
  camera.elevation_deg: {start: 40, stop: 110, step: 10}
overrides: ["duration_s=10"]
"""


def start(study, out):
    env = {**os.environ, "COLUMNS": "120"}
    return subprocess.Popen([sys.executable, "-m", "boresight.cli_sweep", str(study), "--out",
                             str(out), "--workers", "1", "--no-figures"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def finished(out):
    """The recorded cases (a case folder still being written is a hidden temporary one, whose
    ``result.json`` comes last and which an interrupted sweep removes: not counted)."""
    root = out / "cases"
    return {p.parent.name: p.stat().st_mtime_ns for p in root.glob("*/result.json")
            if not p.parent.name.startswith(".")} if root.exists() else {}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["sigint", "sigkill"])
def test_killed_sweep_resumes_without_redoing_finished_cases(tmp_path, sig):
    study = tmp_path / "resume.yaml"
    study.write_text(STUDY)
    out = tmp_path / "out"
    proc = start(study, out)
    try:
        deadline = time.monotonic() + 120
        while len(finished(out)) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no case finished"
            time.sleep(0.02)
        os.killpg(proc.pid, sig)  # the whole group, as a terminal's Ctrl-C does
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    before = finished(out)
    assert 2 <= len(before) < 8, "the sweep was not stopped midway"
    if sig == signal.SIGINT:
        assert proc.returncode == 130, err
        assert "interrupted" in err
        with open(out / "summary.csv", newline="") as fh:
            status = [r["status"] for r in csv.DictReader(fh)]
        assert status.count("ok") == len(before) and status.count("pending") == 8 - len(before)
    else:
        assert proc.returncode == -signal.SIGKILL

    again = start(study, out)
    _, err = again.communicate(timeout=120)
    assert again.returncode == 0, err
    assert f"8 ({len(before)} reused, {8 - len(before)} run now)" in err
    after = finished(out)
    assert len(after) == 8
    assert {k: after[k] for k in before} == before  # finished cases were not written again
    assert not [p for p in (out / "cases").iterdir() if p.name.startswith(".")]
    with open(out / "summary.csv", newline="") as fh:
        assert [r["status"] for r in csv.DictReader(fh)] == ["ok"] * 8
