import math

import numpy as np
import pytest
from planners import RecordingPlanner

from boresight.aircraft import AircraftParams, Envelope
from boresight.camera import Camera, Mount
from boresight.config import load_scenario
from boresight.estimation.track import Tracker
from boresight.metrics import compute_metrics
from boresight.planning.autopilot import Autopilot
from boresight.planning.baselines import BaselinePlanner, orbit_radius_for_camera
from boresight.sim.build import build_setup
from boresight.sim.closed_loop import Setup, initial_state, simulate
from boresight.target import Straight

P, ENV = AircraftParams.aerosonde(), Envelope()


def fly(x, cmd, seconds, dt=0.02):
    from boresight.aircraft import rk4_step

    ap = Autopilot(P, ENV)
    xs = [x]
    for _ in range(int(seconds / dt)):
        x = rk4_step(x, ap.control(x, *cmd), P, dt)
        xs.append(x)
    return np.array(xs)


def test_autopilot_holds_a_coordinated_banked_turn():
    xs = fly(initial_state(0, 0, 120, 20, 0), (math.radians(30), 0.0, 20.0), 30)
    x = xs[-1]
    assert x[6] == pytest.approx(math.radians(30), abs=1e-3)
    assert np.linalg.norm(x[3:6]) == pytest.approx(20.0, abs=0.05)
    assert abs(x[4]) < 1e-3 and abs(x[5]) < 1e-3          # no sideslip, no alpha
    psi_dot = np.gradient(np.unwrap(xs[-200:, 8]), 0.02)
    assert np.mean(psi_dot) == pytest.approx(9.81 * math.tan(math.radians(30)) / 20, rel=2e-3)
    assert -xs[:, 2].min() == pytest.approx(120, abs=1.0)    # altitude held in the turn
    assert ENV.violations(xs.T) == {}


def test_autopilot_clips_commands_to_envelope():
    xs = fly(initial_state(0, 0, 120, 20, 0), (math.radians(80), 0.0, 60.0), 20)
    assert np.max(np.abs(xs[:, 6])) <= ENV.roll_max
    assert np.max(np.linalg.norm(xs[:, 3:6], axis=1)) <= ENV.airspeed_max


@pytest.mark.parametrize("pitch_deg, airspeed", [(26.0, 24.0), (-25.0, 28.0), (27.0, 16.0)])
def test_autopilot_push_over_keeps_angle_of_attack(pitch_deg, airspeed):
    """Reversing a steep climb or dive stays within the normal-force limits, so the
    angle of attack stays inside the envelope (measured before the limit: -7.8 deg)."""
    x0 = initial_state(0, 0, 150, airspeed, 0)
    x0[6], x0[7] = math.radians(15.0), math.radians(pitch_deg)
    x0[3], x0[5] = airspeed, 0.0                      # flying along the nose, alpha 0
    xs = fly(x0, (math.radians(-25.0), math.radians(-pitch_deg), 22.0), 6)
    alpha = np.degrees(np.arctan2(xs[:, 5], xs[:, 3]))
    assert alpha.min() >= math.degrees(ENV.alpha_min) - 0.5
    assert alpha.max() <= math.degrees(ENV.alpha_max) + 0.5
    assert abs(xs[-1, 7] + math.radians(pitch_deg)) < math.radians(3.0)  # and it gets there


def test_orbit_radius_points_camera_at_centre():
    cam = Camera(Mount.degrees(30, 90))
    R = orbit_radius_for_camera(cam, 120.0, 16.0, 9.81, +1, ENV.roll_max)
    phi = math.atan(16.0**2 / (9.81 * R))
    xi = cam.off_axis(np.array([0, 0, -120.0]), (phi, 0.0, 0.0), np.array([0.0, R, 0.0]))
    assert xi < math.radians(2)


DOWN = Mount.degrees(90)


