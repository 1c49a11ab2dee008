import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

BORESIGHT = [sys.executable, "-m", "boresight.cli"]


def cli(*args, cwd=None):
    env = {**os.environ, "COLUMNS": "120"}
    return subprocess.run([*BORESIGHT, *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=300)


def test_run_writes_complete_run_folder(tmp_path):
    out = tmp_path / "run"
    r = cli("run", "straight", "--out", str(out), "--set", "duration_s=20")
    assert r.returncode == 0, r.stderr
    names = {p.name for p in out.iterdir()}
    assert {"metrics.json", "timeseries.csv", "scenario.yaml", "replans.json", "overview.png",
            "trajectory_3d.png", "top_view.png", "xi.png", "roll.png",
            "ground_distance.png"} <= names
    m = json.loads((out / "metrics.json").read_text())
    for key in ["scenario", "duration_s", "fraction_in_view", "replan", "ground_distance_m",
                "envelope_violations", "boresight_version"]:
        assert key in m
    assert set(m["replan"]) >= {"count", "median_ms", "p95_ms", "max_ms", "failures"}
    assert m["duration_s"] == pytest.approx(20.0)
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["t_s", "pn_m", "pe_m", "pd_m"] and "xi_rad" in header
    rows = (out / "timeseries.csv").read_text().splitlines()[1:]
    assert len(rows) == 1001
    # the copied scenario is the resolved one and runs again
    assert "duration_s: 20" in (out / "scenario.yaml").read_text()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp leftovers
    # the report names the result and links only figures that exist
    import re
    from html.parser import HTMLParser

    page = (out / "report.html").read_text()
    HTMLParser().feed(page)
    assert f"{100 * m['fraction_in_view']:.1f} % of 20 s" in page
    srcs = re.findall(r"<img src='([^']+)'", page)
    assert "overview.png" in srcs and all((out / s).exists() for s in srcs)


def test_json_prints_only_metrics(tmp_path):
    r = cli("run", "side-orbit", "--json", "--no-figures", "--out", str(tmp_path / "o"),
            "--set", "duration_s=10")
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout)
    assert m["scenario"] == "side-orbit" and 0 <= m["fraction_in_view"] <= 1


def test_rerun_replaces_folder_atomically(tmp_path):
    out = tmp_path / "o"
    assert cli("run", "straight", "--no-figures", "--out", str(out), "--set",
               "duration_s=5").returncode == 0
    assert cli("run", "straight", "--no-figures", "--out", str(out), "--set",
               "duration_s=6").returncode == 0
    assert json.loads((out / "metrics.json").read_text())["duration_s"] == pytest.approx(6)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


@pytest.mark.parametrize("args,needle", [
    (["--set", "camera.fov_deg=500"], "camera.fov_deg"),
    (["--set", "target.kind=hover"], "target"),
    (["--set", "bogus=1"], "bogus"),
    (["--set", "duration_s=abc"], "duration_s"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, args, needle):
    out = tmp_path / "never"
    r = cli("run", "straight", "--out", str(out), *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_file_exits_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ncamera: {elevation_deg: -5}\n")
    r = cli("run", str(bad), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "camera.elevation_deg" in r.stderr
    r = cli("run", str(tmp_path / "missing.yaml"))
    assert r.returncode == 2 and "no such file" in r.stderr


def test_scenarios_lists_builtins():
    r = cli("scenarios")
    assert r.returncode == 0
    for name in ["straight", "sine", "side-orbit"]:
        assert name in r.stdout


def test_help_is_quick_and_lists_commands():
    r = cli("--help")
    assert r.returncode == 0 and "run" in r.stdout and "scenarios" in r.stdout
    # the CLI module must not import the heavy packages at import time
    code = ("import sys, boresight.cli; "
            "print(any(m in sys.modules for m in ('casadi', 'matplotlib', 'scipy')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.strip() == "False"


def test_default_run_without_argument(tmp_path):
    r = cli("run", "--no-figures", "--set", "duration_s=3", "--set", "planner.mpc.jit=false",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    m = json.loads((Path(tmp_path) / "runs" / "paper-sine" / "metrics.json").read_text())
    assert m["planner"] == "mpc" and m["estimation"]["kind"] == "ukf"


def test_estimators_command_writes_table(tmp_path):
    out = tmp_path / "est"
    r = cli("estimators", "side-orbit", "--seeds", "2", "--out", str(out), "--set",
            "duration_s=15", "-j", "1")
    assert r.returncode == 0, r.stderr
    table = json.loads((out / "table.json").read_text())
    assert [row["filter"] for row in table["rows"]] == ["EKF", "UKF"]
    for row in table["rows"]:
        assert row["seeds"] == 2
        assert 0 <= row["avg_n (m)"] < 20 and row["std_psi (deg)"] >= 0
        lo, hi = row["nees_bounds_95"]
        assert lo < 4 < hi
    assert (out / "fig5.png").stat().st_size > 10_000
    assert (out / "table.csv").read_text().startswith("filter,seeds,avg_n (m)")
    assert "EKF" in r.stdout and "UKF" in r.stdout


def test_mpc_scenario_runs_and_records_the_dynamic_horizon(tmp_path):
    out = tmp_path / "mpc"
    r = cli("run", "paper-straight", "--no-figures", "--out", str(out), "--set",
            "duration_s=6", "--set", "planner.mpc.jit=false", "--set", "estimator.kind=truth")
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["planner"] == "mpc" and m["replan"]["count"] == 6
    import numpy as np

    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    h = data["horizon_s"]
    assert np.all(np.isfinite(h)) and np.all((h >= 12 - 1e-9) & (h <= 20 + 1e-9))
    replans = json.loads((out / "replans.json").read_text())
    assert [rp["horizon_s"] for rp in replans] == pytest.approx(
        [h[int(round(rp["t"] / 0.02))] for rp in replans])
