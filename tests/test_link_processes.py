"""``boresight vehicle`` and ``boresight fly`` as two real processes on 127.0.0.1, talking
MAVLink 2 over UDP: the vehicle's run folder against the in-process ``boresight run`` of the same
scenario, with a clean link, with loss and latency, through an outage, and across a companion
killed and restarted mid-run. The vehicle runs 3 times faster than real time."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import time

import pytest
from clitools import BORESIGHT, cli, one_error_line
from optional import need

need("pymavlink", "mavlink")

SCENARIO = ["side-orbit", "--set", "duration_s=30"]
RATE = "3"
_REFERENCE = {}


def _port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env():
    return {**os.environ, "COLUMNS": "120"}


def _start(args, err_path):
    return subprocess.Popen([*BORESIGHT, *args], stdout=subprocess.DEVNULL,
                            stderr=open(err_path, "w"), env=_env())


def _vehicle(tmp, port, *extra, scenario=SCENARIO):
    return _start(["vehicle", *scenario, "--mavlink", f"udpin:127.0.0.1:{port}", "--out",
                   str(tmp / "vehicle"), "--rate", RATE, "--no-figures", "--wait", "90",
                   *extra], tmp / "vehicle.err")


def _fly(tmp, port, name="flight", scenario=SCENARIO):
    return _start(["fly", *scenario, "--mavlink", f"udpout:127.0.0.1:{port}", "--out",
                   str(tmp / name), "--connect-timeout", "90"], tmp / f"{name}.err")


def _wait(p, what, timeout=240):
    try:
        return p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        pytest.fail(f"{what} did not finish within {timeout} s")


def _pair(tmp, *vehicle_args, scenario=SCENARIO):
    port = _port()
    v = _vehicle(tmp, port, *vehicle_args, scenario=scenario)
    f = _fly(tmp, port, scenario=scenario)
    rv, rf = _wait(v, "the vehicle"), _wait(f, "the companion")
    errs = (tmp / "vehicle.err").read_text() + (tmp / "flight.err").read_text()
    assert (rv, rf) == (0, 0), errs
    assert "Traceback" not in errs
    return _read(tmp / "vehicle"), json.loads((tmp / "flight" / "link.json").read_text())


def _read(folder):
    return (json.loads((folder / "metrics.json").read_text()),
            json.loads((folder / "link.json").read_text()))


def _in_process():
    if not _REFERENCE:
        from boresight.pipeline import run_scenario

        _REFERENCE.update(run_scenario("side-orbit", ["duration_s=30"]).metrics)
    return _REFERENCE


def test_over_a_clean_link_the_run_is_the_in_process_run(tmp_path):
    (m, link), flight = _pair(tmp_path)
    ref = _in_process()
    assert m["duration_s"] == ref["duration_s"] == 30.0
    assert abs(m["fraction_in_view"] - ref["fraction_in_view"]) <= 0.02
    assert m["envelope_ok"] and ref["envelope_ok"]
    assert link["offboard_fraction"] == 1.0 and link["failsafe"] == []
    # every plant step of the vehicle had a setpoint; the companion streamed >= 20 Hz in the
    # vehicle's clock, and fast (the state it answered was a step old or less on the wire)
    assert link["setpoints"]["received_rate_hz"] >= 45.0
    s = flight["setpoints"]
    assert s["rate_autopilot_clock_hz"] >= 20.0
    assert s["state_age_ms"]["median"] < 20.0
    assert flight["timesync"]["rate"] == pytest.approx(float(RATE), rel=0.01)
    assert flight["ended"] == "the vehicle ended the run" and flight["replans"]["count"] == 30
    # the vehicle's run folder is a run folder (the report reads it), and says what flew it
    assert (tmp_path / "vehicle" / "report.html").is_file()
    assert m["estimation"] == {"kind": "ukf", "recorded": False}


AERO_WIND = ["plant.kind=aerosonde", "aircraft.envelope.airspeed_min_mps=20",
             "aircraft.envelope.alpha_max_deg=15", "initial.airspeed_mps=22",
             "planner.baseline.airspeed_mps=22", "wind.speed_mps=4", "wind.from_deg=270"]


def test_the_aerosonde_in_wind_flies_the_companions_throttle(tmp_path):
    """The airframe with surfaces: the companion closes the speed loop (thrust = throttle)
    and plans in the autopilot's wind estimate (WIND_COV)."""
    sets = [a for kv in AERO_WIND for a in ("--set", kv)]
    (m, link), flight = _pair(tmp_path, scenario=[*SCENARIO, *sets])
    from boresight.pipeline import run_scenario

    ref = run_scenario("side-orbit", ["duration_s=30", *AERO_WIND]).metrics
    assert m["plant"] == "aerosonde" and m["wind"]["speed_mps"] == 4.0
    assert abs(m["fraction_in_view"] - ref["fraction_in_view"]) <= 0.02
    # the guidance overbanks this airframe in process too; over the link by no more
    for k, v in m["envelope_violations"].items():
        assert v <= ref["envelope_violations"][k] + 0.5, k
    assert m["tracking"]["airspeed_rms_mps"] is None      # a throttle, not an airspeed
    assert m["tracking"]["roll_rms_deg"] < ref["tracking"]["roll_rms_deg"] + 1.0
    assert link["offboard_fraction"] == 1.0
    assert flight["messages"]["WIND_COV"] > 100


