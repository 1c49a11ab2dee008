"""The link's messages against pymavlink's own encoder, decoder and quaternion: what goes on the
wire (quaternion convention, type_mask bits, units), the state adapter against the plant it
describes, the clock sync, the injected faults and the flight-mode numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from optional import need

need("pymavlink", "mavlink")

from boresight.aircraft import AircraftParams, Envelope, level_state, ned_velocity  # noqa: E402
from boresight.frames import R_bv, euler_rates  # noqa: E402
from boresight.link.faults import LinkFaults, parse_window  # noqa: E402
from boresight.link.modes import ARDUPILOT, PX4, flavour_of  # noqa: E402
from boresight.link.setpoints import airspeed_demand, thrust_for_airspeed  # noqa: E402
from boresight.link.state import (  # noqa: E402
    StateAdapter,
    attitude_message,
    home_message,
    position_message,
    wind_message,
)
from boresight.link.timesync import TimeSync  # noqa: E402
from boresight.link.wire import (  # noqa: E402
    Home,
    attitude_target_msg,
    connect,
    detection_msg,
    euler_to_quaternion,
    mavlink,
    quaternion_to_euler,
    read_attitude_target,
    read_detection,
)
from boresight.planning.autopilot import Autopilot  # noqa: E402
from boresight.plant.rigid_body import RigidBodyPlant  # noqa: E402

_, ML = mavlink()
RNG = np.random.default_rng(7)


def _wire(msg):
    """``msg`` packed as MAVLink 2 by one endpoint and parsed back by another."""
    tx = ML.MAVLink(None, srcSystem=1, srcComponent=191)
    buf = msg.pack(tx)
    assert buf[0] == 0xFD                      # MAVLink 2 framing
    out = ML.MAVLink(None).parse_buffer(buf)
    assert out is not None and len(out) == 1
    return out[0]


def _enc():
    return ML.MAVLink(None, srcSystem=1, srcComponent=1)


def test_quaternion_is_pymavlinks_and_rotates_body_into_ned():
    from pymavlink.quaternion import QuaternionBase

    for _ in range(50):
        eul = RNG.uniform([-1.5, -1.4, -3.1], [1.5, 1.4, 3.1])
        q = euler_to_quaternion(*eul)
        np.testing.assert_allclose(q, QuaternionBase(list(eul)).q, atol=1e-12)
        np.testing.assert_allclose(QuaternionBase(list(q)).dcm, R_bv(*eul), atol=1e-12)
        np.testing.assert_allclose(quaternion_to_euler(q), eul, atol=1e-12)
    assert euler_to_quaternion(0.0, 0.0, 0.0) == (1.0, 0.0, 0.0, 0.0)   # zero rotation


def test_attitude_target_type_mask_bits_and_units_through_pymavlink():
    roll, pitch, yaw = math.radians(25.0), math.radians(-8.0), math.radians(170.0)
    m = _wire(attitude_target_msg(_enc(), (1, 1), 123456, roll, pitch, yaw, (0.1, -0.2, 0.3),
                                  0.42))
    assert m.get_type() == "SET_ATTITUDE_TARGET" and m.type_mask == 0
    assert (m.target_system, m.target_component, m.time_boot_ms) == (1, 1, 123456)
    from pymavlink.quaternion import QuaternionBase

    np.testing.assert_allclose(QuaternionBase(list(m.q)).euler, (roll, pitch, yaw), atol=1e-6)
    np.testing.assert_allclose((m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate),
                               (0.1, -0.2, 0.3), atol=1e-7)       # rad/s, as sent
    assert m.thrust == pytest.approx(0.42, abs=1e-7)
    t = read_attitude_target(m)
    assert t.rates == pytest.approx((0.1, -0.2, 0.3), abs=1e-7) and t.attitude
    assert (t.roll, t.pitch, t.yaw) == pytest.approx((roll, pitch, yaw), abs=1e-6)

    # left out: the rates (a guidance law's setpoint) and the throttle; the bits are pymavlink's
    m = _wire(attitude_target_msg(_enc(), (1, 1), 0, roll, pitch, yaw, None, None))
    rates = (ML.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
             | ML.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
             | ML.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
    assert m.type_mask == rates | ML.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE == 7 | 64
    assert not m.type_mask & ML.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
    t = read_attitude_target(m)
    assert t.rates is None and t.thrust is None
    # the thrust is normalised: what is out of range is clipped, not wrapped
    assert _wire(attitude_target_msg(_enc(), (1, 1), 0, 0, 0, 0, None, 1.7)).thrust == 1.0
    # an attitude-ignored setpoint is read as such
    m.type_mask |= ML.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
    assert not read_attitude_target(m).attitude


def test_detections_as_normalised_image_points():
    m = _wire(detection_msg(_enc(), np.array([320.0, 720.0]), 1280, 960))
    assert m.get_type() == "CAMERA_TRACKING_IMAGE_STATUS"
    assert m.tracking_status == ML.CAMERA_TRACKING_STATUS_FLAGS_ACTIVE
    assert m.tracking_mode == ML.CAMERA_TRACKING_MODE_POINT
    assert m.target_data == ML.CAMERA_TRACKING_TARGET_DATA_IN_STATUS
    assert (m.point_x, m.point_y) == pytest.approx((0.25, 0.75))
    np.testing.assert_allclose(read_detection(m, 1280, 960), [320.0, 720.0], atol=1e-3)
    m = _wire(detection_msg(_enc(), None, 1280, 960))
    assert m.tracking_status == ML.CAMERA_TRACKING_STATUS_FLAGS_IDLE
    assert math.isnan(m.point_x) and read_detection(m, 1280, 960) is None


def _flown_states(n=250):
    """States of the rigid body in a banked, climbing, turning flight (rates non-zero)."""
    params, env = AircraftParams.aerosonde(), Envelope()
    plant, ap = RigidBodyPlant(params), Autopilot(params, env)
    plant.reset()
    x = level_state(100.0, -50.0, 120.0, 22.0, math.radians(170.0))
    out = []
    for k in range(n):
        roll = math.radians(35.0) * math.sin(0.05 * k)
        x = plant.step(x, ap.control(x, roll, math.radians(6.0), 24.0), np.zeros(3), 0.02)
        out.append(x.copy())
    return out


@pytest.mark.parametrize("quaternion", [False, True], ids=["ATTITUDE", "ATTITUDE_QUATERNION"])
@pytest.mark.parametrize("global_position", [False, True],
                         ids=["LOCAL_POSITION_NED", "GLOBAL_POSITION_INT"])
def test_state_adapter_gives_back_the_plants_state(quaternion, global_position):
    home = Home(47.4, 8.5, 500.0)
    ad = StateAdapter()
    if global_position:
        ad.feed(_wire(home_message(_enc(), home)))
    states = _flown_states()
    # GLOBAL_POSITION_INT: 1e-7 deg (1.1 cm) and cm/s per axis (0.87 cm/s as a vector)
    pos_tol, vel_tol = (0.03, 0.009) if global_position else (1e-3, 1e-4)
    for k, x in enumerate(states):
        ms = 20 * k
        assert ad.feed(_wire(attitude_message(_enc(), ms, x, quaternion))) is None
        pm = _wire(position_message(_enc(), ms, x, home if global_position else None))
        if not global_position:         # the message's own fields: NED metres, NED velocity
            np.testing.assert_allclose((pm.x, pm.y, pm.z), x[0:3], atol=1e-3)
            np.testing.assert_allclose((pm.vx, pm.vy, pm.vz), ned_velocity(x), atol=1e-5)
        st = ad.feed(pm, wall=1e6)     # far from any LOCAL_POSITION_NED: the global one is used
        assert st is not None and st.t == pytest.approx(ms * 1e-3)
        np.testing.assert_allclose(st.x[0:3], x[0:3], atol=pos_tol)
        np.testing.assert_allclose(st.x[3:6], x[3:6], atol=vel_tol)      # body velocity
        np.testing.assert_allclose(st.x[6:9], x[6:9], atol=2e-6)         # radians, yaw too
        np.testing.assert_allclose(st.x[9:12], x[9:12], atol=1e-6)       # body rates
    x = states[-1]
    # the rates on the wire are body rates, not Euler-angle rates (they differ when banked)
    assert abs(x[6]) > math.radians(10.0)
    assert np.max(np.abs(euler_rates(*x[6:8], *x[9:12]) - x[9:12])) > 1e-3


def test_state_adapter_unwraps_yaw_and_reads_the_wind():
    ad = StateAdapter()
    x = level_state(0.0, 0.0, 100.0, 20.0, 0.0)
    yaws = np.linspace(3.0, 9.5, 40)                       # two crossings of +-pi
    for k, psi in enumerate(yaws):
        x[8] = psi
        ad.feed(_wire(attitude_message(_enc(), k, x)))
        st = ad.feed(_wire(position_message(_enc(), k, x)))
        assert st.x[8] == pytest.approx(psi, abs=1e-6)
    ad.feed(_wire(wind_message(_enc(), 0, np.array([-3.0, 4.0, 0.0]), 100.0)))
    st = ad.feed(_wire(position_message(_enc(), 99, x)))
    np.testing.assert_allclose(st.wind, [-3.0, 4.0, 0.0], atol=1e-6)


def test_home_tangent_plane_round_trip():
    home = Home()
    for n, e, d in RNG.uniform(-3000.0, 3000.0, (20, 3)):
        np.testing.assert_allclose(home.to_ned(*home.to_geodetic(n, e, d)), (n, e, d),
                                   atol=1e-6)
    lat, lon, _ = home.to_geodetic(1000.0, 0.0, 0.0)        # 1 km north: 1/111.3 of a degree
    assert lat - home.lat_deg == pytest.approx(1000.0 / 111319.5, rel=1e-4)
    assert lon == home.lon_deg


def test_timesync_finds_rate_and_offset_and_follows_a_jump():
    ts = TimeSync()
    rate, offset, local = 3.0, 7.0, 100.0
    for _ in range(20):
        rtt = RNG.uniform(0.0005, 0.004)
        tc1, ts1 = ts.request(int(local * 1e9))
        remote = offset + rate * (local + rtt / 2)          # answered half way
        assert ts.answer(int(remote * 1e9), ts1, int((local + rtt) * 1e9))
        local += 0.1
    assert ts.rate == pytest.approx(rate, rel=1e-3)
    assert ts.remote(local) == pytest.approx(offset + rate * local, abs=2e-3)
    assert not ts.answer(123, 456, int(local * 1e9))        # not our request
    offset += 40.0                                          # the remote clock jumps
    for _ in range(6):
        _, ts1 = ts.request(int(local * 1e9))
        ts.answer(int((offset + rate * (local + 0.0005)) * 1e9), ts1, int((local + 0.001) * 1e9))
        local += 0.1
    assert ts.resets == 1 and ts.remote(local) == pytest.approx(offset + rate * local, abs=5e-3)


def test_faults_drop_delay_and_cut_the_link():
    inbound, _ = LinkFaults(loss=0.1, seed=3).channels()
    kept = sum(inbound.put(i, 0.0, 0.0) for i in range(20000))
    assert abs(kept / 20000 - 0.9) < 4 * math.sqrt(0.09 / 20000)
    assert inbound.stats()["lost"] == 20000 - kept

    ch, _ = LinkFaults(latency_s=0.05).channels()
    for i in range(10):
        ch.put(i, 0.02 * i, 0.02 * i)
    assert ch.due(0.0701, 0.0701) == [0, 1]                 # sent at 0 and 0.02
    assert ch.due(0.25, 0.25) == list(range(2, 10))         # in order

    ch, _ = LinkFaults(latency_s=0.05, down=((1.0, 2.0),)).channels()
    assert ch.put("before", 0.97, 0.97)                     # in flight when the link goes
    assert not ch.put("during", 1.5, 1.5)
    assert ch.due(1.1, 1.1) == [] and ch.stats()["lost_in_outage"] == 2
    assert ch.put("after", 2.0, 2.0) and ch.due(2.06, 2.06) == ["after"]
    assert ch.put("hold", 0.0, None) and ch.due(0.05, None) == ["hold"]  # no outage in a hold

    assert parse_window("10:13") == (10.0, 13.0)
    for bad in ("13:10", "x", "1:2:3", "-1:2"):
        with pytest.raises(ValueError, match="--link-down"):
            parse_window(bad)
    with pytest.raises(ValueError, match="--loss"):
        LinkFaults(loss=1.0)


def test_mode_numbers_of_px4_and_ardupilot():
    assert PX4.offboard_mode == 6 << 16 == 393216               # main mode 6 (OFFBOARD)
    assert PX4.loiter_mode == (4 << 16) | (3 << 24)             # AUTO / LOITER
    assert PX4.custom_mode(*PX4.offboard) == PX4.offboard_mode
    assert ARDUPILOT.offboard_mode == 15 and ARDUPILOT.loiter_mode == 12   # GUIDED, LOITER
    assert flavour_of(ML.MAV_AUTOPILOT_PX4) is PX4
    assert flavour_of(ML.MAV_AUTOPILOT_ARDUPILOTMEGA) is ARDUPILOT
    assert flavour_of(ML.MAV_AUTOPILOT_GENERIC) is None
    assert PX4.mode_name(PX4.offboard_mode) == "OFFBOARD"


def test_rigid_body_thrust_is_the_airspeed_demand_over_the_envelope():
    env = Envelope()
    for v in np.linspace(env.airspeed_min, env.airspeed_max, 7):
        assert airspeed_demand(thrust_for_airspeed(v, env), env) == pytest.approx(v)
    assert thrust_for_airspeed(env.airspeed_min - 5, env) == 0.0
    assert thrust_for_airspeed(env.airspeed_max + 5, env) == 1.0


@pytest.mark.parametrize("url, says", [
    ("udpout:127.0.0.1:70000", "outside 1-65535"), ("udpin:127.0.0.1:-5", "outside 1-65535"),
    ("tcpin:127.0.0.1:0", "outside 1-65535"), ("udpout:127.0.0.1:abc", "is not a number"),
    ("udpout:999.1.1.1:14560", "is not an IPv4 address"), ("udpin:14550", "HOST:PORT"),
    ("udp-out:1.2.3.4:5", "not a MAVLink connection string"),
])
def test_a_bad_connection_string_is_refused_with_what_is_wrong(url, says):
    with pytest.raises(ValueError, match=says):
        connect(url, 1, 191)


def test_a_good_connection_string_opens_a_link():
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:   # a free UDP port
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    conn = connect(f"udpin:127.0.0.1:{port}", 1, 191)
    assert conn.port.getsockname()[1] == port
    conn.close()
