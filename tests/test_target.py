"""Tests for boresight.target: the paper §VI target model and the target motions."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from boresight.target import (
    ConstantTurn,
    RandomAgile,
    RecordedTrack,
    Sinusoid,
    StopAndGo,
    Straight,
    TargetMotion,
    TargetState,
    TargetTrack,
    TrackFileError,
    target_derivative,
    wrap_angle,
)
from boresight.target.model import predict_constant_velocity

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
RECORDED_T = np.array([0.0, 2.0, 5.0, 6.0, 10.0, 12.0])
RECORDED = RecordedTrack(
    RECORDED_T, [0.0, 10.0, 10.0, 14.0, 20.0, 22.0], [0.0, 0.0, 9.0, 9.0, -3.0, 1.0]
)


def make_motions() -> dict[str, TargetMotion]:
    return {
        "straight": Straight(100.0, -50.0, 12.0, 0.7),
        "sinusoid": Sinusoid(10.0, 20.0, 8.0, -2.0, amplitude=15.0, period=20.0),
        "turn": ConstantTurn(0.0, 0.0, 10.0, 2.5, turn_rate=-0.2),
        "agile": RandomAgile(50.0, 50.0, 8.0, 1.0, 100.0, np.random.default_rng(7)),
        "stopgo": StopAndGo(0.0, 0.0, 10.0, 0.4, go_s=8.0, stop_s=5.0, accel=2.0),
        "recorded": RECORDED,
        "sample": RecordedTrack.sample(),
    }


MOTIONS = make_motions()


def fd_velocity(m: TargetMotion, t: float, h: float = 1e-6) -> np.ndarray:
    tr = m.states([t - h, t + h])
    return np.array([tr.north[1] - tr.north[0], tr.east[1] - tr.east[0]]) / (2 * h)


# ---------------------------------------------------------------- model -------------------


@settings(database=None)
@given(st.floats(-1e6, 1e6, allow_nan=False))
def test_wrap_angle_range_and_equivalence(a: float) -> None:
    w = wrap_angle(a)
    assert isinstance(w, float)
    assert -np.pi < w <= np.pi
    assert np.cos(w) == pytest.approx(np.cos(a), abs=1e-9)
    assert np.sin(w) == pytest.approx(np.sin(a), abs=1e-9)


def test_wrap_angle_edges_and_arrays() -> None:
    assert wrap_angle(np.pi) == np.pi
    assert wrap_angle(-np.pi) == np.pi
    assert wrap_angle(3 * np.pi) == pytest.approx(np.pi)
    assert -np.pi < wrap_angle(-1e-300) <= 0.0
    out = wrap_angle(np.array([0.0, 2 * np.pi + 0.1, -np.pi - 0.1]))
    np.testing.assert_allclose(out, [0.0, 0.1, np.pi - 0.1], atol=1e-12)


def test_wrap_angle_of_a_scalar_has_the_bits_of_the_array_path() -> None:
    """Scalars take a faster path; it must give exactly what the array path gives (the filters'
    results, and so every run, do not change with it)."""
    rng = np.random.default_rng(3)
    xs = np.concatenate([rng.normal(0.0, 10.0, 20000), rng.uniform(-1e-15, 1e-15, 2000),
                         [np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 0.0, -0.0, 2 * np.pi, 1e300]])
    arrays = wrap_angle(xs)
    for scalars in ([wrap_angle(float(x)) for x in xs], [wrap_angle(np.array(x)) for x in xs]):
        assert np.array_equal(np.array(scalars).view(np.int64), arrays.view(np.int64))


def test_target_derivative_numeric_values_and_batch() -> None:
    x = np.array([1.0, 2.0, 10.0, np.pi / 2])
    np.testing.assert_allclose(target_derivative(x, [0.5, -0.1]), [0.0, 10.0, 0.5, -0.1],
                               atol=1e-14)
    xb = np.random.default_rng(0).normal(size=(4, 7))
    ub = np.random.default_rng(1).normal(size=(2, 7))
    d = target_derivative(xb, ub)
    assert d.shape == (4, 7)
    for k in range(7):
        np.testing.assert_array_equal(d[:, k], target_derivative(xb[:, k], ub[:, k]))
    assert target_derivative(xb, np.array([1.0, 2.0])).shape == (4, 7)  # broadcast u


def test_target_derivative_casadi_matches_numpy() -> None:
    xs, us = ca.SX.sym("x", 4), ca.SX.sym("u", 2)
    expr = target_derivative(xs, us)
    assert isinstance(expr, ca.SX) and expr.shape == (4, 1)
    f = ca.Function("f", [xs, us], [expr])
    rng = np.random.default_rng(3)
    for _ in range(20):
        x, u = rng.normal(size=4) * [100, 100, 10, 3], rng.normal(size=2)
        np.testing.assert_allclose(np.asarray(f(x, u)).ravel(), target_derivative(x, u),
                                   rtol=1e-15, atol=1e-15)


def test_constant_velocity_prediction_is_the_exact_u0_solution() -> None:
    x = np.array([3.0, -4.0, 7.0, 2.5])
    dt = 0.7
    np.testing.assert_allclose(
        predict_constant_velocity(x, dt),
        [3 + 7 * np.cos(2.5) * dt, -4 + 7 * np.sin(2.5) * dt, 7.0, 2.5], atol=1e-12)
    # the solution of the model with u = 0: a fine integration of target_derivative agrees
    y, n = x.copy(), 1000
    for _ in range(n):
        y = y + dt / n * target_derivative(y, np.zeros(2))
    np.testing.assert_allclose(predict_constant_velocity(x, dt), y, atol=1e-9)
    xs, ts = ca.SX.sym("x", 4), ca.SX.sym("dt")
    f = ca.Function("f", [xs, ts], [predict_constant_velocity(xs, ts)])
    np.testing.assert_allclose(np.asarray(f(x, dt)).ravel(), predict_constant_velocity(x, dt),
                               atol=1e-12)
    batch = np.column_stack([x, x + 1])
    np.testing.assert_allclose(predict_constant_velocity(batch, dt)[:, 1],
                               predict_constant_velocity(x + 1, dt), atol=1e-12)


def test_target_state_predicted_moves_along_its_heading() -> None:
    s = TargetState(t=2.0, north=10.0, east=-5.0, down=-3.0, speed=4.0, heading=0.6)
    p = s.predicted(4.5)
    assert p.t == 4.5 and (p.down, p.speed, p.heading) == (s.down, s.speed, s.heading)
    np.testing.assert_allclose(p.x, predict_constant_velocity(s.x, 2.5), atol=1e-12)
    assert (p.north, p.east) == pytest.approx((10.0 + 10.0 * np.cos(0.6),
                                               -5.0 + 10.0 * np.sin(0.6)))
    assert s.predicted(2.0) is s and s.predicted(1.0) is s   # never backwards


# ---------------------------------------------------------------- containers --------------


def test_state_and_track_containers() -> None:
    s = TargetState(t=1.0, north=2.0, east=3.0, down=4.0, speed=5.0, heading=0.5)
    np.testing.assert_array_equal(s.p_ned, [2.0, 3.0, 4.0])
    np.testing.assert_array_equal(s.x, [2.0, 3.0, 5.0, 0.5])
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.t = 2.0  # type: ignore[misc]
    tr = MOTIONS["straight"].states(np.linspace(0, 1, 5))
    assert len(tr) == 5 and tr.p_ned.shape == (5, 3) and tr.x.shape == (4, 5)
    with pytest.raises(ValueError, match="equal length"):
        TargetTrack(t=[0, 1], north=[0], east=[0, 1], down=[0, 0], speed=[0, 0],
                    heading=[0, 0])


@pytest.mark.parametrize("name", list(MOTIONS))
def test_state_matches_vectorized_states(name: str) -> None:
    m = MOTIONS[name]
    ts = np.linspace(-5.0, 130.0, 37)
    tr = m.states(ts)
    assert np.all(tr.speed >= 0.0)
    assert np.all((tr.heading > -np.pi) & (tr.heading <= np.pi))
    for k in (0, 5, 17, 36):
        s = m.state(float(ts[k]))
        assert s == tr[k]


@pytest.mark.parametrize("name", list(MOTIONS))
@settings(max_examples=60, deadline=None, database=None)
@given(t=st.floats(-10.0, 130.0))
def test_velocity_is_speed_times_heading(name: str, t: float) -> None:
    m = MOTIONS[name]
    if isinstance(m, RecordedTrack):  # velocity jumps at the samples
        assume(np.min(np.abs(m._t - t)) > 1e-4)
    s = m.state(t)
    expected = s.speed * np.array([np.cos(s.heading), np.sin(s.heading)])
    np.testing.assert_allclose(fd_velocity(m, t), expected, atol=5e-6)


# ---------------------------------------------------------------- analytic motions --------


@settings(database=None)
@given(n0=finite, e0=finite, v=st.floats(0, 50), psi=st.floats(-10, 10),
       t=st.floats(-100, 100))
def test_straight_exact(n0: float, e0: float, v: float, psi: float, t: float) -> None:
    s = Straight(n0, e0, v, psi, down=-2.0).state(t)
    assert s.north == pytest.approx(n0 + v * t * np.cos(psi), abs=1e-9)
    assert s.east == pytest.approx(e0 + v * t * np.sin(psi), abs=1e-9)
    assert (s.down, s.speed) == (-2.0, v)
    assert s.heading == pytest.approx(wrap_angle(psi))


def test_straight_known_values() -> None:
    tr = Straight(1.0, 2.0, 10.0, np.pi / 2).states([0.0, 3.0])
    np.testing.assert_allclose(tr.p_ned, [[1.0, 2.0, 0.0], [1.0, 32.0, 0.0]], atol=1e-12)


@pytest.mark.parametrize("heading", [0.0, 0.9, -2.5])
def test_sinusoid_offsets(heading: float) -> None:
    m = Sinusoid(5.0, -5.0, 7.0, heading, amplitude=12.0, period=16.0)
    f = np.array([np.cos(heading), np.sin(heading)])
    r = np.array([-np.sin(heading), np.cos(heading)])  # right of the heading
    for t, cross in [(0.0, 0.0), (4.0, 12.0), (8.0, 0.0), (12.0, -12.0)]:
        d = m.state(t).p_ned[:2] - [5.0, -5.0]
        assert d @ r == pytest.approx(cross, abs=1e-9)
        assert d @ f == pytest.approx(7.0 * t, abs=1e-9)
    quarter = m.state(4.0)  # turning point: velocity purely along track
    assert quarter.speed == pytest.approx(7.0) and quarter.heading == pytest.approx(heading)
    start = m.state(0.0)
    lat = 12.0 * 2 * np.pi / 16.0
    assert start.speed == pytest.approx(np.hypot(7.0, lat))
    assert start.heading == pytest.approx(wrap_angle(heading + np.arctan2(lat, 7.0)))


def test_sinusoid_right_means_east_when_heading_north() -> None:
    assert Sinusoid(0.0, 0.0, 5.0, 0.0, 3.0, 8.0).state(2.0).east == pytest.approx(3.0)


@pytest.mark.parametrize("turn_rate", [0.25, -0.1, 1.3])
def test_constant_turn_radius_and_heading_rate(turn_rate: float) -> None:
    v, psi0 = 9.0, 0.4
    m = ConstantTurn(3.0, 4.0, v, psi0, turn_rate)
    radius = v / abs(turn_rate)
    assert m.radius == pytest.approx(radius)
    center = np.array([3.0, 4.0]) + (v / turn_rate) * np.array([-np.sin(psi0), np.cos(psi0)])
    ts = np.linspace(0.0, 60.0, 301)
    tr = m.states(ts)
    dist = np.hypot(tr.north - center[0], tr.east - center[1])
    np.testing.assert_allclose(dist, radius, rtol=1e-12)
    np.testing.assert_allclose(np.diff(np.unwrap(tr.heading)) / np.diff(ts), turn_rate,
                               rtol=1e-9)
    full = m.state(2 * np.pi / abs(turn_rate))
    np.testing.assert_allclose(full.p_ned[:2], [3.0, 4.0], atol=1e-9)


@pytest.mark.parametrize("turn_rate", [0.0, 1e-13, -1e-9])
def test_constant_turn_straight_limit(turn_rate: float) -> None:
    ts = np.linspace(-20, 50, 15)
    a = ConstantTurn(1.0, 2.0, 11.0, -0.3, turn_rate).states(ts)
    b = Straight(1.0, 2.0, 11.0, -0.3).states(ts)
    np.testing.assert_allclose(a.p_ned, b.p_ned, atol=1e-6)
    assert ConstantTurn(0, 0, 1, 0, 0.0).radius == np.inf


def test_stop_and_go_profile() -> None:
    v, a, go, stop = 10.0, 2.0, 8.0, 5.0
    m = StopAndGo(0.0, 0.0, v, np.pi / 2, go_s=go, stop_s=stop, accel=a)
    assert m.period == pytest.approx(go + stop + 2 * v / a)
    s0, s1 = m.stop_window
    assert (s0, s1) == pytest.approx((go + v / a, go + v / a + stop))
    for cycle in range(3):
        off = cycle * m.period
        stopped = m.states(np.linspace(s0, s1, 50) + off)
        np.testing.assert_array_equal(stopped.speed, 0.0)
        assert np.ptp(stopped.east) < 1e-9 and np.ptp(stopped.north) < 1e-9
        cruising = m.states(np.linspace(0.0, go, 20) + off)
        np.testing.assert_allclose(cruising.speed, v)
        assert stopped.east[0] == pytest.approx((cycle + 1) * (v * go + v**2 / a) - v**2 / (2 * a))
    assert m.state(go + 1.0).speed == pytest.approx(v - a)  # braking
    assert m.state(s1 + 1.0).speed == pytest.approx(a)  # accelerating
    np.testing.assert_allclose(m.state(-m.period + 3.0).east, m.state(3.0).east
                               - (v * go + v**2 / a), atol=1e-9)


def test_invalid_parameters() -> None:
    with pytest.raises(ValueError):
        Straight(0, 0, -1.0, 0)
    with pytest.raises(ValueError):
        Sinusoid(0, 0, 1.0, 0, 1.0, period=0.0)
    with pytest.raises(ValueError):
        StopAndGo(0, 0, 1.0, 0, 1.0, 1.0, accel=0.0)
    with pytest.raises(ValueError):
        Straight(0, float("nan"), 1.0, 0)


# ---------------------------------------------------------------- random agile ------------


def agile(seed: int, **kw: float) -> RandomAgile:
    return RandomAgile(0.0, 0.0, 6.0, 0.3, 200.0, np.random.default_rng(seed), **kw)


def test_random_agile_reproducible_and_seed_dependent() -> None:
    ts = np.linspace(0.0, 200.0, 997)
    a, b, c = agile(11).states(ts), agile(11).states(ts), agile(12).states(ts)
    for f in ("north", "east", "speed", "heading"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert np.max(np.abs(a.north - c.north)) > 1.0


def test_random_agile_uses_only_given_rng() -> None:
    before = np.random.get_state()[1].copy()
    agile(1)
    np.testing.assert_array_equal(np.random.get_state()[1], before)
    with pytest.raises(TypeError):
        RandomAgile(0, 0, 1, 0, 10.0, 42)  # type: ignore[arg-type]


@pytest.mark.parametrize("seed", range(5))
def test_random_agile_bounds(seed: int) -> None:
    kw = dict(max_accel=2.0, max_turn_rate=0.4, speed_min=3.0, speed_max=9.0)
    m = agile(seed, **kw)
    g = m.grid
    h = np.diff(g.t)
    assert np.all(h <= m.dt + 1e-12) and g.t[0] == 0.0 and g.t[-1] == 200.0
    assert np.all(np.abs(np.diff(np.unwrap(g.heading))) <= 0.4 * h + 1e-12)
    assert np.all(np.abs(np.diff(g.speed)) <= 2.0 * h + 1e-12)
    tr = m.states(np.random.default_rng(seed).uniform(-10, 210, 2000))
    assert np.all((tr.speed >= 3.0) & (tr.speed <= 9.0))
    assert np.all((g.speed >= 3.0) & (g.speed <= 9.0))
    u = m.inputs(g.t[:-1])
    assert np.all(np.abs(u[0]) <= 2.0) and np.all(np.abs(u[1]) <= 0.4)
    at_bound = (g.speed[:-1] >= 9.0) & (u[0] > 0) | (g.speed[:-1] <= 3.0) & (u[0] < 0)
    assert not at_bound.any()  # u1 is zero while held at a bound


def test_random_agile_saturates_speed() -> None:
    m = RandomAgile(0, 0, 4.9, 0.0, 300.0, np.random.default_rng(5), max_accel=1.0,
                    speed_min=4.0, speed_max=5.0)
    g = m.grid
    assert g.speed.max() == pytest.approx(5.0) and g.speed.min() == pytest.approx(4.0)
    assert g.speed.max() <= 5.0 and g.speed.min() >= 4.0


def test_random_agile_matches_rk4_of_model() -> None:
    m = agile(3)
    g = m.grid
    x = g.x[:, 0].copy()
    x[3] = 0.3
    for k in range(len(g) - 1):
        h = g.t[k + 1] - g.t[k]
        u = m.inputs([g.t[k]])[:, 0]
        k1 = target_derivative(x, u)
        k2 = target_derivative(x + h / 2 * k1, u)
        k3 = target_derivative(x + h / 2 * k2, u)
        k4 = target_derivative(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    end = g[len(g) - 1]
    np.testing.assert_allclose(x[:3], end.x[:3], atol=1e-6)
    assert wrap_angle(x[3]) == pytest.approx(end.heading, abs=1e-9)


def test_random_agile_extrapolates_straight() -> None:
    m = agile(4)
    end, start = m.state(200.0), m.state(0.0)
    later = m.states([210.0, 250.0])
    np.testing.assert_allclose(later.speed, end.speed)
    np.testing.assert_allclose(later.heading, end.heading)
    step = end.speed * 50.0 * np.array([np.cos(end.heading), np.sin(end.heading)])
    np.testing.assert_allclose(later.p_ned[1, :2], end.p_ned[:2] + step, atol=1e-9)
    assert (start.north, start.east, start.speed) == (0.0, 0.0, 6.0)
    assert start.heading == pytest.approx(0.3)
    before = m.state(-10.0)
    np.testing.assert_allclose(before.p_ned[:2], -60.0 * np.array([np.cos(0.3), np.sin(0.3)]))


# ---------------------------------------------------------------- recorded track ----------


def test_recorded_interpolation_exact_at_midpoints() -> None:
    m = RECORDED
    mids = 0.5 * (RECORDED_T[:-1] + RECORDED_T[1:])
    tr = m.states(mids)
    np.testing.assert_allclose(tr.north, 0.5 * (m._n[:-1] + m._n[1:]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.east, 0.5 * (m._e[:-1] + m._e[1:]), rtol=0, atol=1e-12)
    assert (m.t0, m.t_end, m.duration) == (0.0, 12.0, 12.0)
    assert m.state(1.0).speed == pytest.approx(5.0) and m.state(1.0).heading == 0.0
    assert m.state(3.0).heading == pytest.approx(np.pi / 2)
    s = m.state(5.0)  # at a sample point: the segment starting there
    assert (s.speed, s.heading) == pytest.approx((4.0, 0.0))
    assert m.state(12.0).speed == pytest.approx(np.hypot(1.0, 2.0))


def test_recorded_outside_range_holds_position() -> None:
    m = RECORDED
    before, after = m.state(-5.0), m.state(20.0)
    assert (before.north, before.east, before.speed, before.heading) == (0.0, 0.0, 0.0, 0.0)
    assert (after.north, after.east, after.speed) == (22.0, 1.0, 0.0)
    assert after.heading == pytest.approx(np.arctan2(2.0, 1.0))


def test_recorded_stationary_segment_keeps_heading() -> None:
    m = RecordedTrack([0, 1, 2, 3], [0, 0, 0, 1], [0, 1, 1, 1])
    assert m.state(1.5).speed == 0.0
    assert m.state(1.5).heading == pytest.approx(np.pi / 2)


def test_recorded_csv_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(9)
    t = np.cumsum(rng.uniform(0.1, 2.0, 30))
    m = RecordedTrack(t, rng.normal(size=30) * 100, rng.normal(size=30) * 100,
                      rng.normal(size=30))
    path = tmp_path / "track.csv"
    m.to_csv(path)
    back = RecordedTrack.from_csv(path)
    q = np.linspace(t[0] - 1, t[-1] + 1, 333)
    a, b = m.states(q), back.states(q)
    for f in ("north", "east", "down", "speed", "heading"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))


def test_recorded_csv_column_order_whitespace_extra(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_text(" east , speed,T ,north\n# comment\n0, 9, 0, 0\n\n3, 9, 1, 4\n")
    m = RecordedTrack.from_csv(str(path))
    s = m.state(0.5)
    assert (s.north, s.east, s.down) == pytest.approx((2.0, 1.5, 0.0))
    assert s.speed == pytest.approx(5.0)


def test_sample_track_file() -> None:
    m = RecordedTrack.sample()
    assert (m.t0, m.duration) == (0.0, 120.0)
    assert len(m._t) == 61
    assert m.state(5.0).speed == pytest.approx(8.0) and m.state(5.0).heading == 0.0
    assert m.state(50.0).heading == pytest.approx(np.pi / 2, abs=0.05)  # turned right
    assert np.all(m.states(np.linspace(0, 120, 241)).speed < 12.0)


HEAD = "t,north,east\n"
BAD_FILES = [
    ("missing", None, "file not found"),
    ("empty", "", "empty"),
    ("blank", "  \n\n", "empty"),
    ("header_only", HEAD, "at least 2 data rows, found 0"),
    ("one_row", HEAD + "0,1,2\n", "at least 2 data rows, found 1"),
    ("no_north", "t,east,x\n0,1,2\n1,2,3\n", "missing required column 'north' (columns "
     "found: t, east, x)"),
    ("no_t", "time,north,east\n0,1,2\n1,2,3\n", "missing required column 't'"),
    ("text", HEAD + "0,0,0\n1,abc,0\n", "row 2 (line 3): non-numeric value 'abc' in "
     "column 'north'"),
    ("blank_cell", HEAD + "0,0,0\n1,,0\n", "non-numeric value ''"),
    ("nan", HEAD + "0,0,0\n1,0,nan\n", "row 2 (line 3): non-finite value 'nan'"),
    ("inf", HEAD + "0,inf,0\n1,0,0\n", "non-finite"),
    ("repeat_t", HEAD + "0,0,0\n1,1,0\n1,2,0\n", "row 3 (line 4): time not strictly"),
    ("back_t", HEAD + "0,0,0\n2,1,0\n1,2,0\n", "not strictly increasing"),
    ("short_row", HEAD + "0,0,0\n1,1\n", "missing value for column 'east'"),
    ("duplicate", "t,north,east,north\n0,0,0,0\n1,1,1,1\n", "duplicate column 'north'"),
    ("binary", b"\xff\xfe\x00\x81", "cannot read"),
    ("directory", "DIR", "cannot read"),
]


@pytest.mark.parametrize("content,keyword", [b[1:] for b in BAD_FILES],
                         ids=[b[0] for b in BAD_FILES])
def test_recorded_bad_csv(tmp_path: Path, content: str | bytes | None, keyword: str) -> None:
    path = tmp_path / "bad.csv"
    if content == "DIR":
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    with pytest.raises(TrackFileError) as info:
        RecordedTrack.from_csv(path)
    msg = str(info.value)
    assert keyword in msg
    assert str(path) in msg and "\n" not in msg
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "t,north,east,keyword",
    [
        ([0, 1, 2], [0, 1], [0, 1, 2], "equal length"),
        ([0], [0], [0], "at least 2"),
        ([0, 1], [0, np.nan], [0, 1], "non-finite"),
        ([0, 1], [0, 1], [np.inf, 1], "non-finite"),
        ([0, 2, 1], [0, 1, 2], [0, 1, 2], "sample 2: time not strictly increasing"),
        ([0, 1], ["a", 1], [0, 1], "non-numeric"),
    ],
)
def test_recorded_bad_arrays(t: list, north: list, east: list, keyword: str) -> None:
    with pytest.raises(TrackFileError, match=keyword):
        RecordedTrack(t, north, east)
