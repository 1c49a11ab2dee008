import textwrap

import pytest

from boresight.config import (
    Scenario,
    ScenarioError,
    builtin_names,
    load_scenario,
)
from boresight.config.loader import apply_overrides


def write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return str(p)


def test_every_builtin_validates_and_round_trips(tmp_path):
    names = builtin_names()
    assert "straight" in names
    for name in names:
        sc = load_scenario(name)
        assert sc.name == name
        again = load_scenario(write(tmp_path, sc.to_yaml(), f"{name}.yaml"))
        assert again == sc


def test_default_scenario_is_loaded_without_argument():
    assert load_scenario(None).name == "paper-sine"


def test_overrides_apply_and_parse_yaml_values():
    sc = load_scenario("straight", ["camera.elevation_deg=60", "target.kind=sinusoid",
                                    "target.amplitude_m=40", "planner.baseline.mode=orbit"])
    assert sc.camera.elevation_deg == 60.0
    assert sc.target.kind == "sinusoid" and sc.target.amplitude_m == 40.0
    assert sc.planner.baseline.mode == "orbit"


def test_apply_overrides_creates_sections():
    assert apply_overrides({}, ["a.b=3"]) == {"a": {"b": 3}}


BAD = [
    ("unknown top-level key", "name: x\nbogus: 1\n", "bogus: unknown setting"),
    ("unknown nested key", "name: x\ncamera: {elevation: 90}\n", "camera.elevation:"),
    ("wrong type", "name: x\nduration_s: long\n", "duration_s:"),
    ("out of range", "name: x\ncamera: {fov_deg: 200}\n", "camera.fov_deg:"),
    ("negative speed", "name: x\ntarget: {kind: straight, speed_mps: -1}\n",
     "target.speed_mps:"),
    ("unknown target kind", "name: x\ntarget: {kind: teleport}\n", "unknown kind 'teleport'"),
    ("missing target kind", "name: x\ntarget: {speed_mps: 3}\n", "target:"),
    ("bad planner mode", "name: x\nplanner: {baseline: {mode: spiral}}\n",
     "planner.baseline.mode:"),
    ("inconsistent envelope", "name: x\naircraft: {envelope: {airspeed_min_mps: 40}}\n",
     "airspeed_min_mps (40) must be below airspeed_max_mps (32)"),
    ("start outside envelope", "name: x\ninitial: {altitude_m: 20}\n",
     "initial.altitude_m (20) must lie within the envelope's altitude limits, 40-300 m"),
    ("misspelt setting", "name: x\ncamera: {elevaton_deg: 60}\n",
     "camera.elevaton_deg: unknown setting; did you mean elevation_deg?"),
    ("unknown setting, far from any", "name: x\nwind: {zzz: 1}\n",
     "wind.zzz: unknown setting; allowed: "),
    ("a section given a number", "name: x\ncamera: 60\n",
     "camera: expected a section of settings (key: value) (got 60)"),
    ("a key given twice", "name: x\nduration_s: 5\nduration_s: 7\n",
     "the key 'duration_s' is given twice"),
    ("an empty file", "", "is empty: expected a mapping of settings"),
    ("replan faster than plant", "name: x\nplanner: {replan_period_s: 0.001}\n",
     "replan_period_s"),
    ("not a mapping", "- a\n- b\n", "expected a mapping"),
    ("invalid yaml", "name: x\ncamera: {fov_deg: 60\n", "not valid YAML"),
    ("bad name", "name: 'has space'\n", "name:"),
    ("missing track file", "name: x\ntarget: {kind: recorded, path: nowhere.csv}\n",
     "target.path"),
    ("agile bounds", "name: x\ntarget: {kind: agile, speed_min_mps: 9, speed_max_mps: 3}\n",
     "speed_min_mps must not exceed"),
    ("lift cap without a wing", "name: x\nplanner: {kind: mpc, mpc: {lift_cap: true}}\n",
     "planner.mpc.lift_cap caps the planned normal force"),
    ("oracle path on an estimate",
     "name: x\nplanner: {kind: mpc, mpc: {target_path: oracle}}\nestimator: {kind: ukf}\n",
     "planner.mpc.target_path: oracle plans on the target's true future"),
]


@pytest.mark.parametrize("label,text,expect", BAD, ids=[b[0] for b in BAD])
def test_bad_scenarios_give_one_line_naming_the_field(tmp_path, label, text, expect):
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, text))
    msg = str(info.value)
    assert expect in msg
    assert "\n" not in msg


def test_missing_file_and_bad_override():
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario("does/not/exist.yaml")
    with pytest.raises(ScenarioError, match="expected key.path=value"):
        load_scenario("straight", ["camera.elevation_deg"])
    with pytest.raises(ScenarioError, match=r"a list's items cannot be set one by one; set the "
                                            r"whole list: --set 'wind.gusts=\[...\]'"):
        load_scenario("straight", ["wind.gusts.0.start_s=1"])
    with pytest.raises(ScenarioError, match="camera.elevation_deg is not a section"):
        load_scenario("straight", ["camera.elevation_deg.x=3"])
    with pytest.raises(ScenarioError, match="camera.fov_deg"):
        load_scenario("straight", ["camera.fov_deg=0"])


