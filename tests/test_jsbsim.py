"""The JSBSim plant (the 'jsbsim' extra): the state adapter against JSBSim's own outputs and
plain kinematics, the J-3 Cub's mass and inertia against its XML converted by hand, a trimmed
flight staying trimmed, the identified response and lift curve, the Cub's envelope in a
scenario, and a short closed loop through the pipeline."""

from __future__ import annotations

import math

import numpy as np
import pytest
from optional import need

from boresight.aircraft import AircraftParams, Envelope, air_relative, level_state
from boresight.config import ScenarioError, load_scenario
from boresight.config.aircraft import EnvelopeSpec, build_envelope
from boresight.planning.mpc.layout import U_SCALE, input_scale

LB, IN, SLUG_FT2 = 0.45359237, 0.0254, 14.593902937206364 * 0.3048**2
FT = 0.3048


@pytest.fixture(scope="module")
def plant():
    need("jsbsim", "jsbsim")
    from boresight.plant.jsbsim import JSBSimPlant

    return JSBSimPlant("J3Cub")


@pytest.fixture(scope="module")
def built():
    need("jsbsim", "jsbsim")
    from boresight.config.plant import build_plant

    sc = load_scenario("paper-sine", ["plant.kind=jsbsim", "initial.altitude_m=300",
                                      "initial.airspeed_mps=25"])
    return build_plant(sc.plant, sc.aircraft, sc.initial)


def _hold(plant, x, seconds, wind=None, dt=0.02):
    """Fly ``seconds`` holding the trimmed surfaces; the states of every step."""
    wind = np.zeros(3) if wind is None else wind
    delta = plant.delta.copy()
    xs = [x]
    for _ in range(round(seconds / dt)):
        xs.append(plant.step(xs[-1], delta, wind, dt))
    return np.array(xs)


# --- the state adapter ---------------------------------------------------------------------
def test_start_is_where_it_was_asked_and_trimmed_level(plant):
    x0 = plant.start(level_state(120.0, -80.0, 300.0, 25.0, math.radians(30.0)))
    assert x0[0:3] == pytest.approx([120.0, -80.0, -300.0], abs=1e-3)    # metres, NED
    assert np.linalg.norm(x0[3:6]) == pytest.approx(25.0, abs=1e-3)     # m/s, not ft/s
    assert x0[6] == pytest.approx(0.0, abs=math.radians(0.1))
    assert x0[8] == pytest.approx(math.radians(30.0), abs=1e-6)
    assert x0[7] == pytest.approx(math.atan2(x0[5], x0[3]), abs=1e-6)   # level: pitch = alpha
    assert x0[9:12] == pytest.approx(np.zeros(3), abs=1e-6)


def test_level_flight_advances_along_the_heading_at_the_airspeed(plant):
    psi = math.radians(30.0)
    x0 = plant.start(level_state(0.0, 0.0, 300.0, 25.0, psi))
    xs = _hold(plant, x0, 10.0)
    d = xs[-1, 0:2] - xs[0, 0:2]
    assert np.linalg.norm(d) == pytest.approx(250.0, rel=5e-3)          # 10 s at 25 m/s
    assert math.atan2(d[1], d[0]) == pytest.approx(psi, abs=math.radians(0.3))
    assert np.ptp(xs[:, 2]) < 1.0                                        # level
    assert np.max(np.abs(np.degrees(xs[:, 6]))) < 0.5
    assert np.degrees(xs[:, 8]) == pytest.approx(30.0, abs=0.3)


def test_state_reads_jsbsim_in_si_units(plant):
    x0 = plant.start(level_state(0.0, 0.0, 200.0, 25.0, 0.5))
    x = plant.step(x0, plant.delta, np.zeros(3), 0.02)
    fdm = plant._fdm
    assert x[3] == pytest.approx(fdm["velocities/u-fps"] * FT)
    assert x[5] == pytest.approx(fdm["velocities/w-fps"] * FT)
    assert x[7] == pytest.approx(fdm["attitude/theta-rad"])
    assert -x[2] == pytest.approx(fdm["position/h-sl-ft"] * FT)
    assert fdm.get_delta_t() * 3 == pytest.approx(0.02)      # 3 JSBSim steps per plant step


def test_yaw_stays_continuous_across_north(plant):
    x0 = plant.start(level_state(0.0, 0.0, 200.0, 25.0, math.radians(-170.0)))
    assert x0[8] == pytest.approx(math.radians(-170.0), abs=1e-6)     # JSBSim says 190 deg
    xs = _hold(plant, x0, 1.0)
    assert np.max(np.abs(np.diff(xs[:, 8]))) < 0.01


