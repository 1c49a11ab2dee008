"""``boresight estimators``: bad input and failed runs end in one ``error:`` line and an exit
status, never a traceback, and nothing is written."""

import json
import os
import signal
import subprocess
import time

import pytest
from clitools import BORESIGHT, cli, one_error_line, snapshot

QUICK = ["side-orbit", "--seeds", "1", "-j", "1", "--set", "duration_s=3"]








def test_estimator_folder_is_marked_and_replaced_by_a_rerun(tmp_path):
    out = tmp_path / "est"
    for _ in range(2):
        r = cli("estimators", *QUICK, "--out", out)
        assert r.returncode == 0, r.stderr
    assert (out / ".boresight").read_text() == "boresight estimators\n"
    assert json.loads((out / "table.json").read_text())["seeds"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["est"]


@pytest.mark.parametrize("where", ["user folder", "file", "under a file", "run folder"])
def test_estimators_out_must_be_an_estimator_folder(tmp_path, where):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me\n")
    (tmp_path / "afile").write_text("keep me\n")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / ".boresight").write_text("boresight run\n")
    out = {"user folder": tmp_path / "mine", "file": tmp_path / "afile",
           "under a file": tmp_path / "afile" / "sub", "run folder": tmp_path / "run"}[where]
    before = snapshot(tmp_path)
    t0 = time.monotonic()
    r = cli("estimators", *QUICK, "--out", out)
    assert r.returncode == 2
    assert str(out) in one_error_line(r)
    assert snapshot(tmp_path) == before
    assert time.monotonic() - t0 < 60  # refused before the runs, not after


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_run_that_fails_when_built_exits_1_with_one_line(tmp_path, workers):
    # valid settings, but the agile target cannot start above its top speed
    sc = tmp_path / "fast.yaml"
    sc.write_text("name: fast\nduration_s: 5\n"
                  "target: {kind: agile, speed_mps: 20, speed_max_mps: 15}\n")
    out = tmp_path / "est"
    r = cli("estimators", sc, "--seeds", "2", "-j", workers, "--out", out)
    assert r.returncode == 1
    line = one_error_line(r)
    assert "speed 20" in line and "nothing written" in line
    assert "EKF seed" in line or "UKF seed" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fast.yaml"]


def test_a_scenario_too_short_for_one_camera_frame_is_bad_input(tmp_path):
    out = tmp_path / "est"
    r = cli("estimators", "side-orbit", "--seeds", "1", "-j", "1", "--set", "duration_s=0.001",
            "--out", out)
    assert r.returncode == 2
    assert "duration_s" in one_error_line(r)
    assert list(tmp_path.iterdir()) == []


def _children(pid):
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as fh:
            return fh.read().split()
    except OSError:
        return []


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs /proc")
def test_ctrl_c_during_the_runs_stops_cleanly(tmp_path):
    out = tmp_path / "est"
    env = {**os.environ, "COLUMNS": "120"}
    proc = subprocess.Popen([*BORESIGHT, "estimators", "side-orbit", "--seeds", "4", "-j", "2",
                             "--set", "duration_s=600", "--out", str(out)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(_children(proc.pid)) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the workers did not start"
            time.sleep(0.05)
        time.sleep(1.0)
        os.killpg(proc.pid, signal.SIGINT)  # the whole group, as a terminal's Ctrl-C does
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err == "error: interrupted, nothing written\n"
    assert list(tmp_path.iterdir()) == []


def test_unknown_filter_is_bad_input_named_in_one_line(tmp_path):
    r = cli("estimators", *QUICK, "--filters", "ukf,pf", "--out", tmp_path / "est")
    assert r.returncode == 2
    line = one_error_line(r)
    assert "--filters" in line and "'pf'" in line
    assert list(tmp_path.iterdir()) == []
    r = cli("estimators", *QUICK, "--set", "sensor.profile=great", "--out", tmp_path / "est")
    assert r.returncode == 2 and "sensor.profile" in one_error_line(r)


def test_the_comparison_reports_every_filter_and_the_per_step_consistency(tmp_path):
    out = tmp_path / "est"
    r = cli("estimators", *QUICK, "--filters", "imm,truth", "--set", "sensor.profile=typical",
            "--out", out)
    assert r.returncode == 0, r.stderr
    table = json.loads((out / "table.json").read_text())
    assert table["sensor"]["profile"] == "typical" and table["sensor"]["sigma_px"] == 3.0
    imm, truth = table["rows"]
    assert (imm["filter"], truth["filter"]) == ("IMM", "TRUTH")
    assert 0.0 <= imm["nees_time_fraction_in_bounds"] <= 1.0
    assert imm["nees_time_fraction_in_bounds"] + imm["nees_time_fraction_below"] + \
        imm["nees_time_fraction_above"] == pytest.approx(1.0)
    phases = imm["nees_by_phase"]                 # where the NEES sits, by what the target does
    assert set(phases) <= {"cruise", "turning", "speed change", "stopped"} and phases
    assert sum(p["share"] for p in phases.values()) == pytest.approx(1.0)
    assert all(p["mean"] > 0.0 and p["median"] > 0.0 for p in phases.values())
    assert imm["fraction_in_view_minus_truth"] == pytest.approx(
        imm["fraction_in_view_mean"] - truth["fraction_in_view_mean"])
    assert "nees_mean" not in truth
    assert (out / "fig5.png").stat().st_size > 0
    assert "IMM" in r.stdout and "steps" in r.stdout