def test_recorded_track_path_relative_to_scenario(tmp_path):
    (tmp_path / "tracks").mkdir()
    rows = "\n".join(f"{t},{5.0 * t},0" for t in range(0, 61, 2))
    (tmp_path / "tracks" / "car.csv").write_text("t,north,east\n" + rows + "\n")
    sc = load_scenario(write(tmp_path, "name: rec\nduration_s: 60\n"
                             "target: {kind: recorded, path: tracks/car.csv}\n"))
    assert sc.target.path.endswith("car.csv")
    with pytest.raises(ScenarioError, match="shorter than duration_s"):
        load_scenario(write(tmp_path, "name: rec\nduration_s: 100\n"
                            "target: {kind: recorded, path: tracks/car.csv}\n", "b.yaml"))
    (tmp_path / "tracks" / "bad.csv").write_text("t,north\n0,1\n1,2\n")
    with pytest.raises(ScenarioError, match="east"):
        load_scenario(write(tmp_path, "name: rec\ntarget: {kind: recorded, path: "
                            "tracks/bad.csv}\n", "c.yaml"))


def test_schema_fields_are_documented_with_bounds():
    schema = Scenario.model_json_schema()
    cam = schema["$defs"]["CameraSpec"]["properties"]
    assert cam["fov_deg"]["exclusiveMaximum"] == 180
    assert "description" in cam["fov_deg"]


@pytest.mark.parametrize("override,field", [
    ("plant.kind=f16", "plant.kind"),
    ("wind.speed_mps=-1", "wind.speed_mps"),
    ("wind.turbulence=lite", "wind.turbulence"),
    ("planner.wind=guess", "planner.wind"),
    ("plant.kind=aerosonde", "aircraft.envelope.airspeed_min_mps"),
    ("camera.elevation_deg=0", "camera.elevation_deg"),
    ("camera.elevation_deg=180", "camera.elevation_deg"),
    ("aircraft.envelope.fx_max_N=.inf", "aircraft.envelope.fx_max_N"),
    ("aircraft.envelope.l_max_Nm=.inf", "aircraft.envelope.l_max_Nm"),
    ("target.speed_mps=.nan", "target.speed_mps"),
])
def test_degenerate_settings_are_refused(override, field):
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight", [override])
    assert field in str(info.value)


@pytest.mark.parametrize("override,needle", [
    ("sensor.frame_rate_hz=100", "sensor.frame_rate_hz"),
    ("sensor.frame_rate_hz=30", "sensor.frame_rate_hz"),
    ("duration_s=10.01", "duration_s"),
    ("planner.replan_period_s=0.03", "planner.replan_period_s"),
])
def test_periods_that_are_not_whole_plant_steps_are_refused(override, needle):
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight", [override])
    assert needle in str(info.value) and "whole number of plant steps" in str(info.value)


def test_moved_setting_names_its_new_place():
    with pytest.raises(ScenarioError) as info:
        load_scenario("straight", ["estimator.sigma_px=3"])
    assert "moved to sensor.sigma_px" in str(info.value)


def test_a_folder_and_a_kind_change_the_base_does_not_fit_are_refused(tmp_path):
    with pytest.raises(ScenarioError, match="is a folder, not a YAML file"):
        load_scenario(str(tmp_path))
    # the straight target's north_m/east_m/heading_deg are not waypoint settings
    with pytest.raises(ScenarioError, match=r"other settings \(north_m, east_m, heading_deg\) "
                                            r"are those of kind 'straight'"):
        load_scenario("straight", ["target.kind=waypoints"])
    with pytest.raises(ScenarioError, match=r"target.path: no built-in track 'nosuch' "
                                            r"\(known: sample_track"):
        load_scenario("straight", ["target={kind: recorded, path: 'builtin:nosuch'}"])


def test_a_file_name_that_cannot_name_the_run_says_so(tmp_path):
    path = tmp_path / "bad name!.yaml"
    path.write_text("duration_s: 1\n")
    with pytest.raises(ScenarioError, match="its file name 'bad name!' cannot name the run"):
        load_scenario(str(path))
    path.write_text("name: fine\nduration_s: 1\n")
    assert load_scenario(str(path)).name == "fine"


def test_yaml_anchors_and_merge_keys_still_work(tmp_path):
    """Refusing a key given twice must not refuse YAML's merge key, whose keys a mapping's
    own may override."""
    path = tmp_path / "m.yaml"
    path.write_text("name: m\ncamera:\n  <<: {elevation_deg: 80, fov_deg: 50}\n"
                    "  elevation_deg: 90\n")
    sc = load_scenario(str(path))
    assert sc.camera.elevation_deg == 90.0 and sc.camera.fov_deg == 50.0


ODD_VALUES = ["1", "-1", "abc", "{a: 1}", "[1, 2]", "null", "", ".nan", ".inf", "{kind: grid}",
              "{kind: 5}", "[{}]", "{x: {y: 1}}", "true", "1e400", "[[1]]"]
SECTIONS = ["target.kind", "target", "camera", "wind", "wind.gusts", "planner.mpc",
            "planner.horizon", "planner.kind", "objective.weights", "initial", "name",
            "aircraft.envelope", "sensor.profile", "sensor", "estimator.kind", "plant.kind",
            "planner.mpc.target_path", "occlusions", "target.path"]


@pytest.mark.parametrize("key", SECTIONS)
def test_any_value_for_a_setting_is_taken_or_refused_in_one_line(key):
    """Whatever YAML value an override gives (a number, a word, a mapping, a list, null, NaN),
    the scenario either validates or raises ScenarioError with one line; never another error."""
    for value in ODD_VALUES:
        try:
            load_scenario("ops-grid", [f"{key}={value}"])
        except ScenarioError as exc:
            assert "\n" not in str(exc), (key, value)
