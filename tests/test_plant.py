"""Plants: the Aerosonde's aerodynamics against hand values, trim, the air-relative model, the
inner loop's step response and a short closed loop on each plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from planners import RecordingPlanner

from boresight.aircraft import (
    AircraftParams,
    air_relative,
    ground_relative,
    level_state,
    rigid_body_derivative,
)
from boresight.planning.inner_loop import InnerLoop, Setpoint, linearize
from boresight.plant.aerosonde import AerodynamicPlant, AeroParams, aero_forces, trim_level

P = AircraftParams.aerosonde()


def test_aero_forces_against_hand_values():
    """At Va = 25 m/s, alpha = 5 deg, beta = 0, no rates, elevator -5 deg, throttle 0.4
    (B&M eqs. 4.6, 4.11, 4.18, worked by hand from the appendix E table)."""
    a = AeroParams()
    Va, alpha, de, dt = 25.0, math.radians(5.0), math.radians(-5.0), 0.4
    x = np.zeros(12)
    x[2], x[3], x[5] = -100.0, Va * math.cos(alpha), Va * math.sin(alpha)
    f = aero_forces(x, np.array([de, 0.0, 0.0, dt]), a)
    qS = 0.5 * 1.2682 * 625.0 * 0.55                      # 217.97 N
    CL = 0.28 + 3.45 * 0.0872665 - 0.36 * (-0.0872665)    # sigma ~ 0 at 5 deg: 0.6125
    CD = 0.0437 + (0.28 + 3.45 * 0.0872665) ** 2 / (math.pi * 0.9 * 2.8956**2 / 0.55)
    T = 0.5 * 1.2682 * 0.2027 * ((80 * 0.4) ** 2 - 625.0)  # 51.84 N
    ca, sa = math.cos(alpha), math.sin(alpha)
    assert f[0] == pytest.approx(-ca * qS * CD + sa * qS * CL + T, rel=1e-6)
    assert f[2] == pytest.approx(-sa * qS * CD - ca * qS * CL, rel=1e-6)
    assert f[2] == pytest.approx(-134.4, abs=0.5)          # lift ~ weight of 13.5 kg
    Cm = -0.02338 - 0.38 * 0.0872665 - 0.5 * (-0.0872665)
    assert f[4] == pytest.approx(qS * 0.18994 * Cm, rel=1e-6)
    assert f[1] == 0.0 and f[3] == 0.0 and f[5] == 0.0      # symmetric flight


def test_sideslip_and_aileron_moments_have_their_signs():
    a = AeroParams()
    x = level_state(0, 0, 100, 25, 0)
    x[4] = 2.0                                               # wind from the right
    f = aero_forces(x, np.array([0.0, 0.0, 0.0, 0.4]), a)
    assert f[1] < 0 and f[3] < 0 and f[5] > 0     # side force left, roll left, nose right
    g = aero_forces(level_state(0, 0, 100, 25, 0), np.array([0, math.radians(5), 0, 0.4]), a)
    assert g[3] > 0                                          # right aileron rolls right


def test_stall_blends_lift_into_a_flat_plate():
    a = AeroParams()
    assert float(a.lift_coefficient(math.radians(5))) == pytest.approx(0.28 + 3.45 * 0.0873,
                                                                       abs=2e-3)
    cl_max = max(float(a.lift_coefficient(math.radians(d))) for d in range(0, 40))
    assert 1.2 < cl_max < 2.0                                # the linear curve would reach 2.7
    assert float(a.lift_coefficient(math.radians(45))) < cl_max


def test_trimmed_level_flight_stays_trimmed():
    plant = AerodynamicPlant(P)
    t = trim_level(plant, 24.0)
    assert t.residual < 1e-9 and 0 < t.alpha < math.radians(12)
    x = t.state()
    plant.reset(t.delta)
    for _ in range(500):                                     # 10 s
        x = plant.step(x, t.delta, np.zeros(3), 0.02)
    assert abs(-x[2] - 100.0) < 0.05                         # altitude
    assert np.linalg.norm(x[3:6]) == pytest.approx(24.0, abs=0.01)
    assert abs(x[7] - t.alpha) < 1e-3 and np.max(np.abs(x[9:12])) < 1e-3
    assert x[0] == pytest.approx(240.0, abs=0.1)


def test_trim_needs_more_angle_of_attack_when_slower():
    plant = AerodynamicPlant(P)
    alphas = [trim_level(plant, v).alpha for v in (20.0, 24.0, 28.0)]
    assert alphas[0] > alphas[1] > alphas[2] > 0


def test_air_relative_model_is_eq1_at_zero_wind():
    x = level_state(10, -5, 120, 22, 0.4, 0.2, 0.1)
    x[9:12] = [0.1, -0.05, 0.2]
    f, m = np.array([5.0, 1.0, -120.0]), np.array([0.2, -0.1, 0.05])
    a = rigid_body_derivative(x, f, m, P)
    b = rigid_body_derivative(x, f, m, P, np.zeros(3))
    np.testing.assert_array_equal(a, b)
    w = np.array([3.0, -4.0, 0.0])
    c = rigid_body_derivative(x, f, m, P, w)
    np.testing.assert_allclose(c[:3] - a[:3], w)              # the air mass carries the body
    np.testing.assert_array_equal(c[3:], a[3:])
    # a state whose ground velocity is v has air velocity v - R^T w: back to ground = v
    xa = air_relative(x, w)
    from boresight.frames import R_bv

    R = np.asarray(R_bv(*x[6:9]))
    np.testing.assert_allclose(R @ xa[3:6] + w, R @ x[3:6])


def _loop(plant, v0=24.0):
    trims = [(v, t.elevator, t.throttle) for v in np.arange(18, 33, 1.0)
             for t in [trim_level(plant, v)]]
    t0 = trim_level(plant, v0)
    resp = linearize(lambda x, d: plant.derivative(x, d, np.zeros(3)), t0.state(), t0.delta,
                     trims, plant.actuators.max_deflection)
    return t0, InnerLoop(resp, alpha_max=math.radians(15.0))


def test_inner_loop_tracks_a_roll_step():
    """A 30-deg roll step: 90 % within 1.0 s, overshoot below 15 %, settled within 1 deg by
    4 s; pitch and airspeed held meanwhile."""
    plant = AerodynamicPlant(P)
    t0, loop = _loop(plant)
    x = t0.state()
    plant.reset(t0.delta)
    roll, pitch, speed = [], [], []
    for _ in range(300):
        sp = Setpoint(roll=math.radians(30.0), pitch=t0.alpha, airspeed=24.0)
        x = plant.step(x, loop.command(sp, x, 0.02), np.zeros(3), 0.02)
        roll.append(math.degrees(x[6]))
        pitch.append(math.degrees(x[7]))
        speed.append(np.linalg.norm(x[3:6]))
    roll = np.array(roll)
    t90 = 0.02 * (np.argmax(roll > 27.0) + 1)
    assert t90 < 1.0
    assert roll.max() < 30.0 * 1.15
    assert np.all(np.abs(roll[200:] - 30.0) < 1.0)
    assert abs(pitch[-1] - math.degrees(t0.alpha)) < 2.5 and abs(speed[-1] - 24.0) < 0.5


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_plan_banking_past_the_held_limit_is_not_followed_past_it(side):
    """A plan rolling at 20 deg/s through the inner loop's held roll limit (its setpoints and
    their rate), either way: the aircraft stops at the limit instead of rolling on at the
    plan's rate (it overshot by ~4 deg when the plan's rate was fed forward past the limit)."""
    plant = AerodynamicPlant(P)
    t0, _ = _loop(plant)
    _, loop = _loop(plant)
    loop = InnerLoop(loop.response, alpha_max=math.radians(15.0), roll_max=math.radians(40.0),
                     roll_rate_max=math.radians(60.0))
    x = t0.state()
    plant.reset(t0.delta)
    rate = math.radians(20.0)
    roll = []
    for k in range(250):
        phi_plan = min(rate * 0.02 * k, math.radians(44.0))
        p_plan = rate if phi_plan < math.radians(44.0) else 0.0
        sp = Setpoint(roll=side * phi_plan, pitch=t0.alpha, airspeed=24.0,
                      rates=(side * p_plan, 0.0, 0.0))
        x = plant.step(x, loop.command(sp, x, 0.02), np.zeros(3), 0.02)
        roll.append(side * math.degrees(x[6]))
    assert max(roll) < 40.0 + 1.0
    assert abs(roll[-1] - 40.0) < 1.0


def test_a_roll_rate_past_the_held_limit_is_braked():
    """A 60-deg roll reversal asked at once: held to 60 deg/s, the Aerosonde peaks at ~74 and
    rolls on at ~65 (its rate per aileron is larger than the linear response the gains come
    from); without the limit, at ~100 deg/s; a small step, far from the limit, flies the same
    bit for bit."""
    plant = AerodynamicPlant(P)
    t0, loop = _loop(plant)
    peaks = {}
    for p_max in (math.inf, math.radians(60.0)):
        il = InnerLoop(loop.response, alpha_max=math.radians(15.0), roll_max=math.radians(50.0),
                       roll_rate_max=math.radians(400.0), p_max=p_max)
        x = t0.state()
        x[6] = math.radians(-30.0)
        plant.reset(t0.delta)
        rates = []
        for _ in range(150):
            sp = Setpoint(roll=math.radians(30.0), pitch=t0.alpha, airspeed=24.0)
            x = plant.step(x, il.command(sp, x, 0.02), np.zeros(3), 0.02)
            rates.append(math.degrees(x[9]))
        peaks[p_max] = max(rates)
        assert abs(math.degrees(x[6]) - 30.0) < 1.5
    assert peaks[math.inf] > 95.0 and peaks[math.radians(60.0)] < 78.0
    small = []
    for p_max in (math.inf, math.radians(60.0)):
        il = InnerLoop(loop.response, alpha_max=math.radians(15.0), p_max=p_max)
        x = t0.state()
        plant.reset(t0.delta)
        for _ in range(100):
            x = plant.step(x, il.command(Setpoint(roll=math.radians(5.0), pitch=t0.alpha,
                                                  airspeed=24.0), x, 0.02), np.zeros(3), 0.02)
        small.append(x.copy())
    np.testing.assert_array_equal(small[0], small[1])


def test_inner_loop_protects_the_angle_of_attack():
    plant = AerodynamicPlant(P)
    t0, loop = _loop(plant)
    x = t0.state()
    plant.reset(t0.delta)
    alpha = []
    for _ in range(400):     # asked to pitch up 40 deg at 24 m/s: the limit takes over
        sp = Setpoint(roll=0.0, pitch=math.radians(40.0), airspeed=24.0)
        x = plant.step(x, loop.command(sp, x, 0.02), np.zeros(3), 0.02)
        alpha.append(math.degrees(math.atan2(x[5], x[3])))
    assert max(alpha) < 15.0 + 3.0


def test_the_pull_up_is_no_faster_than_the_lift_at_the_alpha_limit_allows():
    """Out of a 24-deg dive at 23 m/s asked for +7 deg of pitch at once (what the pursuit
    guidance asks after a failed replan): without the pull-up limit the nose comes up at
    60 deg/s and the angle of attack overshoots the 15-deg limit; with it the pitch rate stays
    near g (n_max - 1) / Va and the angle of attack below the limit."""
    import dataclasses

    plant = AerodynamicPlant(P)
    t0, free = _loop(plant, 23.0)
    k0, k1 = plant.lift_curve()
    n_per_va2 = (k0 + k1 * free.alpha_max) / (P.mass * P.gravity)
    limited = dataclasses.replace(free, load_factor_per_va2=n_per_va2)
    q_up = P.gravity * (n_per_va2 * 23.0**2 - 1.0) / 23.0
    out = {}
    for name, loop in (("free", free), ("limited", limited)):
        loop.reset()
        plant.reset(t0.delta)
        x = t0.state().copy()
        x[7] = math.radians(-24.0)
        alpha, q = [], []
        for _ in range(250):
            sp = Setpoint(roll=0.0, pitch=math.radians(7.0), airspeed=23.0)
            x = plant.step(x, loop.command(sp, x, 0.02), np.zeros(3), 0.02)
            alpha.append(math.atan2(x[5], x[3]))
            q.append(x[10])
        out[name] = (max(alpha), max(q), x[7])
    assert out["free"][0] > math.radians(16.0) and out["free"][1] > 3.0 * q_up
    assert out["limited"][0] < math.radians(15.0)
    assert out["limited"][1] < 1.5 * q_up
    assert abs(out["limited"][2] - math.radians(7.0)) < math.radians(2.0)   # it gets there


@pytest.mark.parametrize("va, bank_deg, dive_deg, up_deg", [(23.0, 40.0, -20.0, 0.0),
                                                          (25.0, 45.0, -15.0, 5.0)])
def test_a_banked_pull_up_is_no_faster_than_the_lifts_vertical_share_allows(va, bank_deg,
                                                                           dive_deg, up_deg):
    """Diving in a 40-45 deg bank and asked to level off (what a replan rolling out of a
    turn-back asks): in a bank only n cos(phi) of the lift turns the path up, so the pitch
    asked for rises at g (n_max cos phi - cos theta) / Va and the angle of attack stays below
    its 15-deg limit (with the limit taken wings-level, g (n_max - cos phi) / Va, it reached
    16.2 / 16.4 deg here), and the pitch still gets there."""
    import dataclasses

    plant = AerodynamicPlant(P)
    t0, free = _loop(plant, va)
    k0, k1 = plant.lift_curve()
    loop = dataclasses.replace(free, load_factor_per_va2=(k0 + k1 * free.alpha_max)
                               / (P.mass * P.gravity))
    plant.reset(t0.delta)
    x = t0.state().copy()
    alpha = []
    for pitch, n in ((dive_deg, 300), (up_deg, 250)):
        for _ in range(n):
            sp = Setpoint(roll=math.radians(bank_deg), pitch=math.radians(pitch), airspeed=va)
            x = plant.step(x, loop.command(sp, x, 0.02), np.zeros(3), 0.02)
            alpha.append(math.atan2(x[5], x[3]))
    assert abs(math.degrees(x[6]) - bank_deg) < 2.0
    assert max(alpha[300:]) < math.radians(15.0)
    assert abs(x[7] - math.radians(up_deg)) < math.radians(1.5)


@pytest.mark.parametrize("va, bank_deg, up_deg, down_deg", [(27.0, 44.0, 18.0, -22.0),
                                                            (25.0, 0.0, 15.0, -25.0)])
def test_a_push_over_is_no_faster_than_the_lift_at_the_negative_alpha_limit_allows(
        va, bank_deg, up_deg, down_deg):
    """Climbing and asked to dive at once (what the pursuit guidance asks after a failed replan:
    at 27 m/s in a 44-deg bank, -22 deg of pitch from +18): without the push-over limit the nose
    goes down at ~100 deg/s and the angle of attack reaches -15 deg (limit -5); with the
    Aerosonde's inner loop as a scenario builds it, it stays above -5 deg and the pitch still
    gets there."""
    import dataclasses

    from boresight.config import load_scenario
    from boresight.config.plant import build_plant

    sc = load_scenario("aero-sine", [])
    built = build_plant(sc.plant, sc.aircraft, sc.initial)
    free = dataclasses.replace(built.inner_loop, load_factor_min_per_va2=None,
                               alpha_min=-math.inf)
    out = {}
    for name, loop in (("free", free), ("built", built.inner_loop)):
        loop.reset()
        t0 = trim_level(built.plant, va)
        built.plant.reset(t0.delta)
        x, alpha = t0.state().copy(), []
        for pitch, n in ((up_deg, 300), (down_deg, 250)):
            for _ in range(n):
                sp = Setpoint(roll=math.radians(bank_deg), pitch=math.radians(pitch),
                              airspeed=va)
                x = built.plant.step(x, loop.command(sp, x, 0.02), np.zeros(3), 0.02)
                alpha.append(math.atan2(x[5], x[3]))
        out[name] = (min(alpha[300:]), x[7])
    assert out["free"][0] < math.radians(-10.0)
    assert out["built"][0] > sc.aircraft.envelope.alpha_min_deg * math.pi / 180.0
    assert abs(out["built"][1] - math.radians(down_deg)) < math.radians(1.5)


@pytest.mark.parametrize("pitch_deg, bank_deg", [(20.0, 0.0), (25.0, 0.0), (20.0, 20.0)])
def test_the_aerosondes_speed_loop_holds_a_pull_up_above_the_slowest_airspeed(pitch_deg,
                                                                             bank_deg):
    """A plan's pull-up at the slowest speed it flies (the envelope's 20 m/s plus the
    planner's 0.5-m/s margin), from 22 m/s: the Aerosonde's inner loop as a scenario builds it
    (speed loop at 3 rad/s) keeps the airspeed above 20 m/s; the generic design's 1 rad/s
    lets it sag 0.9-1.3 m/s below the setpoint, under the envelope."""
    import dataclasses

    from boresight.config import load_scenario
    from boresight.config.plant import AEROSONDE_SPEED_BANDWIDTH, build_plant
    from boresight.planning.inner_loop import design_gains

    sc = load_scenario("aero-sine", [])
    built = build_plant(sc.plant, sc.aircraft, sc.initial)
    assert built.inner_loop.gains == design_gains(built.inner_loop.response,
                                                  speed_bandwidth=AEROSONDE_SPEED_BANDWIDTH)
    slow = dataclasses.replace(built.inner_loop, gains=design_gains(built.inner_loop.response))
    lowest = {}
    for name, loop in (("built", built.inner_loop), ("1 rad/s", slow)):
        loop.reset()
        t0 = trim_level(built.plant, 22.0)
        built.plant.reset(t0.delta)
        x, va = t0.state().copy(), []
        for k in range(600):
            sp = Setpoint(roll=math.radians(bank_deg), pitch=math.radians(pitch_deg),
                          airspeed=22.0 - 1.5 * min(1.0, k / 100))
            x = built.plant.step(x, loop.command(sp, x, 0.02), np.zeros(3), 0.02)
            va.append(float(np.linalg.norm(x[3:6])))
        lowest[name] = min(va)
        assert abs(va[-1] - 20.5) < 0.1 and abs(math.degrees(x[7]) - pitch_deg) < 1.0
    assert lowest["built"] > 20.0 > lowest["1 rad/s"] + 0.2


AERO = ["plant.kind=aerosonde", "aircraft.envelope.airspeed_min_mps=20",
        "aircraft.envelope.alpha_max_deg=15", "initial.airspeed_mps=22"]


def test_aerosonde_closed_loop_flies_the_plan_inside_its_envelope():
    from boresight.pipeline import run_scenario

    r = run_scenario("paper-straight", ["duration_s=12", "estimator.kind=truth",
                                        "planner.mpc.max_solve_time_s=5", *AERO])
    m, run = r.metrics, r.run
    assert m["plant"] == "aerosonde" and run.surfaces.shape == (run.t.size, 4)
    assert m["envelope_violations"]["alpha_deg"] < 1.0
    assert m["envelope_violations"]["airspeed_mps"] < 0.5
    tr = m["tracking"]
    assert tr["roll_rms_deg"] < 3.0 and tr["pitch_rms_deg"] < 3.0
    assert tr["surface_at_limit_fraction"] < 0.05
    # the planner finds the target and holds it for a first pass; this one start then climbs
    # out of view for 8 s (in view 0.215 of 12 s; 0.686 when the multistart's +-35 deg starts
    # were broken rollouts) -- whole flights are judged over starts in the README, not here
    assert m["first_acquisition_s"] < 2.0
    assert m["time_in_view_s"] > 2.0


def test_wind_is_recorded_and_the_air_relative_envelope_is_checked():
    from boresight.pipeline import run_scenario

    r = run_scenario("paper-straight", ["duration_s=8", "estimator.kind=truth",
                                        "planner.mpc.max_solve_time_s=5",
                                        "wind={speed_mps: 6, from_deg: 270}"])
    w = r.run.wind
    np.testing.assert_allclose(w[:-1], np.tile([0.0, 6.0, 0.0], (w.shape[0] - 1, 1)),
                               atol=1e-12)                  # from the west: toward the east
    assert r.metrics["wind"]["speed_mps"] == 6.0
    # the recorded state is inertial; airspeed is |v - R^T w|
    va = np.linalg.norm(r.run.x_air[:, 3:6], axis=1)
    vg = np.linalg.norm(r.run.x[:, 3:6], axis=1)
    assert np.max(np.abs(va - vg)) > 1.0
    assert r.metrics["envelope_violations"]["airspeed_mps"] < 0.5


def test_wind_aware_planning_keeps_the_air_relative_envelope_the_blind_one_does_not():
    """With a 10 m/s wind a planner that takes the ground velocity for the air velocity flies
    crabbed past the sideslip limit (and, given a whole run, below the slowest airspeed
    downwind: 9.5 m/s of it in 100 s); the wind-aware one keeps the envelope."""
    from boresight.pipeline import run_scenario

    out = {}
    for mode in ("estimate", "none"):
        r = run_scenario("paper-sine", ["duration_s=30", "estimator.kind=truth",
                                        "planner.mpc.max_solve_time_s=5",
                                        "wind={speed_mps: 10, from_deg: 0}",
                                        f"planner.wind={mode}"])
        out[mode] = r.metrics["envelope_violations"]
    air = ("airspeed_mps", "alpha_deg", "beta_deg")
    assert max(out["estimate"][k] for k in air) < 0.5
    assert out["none"]["beta_deg"] > 5.0


@pytest.mark.parametrize("mode", ["estimate", "truth", "none"])
def test_in_turbulence_the_planner_starts_from_the_air_data(mode):
    """An airframe's planner state in wind has the body air velocity the air data measure (the
    wind estimate's own measurement, 0.5 m/s noise; the true one with ``truth``), not the
    ground velocity less the steady wind, which carries every gust; wind-blind, the ground
    velocity."""
    from boresight.config import load_scenario
    from boresight.sim.build import build_setup
    from boresight.sim.closed_loop import simulate

    sc = load_scenario("paper-sine", ["duration_s=12", "estimator.kind=truth",
                                      "planner.kind=baseline", f"planner.wind={mode}",
                                      "wind={speed_mps: 10, from_deg: 0, turbulence: moderate}",
                                      *AERO])
    setup = build_setup(sc)
    rec = setup.planner = RecordingPlanner(setup.planner)
    run = simulate(setup)
    k = np.array([int(round(t / setup.dt)) for t, _, _ in rec.states])
    v = np.array([x[3:6] for _, x, _ in rec.states])
    np.testing.assert_array_equal(np.array([x[6:9] for _, x, _ in rec.states]), run.x[k, 6:9])
    if mode == "none":
        np.testing.assert_array_equal(v, run.x[k, 3:6])
        return
    err = v - run.x_air[k, 3:6]
    if mode == "truth":
        np.testing.assert_allclose(err, 0.0, atol=1e-12)
    else:
        assert 0.05 < np.std(err) < 1.0 and np.max(np.abs(err)) < 2.5   # the air-data noise
    # what the ground velocity less the planner's steady wind would have said: the gusts
    gusted = [air_relative(run.x[i], w)[3:6] for i, (_, _, w) in zip(k, rec.states, strict=True)]
    assert np.max(np.abs(np.array(gusted) - run.x_air[k, 3:6])) > 2.0


def test_a_longer_wind_estimate_time_constant_passes_less_of_the_gusts_to_the_planner():
    """``planner.wind_tau_s`` is the on-board wind estimate's low-pass: in moderate turbulence
    the steady wind the planner is told strays less from the true steady wind with 30 s than
    with the default 5 s (the estimate starts from the first measurement, so its first
    seconds are left out)."""
    from boresight.config import load_scenario
    from boresight.sim.build import build_setup
    from boresight.sim.closed_loop import simulate

    stray = {}
    for tau in (5.0, 30.0):
        sc = load_scenario("paper-sine", ["duration_s=60", "estimator.kind=truth",
                                          "planner.kind=baseline", f"planner.wind_tau_s={tau}",
                                          "wind={speed_mps: 10, from_deg: 0, "
                                          "turbulence: moderate}"])
        setup = build_setup(sc)
        assert setup.wind_estimator.tau_s == tau
        rec = setup.planner = RecordingPlanner(setup.planner)
        simulate(setup)
        steady = np.asarray(setup.wind.steady_ned)
        w = np.array([w for t, _, w in rec.states if t >= 20.0])
        stray[tau] = float(np.sqrt(np.mean(np.sum((w - steady) ** 2, axis=1))))
    assert stray[30.0] < 0.7 * stray[5.0], stray


def test_the_rigid_body_in_wind_starts_from_its_ground_velocity_less_the_wind():
    """The paper's rigid body is not pushed by the air: its planner state stays the ground
    velocity less the steady wind the planner is told, gusts and all."""
    from boresight.config import load_scenario
    from boresight.sim.build import build_setup
    from boresight.sim.closed_loop import simulate

    sc = load_scenario("paper-sine", ["duration_s=6", "estimator.kind=truth",
                                      "planner.kind=baseline", "planner.wind=truth",
                                      "wind={speed_mps: 10, from_deg: 0, turbulence: moderate}"])
    setup = build_setup(sc)
    rec = setup.planner = RecordingPlanner(setup.planner)
    run = simulate(setup)
    for t, x, w in rec.states:
        i = int(round(t / setup.dt))
        np.testing.assert_allclose(x, air_relative(run.x[i], w), atol=1e-12)


def test_ground_relative_undoes_air_relative():
    rng = np.random.default_rng(11)
    x = np.r_[rng.normal(size=3), 25.0 + rng.normal(size=3), rng.uniform(-0.6, 0.6, 3),
              rng.normal(size=3)]
    w = np.array([4.0, -7.0, 0.5])
    np.testing.assert_allclose(ground_relative(air_relative(x, w), w), x, atol=1e-12)
    # the air velocity is the ground velocity less the wind, turned into body axes
    from boresight.frames import R_bv

    R = R_bv(*x[6:9])
    np.testing.assert_allclose(R @ ground_relative(x, w)[3:6], R @ x[3:6] + w, atol=1e-12)


@pytest.mark.parametrize("plant_kind", ["rigid-body", "aerosonde"])
@pytest.mark.parametrize("from_deg", [0.0, 90.0, 225.0])
def test_a_start_in_wind_flies_the_airspeed_in_the_air_mass(plant_kind, from_deg):
    """The start is flown in the steady wind (the aircraft has been flying in it): the
    airspeed and heading asked for are relative to the air, no sideslip, and the ground
    velocity is that plus the wind -- not a still-air start struck by the whole wind."""
    from boresight.config import load_scenario
    from boresight.config.aircraft import build_initial_state
    from boresight.plant.wind import steady_wind_ned
    from boresight.sim.build import build_setup

    extra = AERO if plant_kind == "aerosonde" else []
    sc = load_scenario("paper-sine", [*extra, "initial.heading_deg=30",
                                      f"wind={{speed_mps: 10, from_deg: {from_deg}}}"])
    setup = build_setup(sc)
    w = steady_wind_ned(10.0, from_deg)
    x_air = air_relative(setup.x0, w)
    assert x_air[3:6] == pytest.approx([sc.initial.airspeed_mps, 0.0, 0.0], abs=1e-12)
    assert setup.x0[8] == pytest.approx(math.radians(30.0))
    calm = build_setup(load_scenario("paper-sine", [*extra, "initial.heading_deg=30"]))
    np.testing.assert_allclose(calm.x0, x_air, atol=1e-12)   # the same start in still air
    np.testing.assert_array_equal(calm.x0, build_initial_state(sc.initial))  # as before


def test_a_crosswind_start_has_no_sideslip_transient():
    """10 m/s across the Aerosonde's nose from the first step: its sideslip stays within the
    envelope and its yaw rate small (started in still air it met 22 deg of sideslip and
    160 deg/s of yaw rate in the first second)."""
    from boresight.pipeline import run_scenario

    r = run_scenario("paper-sine", [*AERO, "duration_s=3", "estimator.kind=truth",
                                    "planner.mpc.max_solve_time_s=5", "initial.heading_deg=0",
                                    "wind={speed_mps: 10, from_deg: 90}"])
    beta = np.degrees(np.arctan2(r.run.x_air[:, 4], np.linalg.norm(r.run.x_air[:, 3:6],
                                                                     axis=1)))
    assert np.max(np.abs(beta)) < 5.0
    assert np.max(np.abs(np.degrees(r.run.x[:, 11]))) < 30.0
    assert r.metrics["replan"]["failures"] == 0


def test_rigid_body_plant_step_is_rk4_step_bit_for_bit():
    from boresight.aircraft import rk4_step
    from boresight.plant.rigid_body import RigidBodyPlant

    plant = RigidBodyPlant(P)
    plant.reset()
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = level_state(*rng.uniform(-100, 100, 2), 120, 20, rng.uniform(-3, 3),
                        rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3))
        x[3:6] += rng.uniform(-2, 2, 3)
        x[9:] = rng.uniform(-0.5, 0.5, 3)
        u = rng.uniform(-50, 50, 6)
        np.testing.assert_array_equal(plant.step(x, u, np.zeros(3), 0.02),
                                      rk4_step(x, u, P, 0.02))