def straight_setup(mount=DOWN):
    camera = Camera(mount, fov=math.radians(60))
    return Setup(name="t", params=P, envelope=ENV, camera=camera,
                 target=Straight(0, 0, 5.0, 0.0),
                 planner=BaselinePlanner(P, ENV, camera, altitude_hold=120.0),
                 x0=initial_state(-150, -60, 120, 22, 0), duration=30.0)


def test_short_closed_loop_run_records_consistent_time_series():
    run = simulate(straight_setup())
    n = len(run.t)
    assert n == 1501 and run.x.shape == (n, 12) and run.u.shape == (n, 6)
    assert len(run.replans) == 30
    # the target truth in the run is the motion model
    np.testing.assert_allclose(run.target[:, 0], 5.0 * run.t, atol=1e-9)
    # the record names what flew, and holds no live objects
    assert (run.info.name, run.info.planner, run.info.dt) == ("t", "baseline", 0.02)
    assert run.frames is None                      # no sensor: no camera frames
    # visibility is exactly the camera's test on every row
    cam = run.info.camera
    for k in range(0, n, 97):
        assert run.visible[k] == cam.sees(run.x[k, :3], run.x[k, 6:9], run.target[k, :3])
    m = compute_metrics(run)
    assert m["fraction_in_view"] == pytest.approx(run.visible.mean())
    assert m["replan"]["count"] == 30 and m["replan"]["failures"] == 0
    assert m["envelope_ok"], m["envelope_violations"]
    assert 0 < m["fraction_in_view"] < 1


def test_side_looking_orbit_keeps_target_in_view():
    run = simulate(straight_setup(Mount.degrees(30, 90)))
    # after the first acquisition the stand-off orbit holds the target
    first = np.argmax(run.visible)
    assert run.visible[first:].mean() > 0.9
    assert ENV.violations(run.x.T, run.u[:, :3].T, run.u[:, 3:].T) == {}


@pytest.mark.parametrize("name", ["straight", "sine", "side-orbit", "agile", "recorded-car",
                                  "stop-and-go"])
def test_builtin_scenarios_fly_inside_the_envelope(name):
    sc = load_scenario(name, ["duration_s=20"])
    run = simulate(build_setup(sc))
    m = compute_metrics(run)
    assert m["envelope_ok"], m["envelope_violations"]
    assert np.all(np.isfinite(run.x))


def test_lost_filter_is_reinitialised_from_consistent_detections():
    # a filter cued 300 m off the target gates out every detection; consistent detections
    # restart it at the back-projected position and the track is recovered
    sc = load_scenario("side-orbit", ["duration_s=30", "estimator.init_sigma_pos_m=1"])
    setup = build_setup(sc)
    tr = setup.tracker
    m0 = np.array(tr.estimate.mean)
    m0[:2] += [300.0, -200.0]
    setup.tracker = Tracker(tr.filter, m0, np.diag([1.0, 1.0, 0.5, 0.05]), tr.kind)
    run = simulate(setup)
    f = run.frames
    assert len(setup.tracker.reinit_times) >= 1
    assert f.reinit_times == tuple(setup.tracker.reinit_times)
    err = np.hypot(*(f.mean[:, :2] - f.truth[:, :2]).T)
    assert err[0] > 300 and np.median(err[-100:]) < 3.0
    m = compute_metrics(run)
    assert m["estimation"]["reinitialisations"] == len(setup.tracker.reinit_times)
    # simulating starts the tracker (and planner) afresh: the same setup flies the same run
    again = simulate(setup)
    np.testing.assert_array_equal(again.x, run.x)
    np.testing.assert_array_equal(again.frames.mean, f.mean)
    assert again.frames.reinit_times == f.reinit_times


def test_clutter_does_not_reinitialise_a_good_track():
    sc = load_scenario("side-orbit", ["duration_s=30", "sensor.p_clutter=0.2"])
    setup = build_setup(sc)
    run = simulate(setup)
    m = compute_metrics(run)
    assert setup.tracker.reinit_times == [] and run.frames.reinit_times == ()
    assert 0.1 < m["estimation"]["rejected_fraction"] < 0.3
    assert m["estimation"]["north_error_m"]["mean"] < 3.0