def test_wind_is_the_velocity_of_the_air(plant):
    wind = np.array([4.0, -3.0, 0.0])
    x0 = plant.start(level_state(0.0, 0.0, 200.0, 25.0, 0.3))
    x = _hold(plant, x0, 0.5, wind)[-1]
    fdm = plant._fdm
    aero = np.array([fdm[f"velocities/{c}-aero-fps"] for c in "uvw"]) * FT
    assert air_relative(x, wind)[3:6] == pytest.approx(aero, abs=1e-6)


def test_a_start_in_a_crosswind_is_trimmed_in_the_air_mass(plant):
    """Started in 10 m/s of wind across its nose the Cub flies its airspeed and heading
    relative to the air, without sideslip, and stays there on its trimmed controls."""
    from boresight.plant.wind import steady_wind_ned

    wind = steady_wind_ned(10.0, 120.0)
    x0 = plant.start(level_state(0.0, 0.0, 300.0, 25.0, math.radians(30.0)), wind)
    xa = air_relative(x0, wind)
    assert np.linalg.norm(xa[3:6]) == pytest.approx(25.0, abs=1e-3)
    assert x0[8] == pytest.approx(math.radians(30.0), abs=1e-6)
    assert xa[4] == pytest.approx(0.0, abs=1e-3)                       # no sideslip
    xs = _hold(plant, x0, 10.0, wind)
    xa = air_relative(xs.T, wind[:, None]).T
    assert np.ptp(np.linalg.norm(xa[:, 3:6], axis=1)) < 0.2
    assert np.max(np.abs(np.degrees(np.arctan2(xa[:, 4], xa[:, 3])))) < 0.5
    assert np.ptp(xs[:, 2]) < 2.0 and np.degrees(np.ptp(xs[:, 8])) < 0.5
    d = xs[-1, 0:2] - xs[0, 0:2]                          # the ground track: air + wind
    air = 25.0 * np.array([math.cos(math.radians(30.0)), math.sin(math.radians(30.0))])
    np.testing.assert_allclose(d / 10.0, air + wind[:2], atol=0.3)


def test_a_trimmed_flight_stays_trimmed(plant):
    x0 = plant.start(level_state(0.0, 0.0, 300.0, 28.0, 1.0))
    xs = _hold(plant, x0, 20.0)
    va = np.linalg.norm(xs[:, 3:6], axis=1)
    assert np.ptp(va) < 0.2
    assert np.ptp(xs[:, 2]) < 2.0
    assert np.max(np.abs(np.degrees(xs[:, 6:8] - xs[0, 6:8]))) < 0.5
    assert np.max(np.abs(np.degrees(xs[:, 9:12]))) < 0.5


def test_reset_flies_the_same_flight_again(plant):
    x0 = plant.start(level_state(0.0, 0.0, 300.0, 25.0, 0.0))
    cmd = plant.delta + np.array([0.0, 0.02, 0.0, 0.1])
    a = plant.step(x0, cmd, np.zeros(3), 0.02)
    plant.reset()
    assert np.array_equal(plant.step(x0, cmd, np.zeros(3), 0.02), a)


# --- the Cub's own numbers ------------------------------------------------------------------
def test_mass_and_inertia_from_the_xml_by_hand(plant):
    """J3Cub.xml: empty 765 lb at CG (-3.94, 0, -22.83) in, pilot 137.22 lb at (20.87, 0,
    -36.22) in, fuel 65 lb at the origin; ixx, iyy, izz = 538.01, 386.81, 871.03 slug ft^2 about
    the empty CG, no ixz. Each mass adds m d^2 about the loaded CG (structural x aft, z up)."""
    p = plant.params
    masses = [(765.0, (-3.94, -22.83)), (137.22, (20.87, -36.22)), (65.0, (0.0, 0.0))]
    m = sum(w for w, _ in masses) * LB
    assert p.mass == pytest.approx(438.7236, abs=1e-3)
    assert p.mass == pytest.approx(m)
    cx = sum(w * r[0] for w, r in masses) / 967.22
    cz = sum(w * r[1] for w, r in masses) / 967.22
    dx = [(cx - r[0]) * IN for _, r in masses]           # body x forward
    dz = [(cz - r[1]) * IN for _, r in masses]           # body z down
    mk = [w * LB for w, _ in masses]
    mk, dx, dz = np.array(mk), np.array(dx), np.array(dz)
    assert p.Jx == pytest.approx(538.01 * SLUG_FT2 + np.sum(mk * dz**2))
    assert p.Jy == pytest.approx(386.81 * SLUG_FT2 + np.sum(mk * (dx**2 + dz**2)))
    assert p.Jz == pytest.approx(871.03 * SLUG_FT2 + np.sum(mk * dx**2))
    assert p.Jxz == pytest.approx(np.sum(mk * dx * dz))
    assert p.Jxz < 0            # the pilot sits behind and below the CG
    assert (p.Jx, p.Jy, p.Jz) == pytest.approx((746.52, 562.48, 1201.92), abs=0.01)


