"""run.mcap: Foxglove's schema names, the run's own numbers, and the --mcap option."""

import json
import math
from collections import defaultdict

import numpy as np
import pytest
from clitools import cli, one_error_line
from optional import need

from boresight.config import load_scenario
from boresight.frames import R_bv
from boresight.mcap import CHANNELS, SCHEMAS, quaternion, write_mcap
from boresight.sim.build import build_setup
from boresight.sim.closed_loop import simulate
from boresight.view import target_pixels


def _matrix(q):
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("angles", [(0.3, -0.2, 2.5), (math.pi - 1e-3, 0.0, 0.0),
                                    (0.0, 1.5, 0.0), (0.0, 0.0, math.pi), (-2.0, 0.4, -3.0)])
def test_quaternion_is_the_rotation(angles):
    R = np.asarray(R_bv(*angles), dtype=float)
    q = quaternion(R)
    assert math.isclose(sum(v * v for v in q.values()), 1.0, rel_tol=1e-12)
    np.testing.assert_allclose(_matrix(q), R, atol=1e-12)


#: the fields that may be null (undefined: no detection's pixel, no horizon yet, ...)
NULLABLE = {"horizon_s", "ground_distance_m", "u_px", "v_px", "nis"}


def _check(value, schema, where):
    """The message follows the schema boresight declares (types of every declared field)."""
    kind = schema.get("type")
    if value is None:
        assert kind == "number", f"{where}: null"     # undefined numbers only
        assert where.rsplit(".", 1)[-1] in NULLABLE, f"{where}: null"
        return
    if kind == "object":
        assert isinstance(value, dict), where
        assert set(value) <= set(schema["properties"]), f"{where}: {set(value)}"
        for k, v in value.items():
            _check(v, schema["properties"][k], f"{where}.{k}")
    elif kind == "array":
        assert isinstance(value, list), where
        for i, v in enumerate(value):
            _check(v, schema["items"], f"{where}[{i}]")
    elif kind == "number":
        assert isinstance(value, int | float) and not isinstance(value, bool), where
    elif kind == "integer":
        assert isinstance(value, int) and not isinstance(value, bool), where
    elif kind == "string":
        assert isinstance(value, str), where
    elif kind == "boolean":
        assert isinstance(value, bool), where


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    need("mcap", "mcap")
    from mcap.reader import make_reader

    sc = load_scenario("paper-sine", ["duration_s=6", "sensor.p_clutter=0.2"])
    run = simulate(build_setup(sc))
    path = write_mcap(run, tmp_path_factory.mktemp("mcap") / "run.mcap")
    msgs = defaultdict(list)
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert schema.name == CHANNELS[channel.topic]
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            body = json.loads(message.data)
            _check(body, SCHEMAS[schema.name], channel.topic)
            msgs[channel.topic].append((message.log_time / 1e9, body))
    return run, msgs


def test_every_channel_is_written_under_its_foxglove_schema(recorded):
    run, msgs = recorded
    assert set(msgs) == set(CHANNELS)
    assert len(msgs["/uav/pose"]) == 61                       # every 0.1 s
    assert len(msgs["/camera/annotations"]) == run.frames.t.size
    assert len(msgs["/plan/path"]) == len(run.replans)


def test_transforms_and_poses_are_the_runs(recorded):
    run, msgs = recorded
    assert all(len(m["transforms"]) == 3 for _, m in msgs["/tf"])   # one message a sample
    flat = [(t, x) for t, m in msgs["/tf"] for x in m["transforms"]]
    tf = [(t, m) for t, m in flat if m["child_frame_id"] == "uav"]
    for t, m in tf[::7]:
        k = int(round(t / run.info.dt))
        p = m["translation"]
        np.testing.assert_allclose([p["x"], p["y"], p["z"]], run.x[k, 0:3], atol=1e-9)
        np.testing.assert_allclose(_matrix(m["rotation"]),
                                   np.asarray(R_bv(*run.x[k, 6:9]), float), atol=1e-9)
    world = next(m for _, m in flat if m["child_frame_id"] == "ned")
    # the fixed frame is east-north-up: north maps to y, down to -z
    np.testing.assert_allclose(_matrix(world["rotation"]) @ [1.0, 0.0, 0.0], [0, 1, 0],
                               atol=1e-12)
    np.testing.assert_allclose(_matrix(world["rotation"]) @ [0.0, 0.0, 1.0], [0, 0, -1],
                               atol=1e-12)
    cam = next(m for _, m in flat if m["child_frame_id"] == "camera")
    axis = _matrix(cam["rotation"]) @ [0.0, 0.0, 1.0]         # camera z = the optical axis
    el = run.info.camera.mount.elevation
    np.testing.assert_allclose(axis, [math.cos(el), 0.0, math.sin(el)], atol=1e-12)