def test_with_loss_and_latency_the_run_stays_close(tmp_path):
    # ArduPilot's semantics, ATTITUDE_QUATERNION and GLOBAL_POSITION_INT on this one
    (m, link), flight = _pair(tmp_path, "--loss", "0.1", "--latency-ms", "50", "--autopilot",
                              "ardupilot", "--quaternion", "--global-position")
    ref = _in_process()
    assert abs(m["fraction_in_view"] - ref["fraction_in_view"]) <= 0.05
    assert m["envelope_ok"]
    for way in ("to_vehicle", "from_vehicle"):
        s = link["link"][way]
        assert 0.07 < s["lost"] / s["messages"] < 0.13
    # the latency is in both ways: a state is 50 ms old when the companion answers it, a
    # setpoint 50 ms old when the vehicle flies it (both in the vehicle's clock)
    assert flight["setpoints"]["state_age_ms"]["median"] >= 50.0
    assert link["setpoints"]["age_ms"]["median"] >= 50.0
    assert flight["autopilot"] == "ardupilot"
    assert flight["messages"].get("GLOBAL_POSITION_INT", 0) > 1000
    assert flight["messages"].get("ATTITUDE_QUATERNION", 0) > 1000
    assert "LOCAL_POSITION_NED" not in flight["messages"]


def test_through_an_outage_the_vehicle_loiters_and_the_target_is_found_again(tmp_path):
    (m, link), flight = _pair(tmp_path, "--link-down", "10:13")
    fs = link["failsafe"]
    assert len(fs) == 1
    assert 10.0 <= fs[0]["engaged_at_s"] <= 10.5          # within the 0.5 s timeout
    assert fs[0]["released_at_s"] > 13.0                  # offboard again after the link came
    assert fs[0]["released_at_s"] < 16.0
    assert link["link"]["to_vehicle"]["lost_in_outage"] > 0
    # the target was lost while the vehicle loitered and seen again after the link returned
    losses = m["reacquisition"]["losses"]
    back = [d for d in losses if 10.0 <= d["lost_at_s"] <= 13.0]
    assert back and back[0]["reacquired_at_s"] is not None
    assert back[0]["reacquired_at_s"] > 13.0
    assert m["envelope_ok"]
    assert any(e.get("mode") == "LOITER" for e in flight["events"])   # what the companion saw


def test_a_companion_killed_and_restarted_mid_run(tmp_path):
    port = _port()
    v, f = _vehicle(tmp_path, port), _fly(tmp_path, port)
    deadline = time.time() + 120
    while "run started" not in (tmp_path / "vehicle.err").read_text():
        assert time.time() < deadline and v.poll() is None, (tmp_path / "vehicle.err").read_text()
        time.sleep(0.1)
    time.sleep(2.5)                                   # about 7.5 s into the run
    f.send_signal(signal.SIGKILL)
    f.wait()
    time.sleep(1.0)
    f2 = _fly(tmp_path, port, "flight2")
    assert _wait(v, "the vehicle") == 0, (tmp_path / "vehicle.err").read_text()
    assert _wait(f2, "the second companion") == 0, (tmp_path / "flight2.err").read_text()
    assert not (tmp_path / "flight").exists()         # the killed one left nothing half-written
    m, link = _read(tmp_path / "vehicle")
    assert m["duration_s"] == 30.0 and m["envelope_ok"]
    fs = link["failsafe"]
    assert len(fs) == 1 and 5.0 < fs[0]["engaged_at_s"] < 15.0
    assert fs[0]["released_at_s"] is not None        # the new companion took over
    assert link["offboard_fraction"] > 0.4
    assert link["link"]["peers"] == 2
    flight2 = json.loads((tmp_path / "flight2" / "link.json").read_text())
    assert flight2["setpoints"]["sent"] > 100 and flight2["ended"] == "the vehicle ended the run"


def test_link_commands_refuse_bad_input_in_one_line(tmp_path):
    r = cli("fly", *SCENARIO, "--mavlink", "carrier-pigeon:1", "--out", tmp_path / "f")
    assert r.returncode == 2 and "connection string" in one_error_line(r)
    r = cli("vehicle", *SCENARIO, "--link-down", "5:3", "--out", tmp_path / "v")
    assert r.returncode == 2 and "--link-down" in one_error_line(r)
    r = cli("fly", "side-orbit", "--set", "estimator.kind=truth", "--out", tmp_path / "f")
    assert r.returncode == 2 and "estimator.kind truth" in one_error_line(r)
    r = cli("fly", "side-orbit", "--set", "planner.belief=truth", "--out", tmp_path / "f")
    assert r.returncode == 2 and "planner.belief truth" in one_error_line(r)
    t0 = time.time()
    r = cli("fly", *SCENARIO, "--mavlink", f"udpout:127.0.0.1:{_port()}", "--out",
            tmp_path / "f", "--connect-timeout", "0.5")
    assert r.returncode == 1 and "no heartbeat" in one_error_line(r)
    r = cli("vehicle", *SCENARIO, "--mavlink", f"udpin:127.0.0.1:{_port()}", "--out",
            tmp_path / "v", "--wait", "0.5")
    # what it was doing (waiting), then why it stopped
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.splitlines()[-1].startswith("error: no companion took over")
    assert time.time() - t0 < 60
    assert not (tmp_path / "f").exists() and not (tmp_path / "v").exists()
