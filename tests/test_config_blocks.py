"""Each settings block owns its defaults once and lands every field on the code it builds."""

from __future__ import annotations

import dataclasses
import math

import pytest

from boresight.aircraft import Envelope
from boresight.camera import Camera
from boresight.config.aircraft import EnvelopeSpec, build_envelope
from boresight.config.camera import CameraSpec, build_camera
from boresight.config.estimator import EstimatorSpec, UKFSpec
from boresight.config.objective import ObjectiveSpec, WeightsSpec, build_objective
from boresight.config.planner import BaselineSpec, MPCSpec, build_mpc_settings
from boresight.config.sensor import SensorSpec, build_sensor
from boresight.estimation import MerweSigmaPoints, ProcessModel
from boresight.objectives import Objective, ObjectiveWeights
from boresight.planning.baselines import BaselineSettings
from boresight.planning.mpc.settings import MPCSettings
from boresight.sensor import DetectionModel


def test_envelope_spec_defaults_are_the_envelopes_and_every_field_lands():
    env = build_envelope(EnvelopeSpec())
    assert env == Envelope()
    # every spec field moves its own Envelope field (nothing dropped, nothing crossed)
    for name, field in EnvelopeSpec.model_fields.items():
        bumped = build_envelope(EnvelopeSpec(**{name: field.default * 0.9 or 1.0}))
        changed = [f.name for f in dataclasses.fields(Envelope)
                   if getattr(bumped, f.name) != getattr(env, f.name)]
        assert len(changed) == 1 and name.startswith(changed[0]), (name, changed)
    assert len(EnvelopeSpec.model_fields) == len(dataclasses.fields(Envelope))
    assert build_envelope(EnvelopeSpec(roll_max_deg=30)).roll_max == pytest.approx(
        math.radians(30))


def test_objective_and_weights_defaults_are_defined_once():
    assert build_objective(ObjectiveSpec()) == Objective()
    assert {n: f.default for n, f in WeightsSpec.model_fields.items()} == \
        dataclasses.asdict(ObjectiveWeights())
    assert ObjectiveSpec().method == Objective().method == 2
    assert ObjectiveSpec().d0_m == Objective().d0 == 100.0


def test_other_block_defaults_come_from_the_code():
    b = BaselineSettings()
    assert {n: f.default for n, f in BaselineSpec.model_fields.items()} == {
        n: getattr(b, n) for n in BaselineSpec.model_fields}
    assert EstimatorSpec().q_accel == ProcessModel().q_accel
    assert EstimatorSpec().q_turn == ProcessModel().q_turn
    assert UKFSpec().alpha == MerweSigmaPoints().alpha
    assert SensorSpec().sigma_px == DetectionModel(Camera(None)).sigma_px
    cam = build_camera(CameraSpec())
    assert cam.fov == pytest.approx(Camera(None).fov) and cam.max_range == Camera(None).max_range


def test_every_mpc_setting_lands_on_the_planner_settings():
    base = build_mpc_settings(MPCSpec(), ObjectiveSpec())
    assert base == MPCSettings()
    changes = {"nodes": 30, "substeps": 4, "tau": 0.05, "tau_uncertainty": 0.5,
               "tau_rate_per_s": 0.01, "max_iter": 20, "max_solve_time_s": 1.0,
               "deadline_fraction": 0.5, "fine_nodes": 4, "recapture": False, "jit": False,
               "target_path": "forecast", "recovery_s": 4.0, "lift_cap": True,
               "fallback": "rollout", "max_lift_gap_g": 0.5, "pursuit_guess": True,
               "retry_from_rollouts": True, "hold_tail_s": 2.0, "guesses": "unseen",
               "tau_slow": 0.02, "slow_speeds_mps": (1.0, 3.0), "slow_speed_window_s": 5.0,
               "hessian_perturbation_decrease": 0.5, "hessian": "convexified",
               "acceptable_iter": 3}
    assert set(changes) == set(MPCSpec.model_fields)
    for name, value in changes.items():
        got = build_mpc_settings(MPCSpec(**{name: value}), ObjectiveSpec())
        assert got != base, f"planner.mpc.{name} changed nothing"
    s = build_mpc_settings(MPCSpec(max_iter=20, max_solve_time_s=1.0), ObjectiveSpec())
    assert s.solver.max_iter == s.solver.max_cold_iter == 20
    assert s.solver.max_solve_time_s == 1.0
    assert build_mpc_settings(MPCSpec(target_path="forecast"),
                              ObjectiveSpec()).recapture.path == "forecast"
    assert build_mpc_settings(MPCSpec(recovery_s=4.0),
                              ObjectiveSpec()).transcription.recovery_s == 4.0
    assert build_mpc_settings(MPCSpec(lift_cap=True), ObjectiveSpec()).transcription.lift_cap
    assert build_mpc_settings(MPCSpec(fallback="rollout"),
                              ObjectiveSpec()).receding.fallback == "rollout"
    assert build_mpc_settings(MPCSpec(retry_from_rollouts=True),
                              ObjectiveSpec()).receding.retry_from_rollouts
    assert build_mpc_settings(MPCSpec(hold_tail_s=2.0),
                              ObjectiveSpec()).receding.hold_tail_s == 2.0
    r = build_mpc_settings(MPCSpec(tau_slow=0.015, slow_speeds_mps=(1.0, 3.0),
                                   slow_speed_window_s=5.0), ObjectiveSpec()).reward
    assert (r.tau_slow, r.slow_speeds, r.speed_window_s) == (0.015, (1.0, 3.0), 5.0)