def test_mass_and_inertia_agree_with_what_jsbsim_flies(plant):
    fdm, p = plant._design, plant.params
    assert p.mass == pytest.approx(fdm["inertia/mass-slugs"] * 14.593902937206364, rel=1e-6)
    for ours, prop in ((p.Jx, "ixx"), (p.Jy, "iyy"), (p.Jz, "izz")):
        assert ours == pytest.approx(fdm[f"inertia/{prop}-slugs_ft2"] * SLUG_FT2, rel=1e-6)
    # JSBSim's ixz is the (1, 3) element of its inertia matrix: minus Beard & McLain's J_xz
    assert p.Jxz == pytest.approx(-fdm["inertia/ixz-slugs_ft2"] * SLUG_FT2, rel=1e-6)


def test_surface_limits_are_the_cubs_flight_controls(plant):
    assert plant.actuators.max_deflection == pytest.approx((0.14, 0.31, 0.52))
    assert plant.wing_area == pytest.approx(178.5 * FT**2)


def test_the_cubs_envelope(built):
    e, p = built.envelope, built.params
    v_stall = e.airspeed_min / 1.3
    assert 15.0 < v_stall < 18.0                  # the Cub's 38 mph (17 m/s) at gross weight
    assert e.airspeed_min < 25.0 < e.airspeed_max < 47.0
    assert e.alpha_max == pytest.approx(0.75 * math.radians(12.5), abs=math.radians(0.3))
    assert math.radians(30.0) < e.p_max < math.radians(80.0)
    assert e.fx_min < 0.0 < e.fx_max < 0.15 * p.mass * p.gravity     # 65 hp for 439 kg
    assert 0.0 < e.fy_max < 300.0                                     # no flat turns
    ref = Envelope()
    assert e.l_max / p.Jx == pytest.approx(ref.l_max / AircraftParams.aerosonde().Jx)
    assert e.fz_min / p.mass == pytest.approx(ref.fz_min / 13.5)


def test_the_response_and_lift_curve_identified_through_jsbsim(built):
    r = built.inner_loop.response
    assert r.a_phi1 > 0 and r.a_phi2 > 0                 # roll damping; aileron rolls right
    assert r.a_theta1 > 0 and r.a_theta2 > 0 and r.a_theta3 < 0   # elevator pitches down
    assert r.a_r2 < 0                                    # rudder yaws the nose left
    assert r.a_V2 == pytest.approx(2.4, rel=0.2)          # m/s^2 per unit throttle, settled
    k0, k1 = built.plant.lift_curve()
    p = built.params
    assert np.all(np.abs(r.trim_elevator) < 0.14) and np.all(np.diff(r.trim_airspeed) > 0)
    t = built.plant.trim(25.0, 300.0)
    assert (k0 + k1 * t.alpha) * 25.0**2 == pytest.approx(p.mass * p.gravity, rel=0.03)


# --- settings ------------------------------------------------------------------------------
def test_an_airframe_envelope_keeps_the_settings_a_scenario_changes():
    own = Envelope(airspeed_min=21.0, airspeed_max=40.0, roll_max=0.7)
    env = build_envelope(EnvelopeSpec(roll_max_deg=30.0), own)
    assert env.roll_max == pytest.approx(math.radians(30.0))
    assert (env.airspeed_min, env.airspeed_max) == (21.0, 40.0)
    assert build_envelope(EnvelopeSpec()) == Envelope()


def test_the_input_scale_is_the_aerosondes_and_grows_with_the_aircraft():
    assert np.array_equal(input_scale(AircraftParams.aerosonde()), U_SCALE)
    big = AircraftParams(mass=27.0, Jx=0.8244 * 3, Jy=1.135, Jz=1.759 * 2, Jxz=0.0)
    assert input_scale(big) == pytest.approx(U_SCALE * [2, 2, 2, 3, 1, 2])