def test_frame_rate_reported_is_the_rate_flown():
    run = simulate(build_setup(load_scenario("side-orbit", ["duration_s=4",
                                                            "sensor.frame_rate_hz=25"])))
    assert run.frames.t.size == 100
    assert np.allclose(np.diff(run.frames.t), 0.04)


def _track_with_down(tmp_path, down=-4.0):
    t = np.arange(0.0, 31.0, 1.0)
    rows = "\n".join(f"{ti},{5 * ti},{0.0},{down}" for ti in t)
    p = tmp_path / "raised.csv"
    p.write_text("t,north,east,down\n" + rows + "\n")
    return p


@pytest.mark.parametrize("kind", ["ukf", "ekf"])
def test_planner_is_handed_the_filters_estimate_never_the_truth(tmp_path, kind):
    track = _track_with_down(tmp_path)
    sc = load_scenario("straight", ["duration_s=20", f"estimator.kind={kind}",
                                    "target={kind: recorded, path: " + str(track) + "}"])
    setup = build_setup(sc)
    setup.planner = RecordingPlanner(setup.planner)
    run = simulate(setup)
    seen = setup.planner.seen
    assert len(seen) == 20
    truth_n = np.interp([t for t, _, _ in seen], run.t, run.target[:, 0])
    for t, belief, est in seen:
        assert est is not None and est.t == pytest.approx(t)
        assert belief.north == pytest.approx(est.mean[0] + est.mean[2] * math.cos(est.mean[3])
                                             * (t - est.t), abs=1e-9)
        assert belief.down == 0.0          # the filter's ground plane, not the true -4 m
    # and it is an estimate: not equal to the truth
    assert max(abs(b.north - tn) for (_, b, _), tn in zip(seen, truth_n, strict=True)) > 1e-3


def test_truth_mode_hands_the_true_state(tmp_path):
    track = _track_with_down(tmp_path)
    sc = load_scenario("straight", ["duration_s=10", "estimator.kind=truth",
                                    "target={kind: recorded, path: " + str(track) + "}"])
    setup = build_setup(sc)
    setup.planner = RecordingPlanner(setup.planner)
    simulate(setup)
    for t, belief, est in setup.planner.seen:
        assert est is None and belief.down == -4.0 and belief.north == pytest.approx(5 * t)


def test_a_setup_can_be_simulated_again_with_the_same_result():
    setup = build_setup(load_scenario("side-orbit", ["duration_s=15",
                                                     "sensor.p_clutter=0.1"]))
    a, b = simulate(setup), simulate(setup)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.frames.mean, b.frames.mean)
    assert a.frames.reinit_times == b.frames.reinit_times


def test_a_planner_given_the_truth_flies_the_same_flight_whatever_filter_runs():
    """``planner.belief: truth``: the filter runs and is recorded, but the flight is the one
    the planner flies on the true target -- the same for every filter (filters compared on
    the same measurements)."""
    over = ["duration_s=12", "sensor.profile=typical", "planner.belief=truth"]
    runs = {k: simulate(build_setup(load_scenario("sine", [*over, f"estimator.kind={k}"])))
            for k in ("ukf", "imm")}
    truth = simulate(build_setup(load_scenario("sine", ["duration_s=12",
                                                        "estimator.kind=truth"])))
    for run in runs.values():
        np.testing.assert_array_equal(run.x, truth.x)
        assert np.all(run.frames.cov[:, 0, 0] > 0)           # the filter's own estimates
    assert not np.array_equal(runs["ukf"].frames.mean, runs["imm"].frames.mean)
    on_estimate = simulate(build_setup(load_scenario("sine", [*over[:2], "estimator.kind=ukf"])))
    assert not np.array_equal(on_estimate.x, truth.x)