def test_sensor_block_builds_the_detector_it_describes():
    sensor = build_sensor(SensorSpec(frame_rate_hz=25, sigma_px=3, p_miss=0.1, p_clutter=0.05,
                                     sigma_pose_pos_m=2, sigma_pose_att_deg=1),
                          [], build_camera(CameraSpec()))
    d = sensor.detection
    assert sensor.period == pytest.approx(0.04)
    assert (d.sigma_px, d.p_miss, d.p_clutter, d.sigma_pos_m) == (3, 0.1, 0.05, 2)
    assert d.sigma_att_rad == pytest.approx(math.radians(1))


def test_sensing_profiles_fill_the_sensor_block_and_explicit_fields_win():
    from boresight.config import ScenarioError, load_scenario
    from boresight.config.sensor import PROFILES, pose_error_model

    cam = build_camera(CameraSpec())
    ideal = SensorSpec(profile="ideal")
    assert ideal == SensorSpec()                           # the default is today's world
    s = build_sensor(ideal, [], cam)
    assert s.navigation is None and s.detection == DetectionModel(cam)
    typical = SensorSpec(profile="typical")
    assert {k: getattr(typical, k) for k in PROFILES["typical"]} == PROFILES["typical"]
    t = build_sensor(typical, [], cam, seed=3)
    assert t.navigation is not None and t.detection.false_alarm_rate == 0.05
    assert t.detection.range_50_m == 900.0 and t.detection.pd_edge == 0.7
    assert pose_error_model(typical).bias_sigma[0] == 1.3
    mine = SensorSpec(profile="poor", sigma_px=1.5)
    assert mine.sigma_px == 1.5 and mine.p_miss == PROFILES["poor"]["p_miss"]
    # what a scenario writes back out reads in as the same settings
    sc = load_scenario("paper-sine", ["sensor.profile=typical", "sensor.sigma_px=4"])
    import yaml

    from boresight.config.scenario import _validate
    again = _validate(yaml.safe_load(sc.to_yaml()), "again")
    assert again.sensor == sc.sensor and again.sensor.sigma_px == 4
    for bad, field in [("sensor.profile=great", "sensor.profile"),
                       ("estimator.pose_bias=ignore", "estimator.pose_bias"),
                       ("estimator.kind=pf", "estimator.kind"),
                       ("sensor.false_alarm_rate=-1", "sensor.false_alarm_rate")]:
        with pytest.raises(ScenarioError) as exc:
            load_scenario("paper-sine", [bad])
        msg = str(exc.value)
        assert "\n" not in msg and msg.count(field) == 1, msg


def test_the_estimator_block_builds_the_filter_it_names():
    from boresight.config import load_scenario
    from boresight.config.estimator import build_tracker
    from boresight.estimation import EKF, UKF
    from boresight.estimation.imm import IMM

    cam = build_camera(CameraSpec())
    for kind, cls in (("ekf", EKF), ("ukf", UKF), ("imm", IMM)):
        sc = load_scenario("paper-sine", [f"estimator.kind={kind}", "sensor.profile=typical"])
        tr = build_tracker(sc.estimator, sc.sensor, cam, _truth0(), _rng())
        assert isinstance(tr.filter, cls) and tr.kind == kind
        m = tr.filter.measurement
        assert m.pose_bias == "consider" and m.pose_errors.bias_sigma[2] == 2.5
        assert m.sigma_px == 3.0
    sc = load_scenario("paper-sine", ["estimator.kind=ukf"])
    tr = build_tracker(sc.estimator, sc.sensor, cam, _truth0(), _rng())
    assert tr.filter.measurement.pose_errors is None and tr.filter.n == 4   # the paper's


def _truth0():
    from boresight.target import TargetState

    return TargetState(0.0, 0.0, 0.0, 0.0, 5.0, 0.0)


def _rng():
    import numpy as np

    return np.random.default_rng(0)