def test_an_unknown_aircraft_is_one_line_naming_the_setting():
    need("jsbsim", "jsbsim")
    with pytest.raises(ScenarioError, match=r"plant\.jsbsim_aircraft: JSBSim has no aircraft "
                                            r"'NoSuchPlane'") as err:
        load_scenario("paper-sine", ["plant.kind=jsbsim", "plant.jsbsim_aircraft=NoSuchPlane"])
    assert "\n" not in str(err.value) and "J3Cub" in str(err.value)


def test_a_mass_override_is_refused_for_a_jsbsim_aircraft():
    with pytest.raises(ScenarioError, match=r"aircraft\.mass_kg"):
        load_scenario("paper-sine", ["plant.kind=jsbsim", "aircraft.mass_kg=500"])


def test_a_start_outside_the_cubs_envelope_names_the_setting():
    need("jsbsim", "jsbsim")
    from boresight.sim.build import build_setup

    sc = load_scenario("paper-sine", ["plant.kind=jsbsim"])      # 22 m/s is fine for both...
    assert sc.initial.airspeed_mps == 22.0
    slow = load_scenario("paper-sine", ["plant.kind=jsbsim", "initial.airspeed_mps=16"])
    with pytest.raises(ScenarioError, match=r"initial\.airspeed_mps: 16 is outside the "
                                            r"J3Cub's airspeeds"):
        build_setup(slow)


# --- a closed loop ---------------------------------------------------------------------------
def test_a_short_closed_loop_through_the_pipeline():
    need("jsbsim", "jsbsim")
    from boresight.pipeline import run_scenario

    res = run_scenario("paper-sine", ["plant.kind=jsbsim", "initial.altitude_m=300",
                                      "initial.airspeed_mps=25", "duration_s=10",
                                      "planner.kind=baseline", "planner.baseline.airspeed_mps=25"])
    run, m = res.run, res.metrics
    assert run.info.plant == "jsbsim-J3Cub"
    assert run.info.envelope.airspeed_min > 20.0                 # the Cub's, not the Aerosonde's
    assert np.all(np.isfinite(run.x)) and np.all(np.isfinite(run.surfaces))
    va = np.linalg.norm(run.x[:, 3:6], axis=1)
    assert 20.0 < va.min() and va.max() < 32.0
    assert np.ptp(run.x[:, 2]) < 40.0
    assert np.all(np.abs(run.surfaces[:, :3]) <= np.array([0.14, 0.31, 0.52]) + 1e-9)
    assert 0.0 <= m["fraction_in_view"] <= 1.0


def test_the_mpc_plans_the_cub_with_its_own_mass_envelope_and_lift():
    need("jsbsim", "jsbsim")
    from boresight.sim.build import build_setup

    sc = load_scenario("paper-sine", ["plant.kind=jsbsim", "initial.altitude_m=300",
                                      "initial.airspeed_mps=25", "planner.mpc.jit=false"])
    setup = build_setup(sc)
    tr = setup.planner.tr
    assert tr.params == setup.params and tr.params.mass == pytest.approx(438.72, abs=0.01)
    assert np.array_equal(tr.u_scale, input_scale(setup.params))
    assert tr.env.airspeed_min == setup.envelope.airspeed_min > 20.0
    assert tr.s.transcription.lift == setup.plant.lift_curve()
    scaled = np.r_[tr.lbw, tr.ubw].reshape(-1, 18)[:, 12:]     # the inputs, scaled
    assert np.max(np.abs(scaled)) <= 1.0 + 1e-9 and np.max(np.abs(scaled[:, 0])) > 0.2
    assert setup.x0[2] == pytest.approx(-300.0, abs=1e-3)     # the trimmed start


def test_the_cub_sine_builtin_flies_the_mpc_with_turn_back_planning():
    need("jsbsim", "jsbsim")
    from boresight.pipeline import run_scenario

    sc = load_scenario("cub-sine")
    assert sc.plant.kind == "jsbsim" and sc.planner.horizon.kind == "fixed"
    assert sc.planner.mpc.fine_nodes == 8 and sc.objective.weights.terminal_cos_xi == 4.0
    res = run_scenario("cub-sine", ["duration_s=10"])
    run, m = res.run, res.metrics
    assert run.info.plant == "jsbsim-J3Cub"
    assert m["replan"]["failures"] == 0                    # every replan flew its own solve
    assert m["fraction_in_view"] > 0.9                     # it starts with the target in view
    assert np.all(-run.x[:, 2] > 300.0)                    # it stays up where it was trimmed