def test_a_viewer_that_jumps_to_a_time_gets_the_whole_scene(recorded):
    """After a seek a viewer shows the last message of each channel: so one message per
    channel and instant holds everything of its kind, and the paths have their own channel."""
    run, msgs = recorded
    for topic in ("/tf", "/scene", "/scene/estimate", "/scene/paths"):
        times = [t for t, _ in msgs[topic]]
        assert len(times) == len(set(times)), topic
    ids = {e["id"] for _, m in msgs["/scene"] for e in m["entities"]}
    assert ids == {"footprint", "frustum", "line_of_sight", "target"}
    assert all(len(m["entities"]) == 4 for _, m in msgs["/scene"])
    (t0, paths), = msgs["/scene/paths"]
    assert t0 == 0.0 and {e["id"] for e in paths["entities"]} == {"uav_path", "target_track"}
    assert all(len(m["entities"]) == 1 for _, m in msgs["/scene/estimate"])


def test_every_points_annotation_has_outline_colors(recorded):
    """Foxglove's PointsAnnotation requires ``outline_colors`` (an Image panel that reads it
    fails on a message without it)."""
    _, msgs = recorded
    pts = [p for _, ann in msgs["/camera/annotations"] for p in ann["points"]]
    assert pts and all(p["outline_colors"] == [] for p in pts)


def test_camera_annotations_show_the_target_and_the_detections(recorded):
    run, msgs = recorded
    f, cam = run.frames, run.info.camera
    calib = msgs["/camera/calibration"][0][1]
    assert calib["K"][0] == pytest.approx(cam.focal_px) and calib["width"] == cam.width_px
    shown = 0
    for i, (t, ann) in enumerate(msgs["/camera/annotations"]):
        k = int(round(t / run.info.dt))
        uv = target_pixels(run.x[k:k + 1, 0:3], run.x[k:k + 1, 6:9], run.target[k:k + 1, 0:3],
                           cam)[0]
        target = [c["position"] for c in ann["circles"] if c["diameter"] < 100]
        assert [target[0]["x"], target[0]["y"]] == pytest.approx(uv.tolist(), abs=1e-9)
        dets = [p for p in ann["points"] if p["type"] == 1]
        if np.isfinite(f.z[i, 0]):
            assert [dets[0]["points"][0]["x"], dets[0]["points"][0]["y"]] == \
                pytest.approx(f.z[i].tolist())
            shown += 1
        else:
            assert not dets
    assert shown > 30
    est = msgs["/target/estimate"]
    assert len(est) == f.t.size
    assert est[-1][1]["pose"]["position"]["x"] == pytest.approx(f.mean[-1, 0])


def test_planned_path_is_the_predicted_one(recorded):
    run, msgs = recorded
    for (t, m), (tp, path) in zip(msgs["/plan/path"], run.predicted, strict=True):
        assert t == pytest.approx(tp)
        pos = np.array([[p["position"]["x"], p["position"]["y"], p["position"]["z"]]
                        for p in m["poses"]])
        np.testing.assert_allclose(pos, path[:, 1:4], atol=1e-9)


def test_run_with_mcap_writes_it_into_the_run_folder(tmp_path):
    need("mcap", "mcap")
    out = tmp_path / "run"
    r = cli("run", "straight", "--out", out, "--no-figures", "--mcap", "--set", "duration_s=4")
    assert r.returncode == 0, r.stderr
    assert (out / "run.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]


def test_a_failed_write_leaves_no_file(recorded, tmp_path, monkeypatch):
    import boresight.mcap as bm

    run, _ = recorded

    def broken(run):
        yield 0.0, "/boresight/state", {"t_s": float("nan")}   # not JSON: the write fails

    monkeypatch.setattr(bm, "run_messages", broken)
    with pytest.raises(ValueError):
        write_mcap(run, tmp_path / "run.mcap")
    assert list(tmp_path.iterdir()) == []


def test_mcap_without_the_extra_says_what_to_install_and_writes_nothing(tmp_path):
    fake = tmp_path / "site"
    (fake / "mcap").mkdir(parents=True)
    (fake / "mcap" / "__init__.py").write_text("raise ImportError('no mcap here')\n")
    import os

    env = {"PYTHONPATH": os.pathsep.join([str(fake), os.environ.get("PYTHONPATH", "")])}
    out = tmp_path / "run"
    r = cli("run", "straight", "--out", out, "--mcap", "--set", "duration_s=4", env=env)
    assert r.returncode == 2
    assert "pip install 'boresight[mcap]'" in one_error_line(r)
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["site"]
