"""MPC planner: closed loop on a slow target, plan/plant agreement, fallbacks that never raise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from boresight.aircraft import AircraftParams, Envelope, rk4_step
from boresight.camera import Camera, Mount
from boresight.estimation.base import Estimate
from boresight.objectives import Objective
from boresight.planning.horizon import DynamicHorizon, FixedHorizon
from boresight.planning.mpc import (
    MPCPlanner,
    MPCSettings,
    RecaptureSettings,
    RewardSettings,
    SolverSettings,
    TranscriptionSettings,
)
from boresight.planning.mpc.layout import INDEX, NG, NK, NODE_INDEX, NodeTargets
from boresight.planning.mpc.recapture import is_lost, sigma_positions, tau_from_uncertainty
from boresight.sim.closed_loop import Setup, initial_state, simulate
from boresight.target import Straight

#: the objective these tests were measured with (Method 1, eq. 20)
METHOD1 = Objective(method=1)


def settings(nodes=10, substeps=3, recapture=True, tau_uncertainty=None, **solver):
    """Small, uncompiled MPC settings (Method 1) so a test builds in about a second."""
    reward = RewardSettings() if tau_uncertainty is None else RewardSettings(
        tau_uncertainty=tau_uncertainty)
    return MPCSettings(transcription=TranscriptionSettings(nodes=nodes, substeps=substeps),
                       objective=METHOD1, reward=reward,
                       solver=SolverSettings(jit=False, **solver),
                       recapture=RecaptureSettings(enabled=recapture))


# small, uncompiled problem so the test builds in about a second
FAST = settings(max_solve_time_s=2.0)


@pytest.fixture(scope="module")
def parts():
    params, env = AircraftParams.aerosonde(), Envelope()
    cam = Camera(Mount.degrees(90.0), fov=math.radians(60.0), max_range=600.0)
    return params, env, cam


def _planner(parts, settings=FAST, horizon=None):
    params, env, cam = parts
    return MPCPlanner(params, env, cam, settings, horizon or FixedHorizon(10.0))


@pytest.fixture(scope="module")
def closed_loop_run(parts):
    params, env, cam = parts
    planner = _planner(parts)
    setup = Setup("slow", params, env, cam, Straight(0.0, 0.0, 3.0, 0.0), planner,
                  initial_state(north=-20.0, east=0.0, altitude=150.0, airspeed=18.0,
                                heading=0.0), duration=25.0)
    return simulate(setup)


def test_closed_loop_keeps_slow_target_in_view(closed_loop_run):
    run = closed_loop_run
    # measured 0.86 for this setup (the baseline pursuit planner gets 0.187)
    assert np.mean(run.visible) > 0.7
    stats = run.replans
    assert len(stats) == 25
    assert sum(bool(r["fallback"]) for r in stats) <= 2
    assert all(r["iterations"] >= 0 and r["time_ms"] > 0 for r in stats)


def test_closed_loop_never_leaves_the_envelope(closed_loop_run):
    """On the plant's own 0.02-s grid, every limit holds (what the README claims)."""
    run = closed_loop_run
    assert run.info.envelope.violations(run.x.T, run.u[:, :3].T, run.u[:, 3:].T) == {}


@pytest.mark.parametrize("hessian", ["exact", "convexified"])
def test_replans_repeat_exactly(parts, hessian):
    """Solves are capped by iterations, not wall time: the same replans give the same plans
    (with the convexified Hessian too, whose projection runs in LAPACK)."""
    x0 = initial_state(north=-50.0, east=10.0, altitude=120.0, airspeed=20.0, heading=0.0)
    tg = Straight(0.0, 0.0, 4.0, 0.0)
    runs = []
    for _ in range(2):
        planner = _planner(parts, settings(max_solve_time_s=2.0, hessian=hessian))
        x, plans = x0.copy(), []
        for k in range(3):
            plan = planner.plan(float(k), x, tg.state(float(k)))
            plans.append((plan.stats.iterations, plan.controls.copy()))
            x = plan.predicted_states[1].copy()   # move on along the plan
        runs.append(plans)
    for (it_a, u_a), (it_b, u_b) in zip(*runs, strict=True):
        assert it_a == it_b
        np.testing.assert_array_equal(u_a, u_b)


def test_plan_matches_plant(parts):
    params, env, cam = parts
    planner = _planner(parts)
    x0 = initial_state(north=-50.0, east=10.0, altitude=120.0, airspeed=20.0, heading=0.0)
    tgt = Straight(0.0, 0.0, 4.0, 0.0).state(0.0)
    plan = planner.plan(0.0, x0, tgt)
    assert not plan.stats.fallback
    assert plan.controls.shape == (10, 6) and plan.predicted_states.shape == (11, 12)
    assert plan.stats.iterations > 0 and plan.stats.time_s > 0
    # fly the plan on the 0.02-s plant for two nodes and compare with the prediction
    x, t = x0.copy(), 0.0
    for _ in range(int(round(2 * plan.node_dt / 0.02))):
        x = rk4_step(x, plan.control(t, x), params, 0.02)
        t += 0.02
    err = np.abs(x - plan.predicted_states[2])
    assert np.max(err[:3]) < 0.5        # metres
    assert np.max(err[6:9]) < 0.01      # rad


def test_unconverged_solve_flies_its_iterate_from_the_best_start(parts):
    """Zero iterations allowed: the solver returns the start it was given. From this state only
    the straight rollout keeps the envelope (the +-35 deg rollouts roll out of it), so it is the
    start; the iterate (= that rollout) is consistent and in the envelope, so it is flown as an
    unconverged solve: neither a success nor a fallback."""
    bad = settings(substeps=2, max_iter=0, max_cold_iter=0, max_first_iter=0)
    planner = _planner(parts, bad)
    x0 = initial_state(north=-50.0, east=10.0, altitude=120.0, airspeed=20.0, heading=0.0)
    tgt = Straight(0.0, 0.0, 4.0, 0.0).state(0.0)
    plan = planner.plan(0.0, x0, tgt)
    assert not plan.stats.success and not plan.stats.fallback
    assert plan.stats.status == "Maximum_Iterations_Exceeded" and plan.stats.iterations == 0
    assert plan.info["candidates"] == 3
    assert plan.info["start"] == "guess +0" and plan.info["flown"] == "solve"
    w, _ = planner.receding.rollout(x0, plan.node_dt, 0.0, 20.0)
    X, U = planner.tr.unpack(w)
    np.testing.assert_array_equal(plan.controls, U)
    np.testing.assert_array_equal(plan.predicted_states[1:], X)


def test_rejected_iterate_flies_the_best_candidate_in_the_envelope(parts, monkeypatch):
    """A solve whose iterate leaves the envelope is not flown: the best candidate that keeps it
    is, and the plan says which (not a success, not a fallback)."""
    import boresight.planning.mpc.planner as planner_module

    planner = _planner(parts, settings(substeps=2))
    x0 = initial_state(north=-50.0, east=10.0, altitude=120.0, airspeed=20.0, heading=0.0)
    tgt = Straight(0.0, 0.0, 4.0, 0.0).state(0.0)
    real = planner_module.solve

    def wild(*args, **kwargs):        # every iterate rolled far past the roll limit
        r = real(*args, **kwargs)
        w = r.w.reshape(planner.tr.N, 18).copy()
        w[:, 6] = math.radians(80.0)
        r.w, r.ok, r.best = w.ravel(), False, None
        return r

    monkeypatch.setattr(planner_module, "solve", wild)
    plan = planner.plan(0.0, x0, tgt)
    assert plan.info["flown"] == "guess +0" and plan.stats.status.startswith("guess +0 (")
    assert not plan.stats.success and plan.stats.fallback
    assert plan.feedback is not None            # a rollout flies as its autopilot law


def _boom(*args, **kwargs):
    raise RuntimeError("injected")


def _first_plan(planner):
    """The start of the fallback tests: a 4 m/s target 50 m ahead, the first (own) plan."""
    x0 = initial_state(north=-50.0, east=10.0, altitude=120.0, airspeed=20.0, heading=0.0)
    tg = Straight(0.0, 0.0, 4.0, 0.0)
    first = planner.plan(0.0, x0, tg.state(0.0))
    assert not first.stats.fallback
    return x0, tg, first


def test_fallback_on_exception_uses_shifted_plan_then_baseline(parts, monkeypatch):
    planner = _planner(parts, FAST, DynamicHorizon(t_max=10.0, t_min=6.0))
    x0, tg, first = _first_plan(planner)
    monkeypatch.setattr(planner.receding, "candidates", _boom)
    second = planner.plan(1.0, first.predicted_states[1], tg.state(1.0))
    assert second.stats.fallback and "shifted" in second.stats.status
    assert "injected" in second.stats.status
    np.testing.assert_allclose(second.control(1.0, x0), first.control(1.0 + 1e-9, x0))
    late = planner.plan(9.0, first.predicted_states[1], tg.state(9.0))   # too old to shift
    assert late.stats.fallback and "fallback" in late.stats.status
    assert np.all(np.isfinite(late.control(9.0, first.predicted_states[1])))


def test_after_the_fallback_planner_flew_the_next_replan_starts_from_what_flew(parts,
                                                                             monkeypatch):
    """Once the fallback guidance has flown, the old plan is neither shifted nor replayed, the
    next replan's last control is the guidance's, and its multistart shares the replan's
    deadline (not the start-up one)."""
    import boresight.planning.mpc.planner as planner_module

    planner = _planner(parts, settings(max_solve_time_s=None, first_deadline_s=1e4))
    _, tg, first = _first_plan(planner)
    with monkeypatch.context() as m:   # a failure with the old plan unsafe: the guidance flies
        m.setattr(planner.receding, "candidates", _boom)
        m.setattr(planner.receding, "safe_open_loop", lambda *a, **k: False)
        x1 = first.predicted_states[1]
        guided = planner.plan(1.0, x1, tg.state(1.0))
    assert guided.stats.fallback and guided.stats.status.startswith("fallback baseline")
    with monkeypatch.context() as m:   # failing again: the pre-guidance plan is not replayed
        m.setattr(planner.receding, "candidates", _boom)
        again = planner.plan(2.0, x1, tg.state(2.0))
    assert again.stats.status.startswith("fallback baseline"), again.stats.status
    deadlines = []
    solve = planner_module.solve

    def spy(*args, **kwargs):
        deadlines.append(kwargs["deadline"] - planner._t_start)
        return solve(*args, **kwargs)

    monkeypatch.setattr(planner_module, "solve", spy)
    back = planner.plan(3.0, x1, tg.state(3.0))
    np.testing.assert_allclose(planner._u_last, again.control(3.0 - 1e-6, x1))
    assert not np.allclose(planner._u_last, first.control(3.0 - 1e-6, x1))
    assert len(deadlines) >= 2                        # the multistart, from every guess
    assert max(deadlines) == pytest.approx(planner.budget_s)
    assert planner.budget_s == pytest.approx(0.8)     # 0.8 of the 1-s replan period
    assert not back.stats.status.startswith("fallback")


@pytest.mark.parametrize("period", [0.5, 1.0, 2.0])
def test_the_envelope_check_covers_the_open_loop_time_and_one_replan_period(parts, period):
    params, env, cam = parts
    planner = MPCPlanner(params, env, cam, FAST, FixedHorizon(10.0), replan_period=period)
    rc = planner.receding
    dt = 10.0 / planner.tr.N
    t_s, lens = planner.tr.node_times()
    ends = dt * (t_s + lens)
    n = rc.n_check(dt)
    reach = rc.s.max_open_loop_s + period
    assert ends[n - 1] >= reach - 1e-9 or n == planner.tr.N
    assert n == 1 or ends[n - 2] < reach + dt      # not more than one node past it


def test_parameters_not_constants(parts):
    # one built planner serves another camera mount / fov / range / envelope: only the
    # parameter vector and the bounds change (nothing is rebuilt)
    params, env, cam = parts
    planner = _planner(parts)
    side = Camera(Mount.degrees(30.0, 90.0), fov=math.radians(50.0), max_range=400.0)
    planner.camera = side
    x0 = initial_state(north=0.0, east=-150.0, altitude=120.0, airspeed=20.0, heading=0.0)
    tgt = Straight(0.0, 0.0, 0.0, 0.0).state(0.0)
    N = planner.tr.N
    path = NodeTargets(np.zeros((N, 2)), np.zeros((N, 2)), 0.0, np.zeros(N), np.zeros(N))
    p = planner.tr.parameters(x0, np.zeros(6), path, 1.0, 0.05, 0.001, planner.camera)
    assert p[INDEX["elevation"]] == pytest.approx(math.radians(30.0))
    assert p[INDEX["azimuth"]] == pytest.approx(math.radians(90.0))
    assert p[INDEX["fov"]] == pytest.approx(math.radians(50.0))
    assert p[INDEX["max_range"]] == 400.0
    # the planner's own solves are parameterised with the camera it holds now
    build, seen = planner.tr.parameters, []

    def spy(*args, **kwargs):
        p = build(*args, **kwargs)
        seen.append(p)
        return p

    planner.tr.parameters = spy
    plan = planner.plan(0.0, x0, tgt)
    assert not plan.stats.fallback
    assert seen
    for p in seen:
        assert p[INDEX["elevation"]] == pytest.approx(math.radians(30.0))
        assert p[INDEX["azimuth"]] == pytest.approx(math.radians(90.0))
        assert p[INDEX["fov"]] == pytest.approx(math.radians(50.0))
        assert p[INDEX["max_range"]] == 400.0


def test_lost_rule():
    on, off = RecaptureSettings(), RecaptureSettings(enabled=False)
    P = np.diag([40.0, 40.0, 1.0, 0.01])
    seen = Estimate(t=0.0, mean=[0, 0, 5, 0], cov=P, accepted=True, t_measured=0.0)
    unseen = Estimate(t=1.0, mean=[5, 0, 5, 0], cov=P, accepted=None, t_measured=0.0)
    assert not is_lost(0.0, seen, on)
    assert not is_lost(1.0, unseen, on)        # 1 s without a detection: not yet
    assert is_lost(2.5, unseen, on)            # > after_s = 2 s, trace 80 m^2 > 50 m^2
    sharp = Estimate(t=1.0, mean=[5, 0, 5, 0], cov=P / 10, accepted=None, t_measured=0.0)
    assert not is_lost(3.5, sharp, on)         # a blind turn-around: the prediction is sharp
    never = Estimate(t=0.0, mean=[0, 0, 5, 0], cov=P)   # a cue, never measured
    assert is_lost(0.0, never, on)
    wide = Estimate(t=0.0, mean=[0, 0, 5, 0], cov=np.diag([300.0, 300.0, 1, 0.1]),
                    accepted=True, t_measured=0.0)
    assert is_lost(0.0, wide, on)              # trace 600 m^2 > 400 m^2
    assert not is_lost(0.0, wide, off)
    assert is_lost(10.0, None, off) is False
    assert is_lost(10.0, None, on) is False    # the truth is never lost


def test_when_a_replan_scores_the_rollouts_beside_the_shifted_plan():
    from boresight.planning.mpc.receding import want_guesses
    cases = [(seen, lost, rejected) for seen in (True, False) for lost in (True, False)
             for rejected in (True, False)]
    for seen, lost, rejected in cases:
        assert want_guesses("always", seen, lost, rejected)
        assert not want_guesses("never", seen, lost, rejected)
        assert want_guesses("stuck", seen, lost, rejected) == rejected
        assert want_guesses("unseen", seen, lost, rejected) == (lost or rejected or not seen)
    # a blind turn-around (out of view, even lost to the filter) keeps the shifted plan
    assert not want_guesses("stuck", False, True, False)
    assert want_guesses("unseen", False, False, False)


def _expected_view(planner, plan, sigma_pos, weights):
    """Exact expected in-view fraction of the plan's node states over the sigma points."""
    cam = planner.camera
    X = plan.predicted_states[1:]
    tot = 0.0
    for i in range(sigma_pos.shape[0]):
        vis = [cam.sees(X[k, :3], X[k, 6:9], np.r_[sigma_pos[i, k], 0.0])
               for k in range(X.shape[0])]
        tot += weights[i] * np.mean(vis)
    return tot


def test_recapture_flies_toward_likely_target(parts):
    """Target last seen going north, then unseen for 3 s with an uncertain heading (it may
    have turned): the sigma-point objective keeps more of the predicted distribution in view
    than the mean-only objective, and the rule switches to it."""
    params, env, cam = parts
    x0 = initial_state(north=-60.0, east=0.0, altitude=80.0, airspeed=20.0, heading=0.0)
    est = Estimate(t=0.0, mean=[0.0, 0.0, 5.0, 0.0],
                   cov=np.diag([900.0, 900.0, 1.0, math.radians(90.0) ** 2]), accepted=False,
                   t_measured=-3.0)
    belief = est.to_target_state()
    on = _planner(parts)
    off = _planner(parts, settings(substeps=2, recapture=False, max_solve_time_s=2.0))
    build, params_on = on.tr.parameters, []
    on.tr.parameters = lambda *a, **kw: params_on.append(build(*a, **kw)) or params_on[-1]
    p_on = on.plan(0.0, x0, belief, estimate=est)
    # the solves used the sigma points and the tau widened by the estimate's spread
    extra = tau_from_uncertainty(on.s.reward.tau_uncertainty, cam.fov, 80.0, est)
    assert extra > 0.0 and params_on
    t_s, lens = on.tr.node_times()
    for p in params_on:
        pk = p[NG:].reshape(on.tr.N, NK)
        assert np.all(pk[:, NODE_INDEX["rho"]] == 1.0)
        assert p[INDEX["tau_rate"]] == pytest.approx(on.s.reward.tau_rate + extra, rel=1e-12)
        tau0 = pk[0, NODE_INDEX["tau"]]     # tau at each node start grows at that rate
        np.testing.assert_allclose(pk[:, NODE_INDEX["tau"]] - tau0,
                                   p[INDEX["tau_rate"]] * p[INDEX["dt"]] * t_s, rtol=1e-12)
    p_off = off.plan(0.0, x0, belief, estimate=est)
    assert p_on.info["recapture"] == 1.0 and p_off.info["recapture"] == 0.0
    pos, w = sigma_positions(0.0, p_on.node_dt * (t_s + lens), est, on.s.recapture)
    assert pos.shape == (9, 10, 2) and w.sum() == pytest.approx(1.0)
    e_on = _expected_view(on, p_on, pos, w)
    e_off = _expected_view(on, p_off, pos, w)
    # measured 0.76 (sigma points) vs 0.65 (mean only)
    assert e_on > e_off + 0.1


def test_a_slow_target_sharpens_the_reward(parts):
    """tau is tau_slow up to the first slow speed, tau from the second on, linear between; and
    the planner's warm solves are parameterised with the tau of the target it is given."""
    r = RewardSettings(tau=0.02, tau_slow=0.01, slow_speeds=(2.5, 5.0))
    assert [r.tau_at(v) for v in (0.0, 2.5, 3.75, 5.0, 9.0)] == pytest.approx(
        [0.01, 0.01, 0.015, 0.02, 0.02], abs=1e-15)
    assert r.tau_at(5.0) == 0.02 and r.tau_at(12.0) == 0.02        # exactly: moving targets
    assert RewardSettings(tau_slow=0.02).tau_at(0.0) == 0.02        # the old law, one tau
    planner = _planner(parts)
    x0 = initial_state(north=-60.0, east=0.0, altitude=150.0, airspeed=18.0, heading=0.0)
    build, seen = planner.tr.parameters, []

    def spy(*args, **kwargs):
        seen.append(args[4])                     # tau at the horizon's start
        return build(*args, **kwargs)

    planner.tr.parameters = spy
    for t, speed in ((0.0, 0.0), (1.0, 0.0), (2.0, 3.75), (3.0, 6.0)):
        seen.clear()
        planner.plan(t, x0, Straight(0.0, 0.0, speed, 0.0).state(t))
        warm = FAST.reward.tau_at(speed)
        assert warm in seen and set(seen) <= {warm, FAST.reward.tau_cold}
        x0 = planner._prev_plan.predicted_states[1].copy()
    # the speed that sets it: now, or its low-pass over 20 s if larger -- a target that only
    # pauses (9 s stopped after 30 s at 8 m/s) keeps the moving target's tau
    planner.reset()
    speeds = [planner.typical_speed(float(t), 8.0 if t < 30 else 0.0) for t in range(39)]
    assert speeds[29] == 8.0 and speeds[-1] == pytest.approx(8.0 * 0.95**9)
    assert FAST.reward.tau_at(speeds[-1]) == 0.02
    planner.reset()
    assert [planner.typical_speed(float(t), 0.3) for t in range(3)] == [0.3, 0.3, 0.3]


def test_a_target_the_wind_carries_is_a_slow_one(parts):
    """The aircraft turns in the air mass: what sets the slow target's reward is the target's
    speed through the air. 5 m/s north with 5 m/s of wind behind it stands still in the air
    (tau_slow); against the wind it moves at 10 m/s; wind-blind (None), its ground speed."""
    from boresight.planning.mpc.recapture import speed_through_air

    north, east = np.array([5.0, 0.0, 0.0]), np.array([0.0, 5.0, 0.0])
    assert speed_through_air(5.0, 0.0, north) == pytest.approx(0.0, abs=1e-12)
    assert speed_through_air(5.0, 0.0, -north) == pytest.approx(10.0)
    assert speed_through_air(5.0, 0.0, east) == pytest.approx(math.hypot(5.0, 5.0))
    assert speed_through_air(5.0, math.pi / 2, east) == pytest.approx(0.0, abs=1e-12)
    assert speed_through_air(5.0, 0.0, None) == 5.0
    x0 = initial_state(north=-60.0, east=0.0, altitude=150.0, airspeed=18.0, heading=0.0)
    target = Straight(0.0, 0.0, 5.0, 0.0).state(0.0)
    for wind, tau in ((None, FAST.reward.tau), (north, FAST.reward.tau_slow),
                      (-north, FAST.reward.tau)):
        planner = _planner(parts)
        build, seen = planner.tr.parameters, []

        def spy(*args, _build=build, _seen=seen, **kwargs):
            _seen.append(args[4])                # tau at the horizon's start
            return _build(*args, **kwargs)

        planner.tr.parameters = spy
        planner.plan(0.0, x0, target, wind=wind)
        planner.plan(1.0, planner._prev_plan.predicted_states[1].copy(),
                     Straight(0.0, 0.0, 5.0, 0.0).state(1.0), wind=wind)
        assert tau in seen and set(seen) <= {tau, FAST.reward.tau_cold}, (wind, seen)


def test_tau_grows_with_estimate_uncertainty(parts):
    """The widening follows the filter's own predicted spread: it scales with the factor, with
    the standard deviations of speed and heading (times the speed), and inversely with height;
    it is zero on the truth or with the factor off."""
    from boresight.estimation import ProcessModel

    fov = parts[2].fov
    cov = np.diag([1.0, 1.0, 0.3**2, math.radians(6.0) ** 2])
    est = Estimate(t=0.0, mean=np.array([0.0, 0.0, 5.0, 0.0]), cov=cov)
    base = tau_from_uncertainty(1.5, fov, 200.0, est)
    assert base > 0.0
    assert tau_from_uncertainty(3.0, fov, 200.0, est) == pytest.approx(2 * base, rel=1e-12)
    assert tau_from_uncertainty(1.5, fov, 400.0, est) == pytest.approx(base / 2, rel=1e-12)
    sure = Estimate(t=0.0, mean=est.mean, cov=cov / 4.0)
    assert tau_from_uncertainty(1.5, fov, 200.0, sure) == pytest.approx(base / 2, rel=1e-12)
    assert tau_from_uncertainty(1.5, fov, 200.0, None) == 0.0      # truth: the mean alone
    assert tau_from_uncertainty(0.0, fov, 200.0, est) == 0.0
    # the rate is how fast the filter's predicted position spread grows (no process noise)
    F = ProcessModel().F(est.mean, 10.0)
    grown = F @ cov @ F.T
    spread_rate = math.sqrt(np.trace(grown[:2, :2]) - np.trace(cov[:2, :2])) / 10.0
    assert base == pytest.approx(1.5 * math.sin(fov / 2) * spread_rate / 200.0, rel=1e-9)


def test_lost_rule_reads_the_last_measurement_of_any_frame():
    from boresight.planning.mpc.recapture import is_lost
    from boresight.planning.mpc.settings import RecaptureSettings

    s = RecaptureSettings(after_s=2.0)
    P = np.diag([40.0, 40.0, 1.0, 0.01])
    # detections were taken in between replans (last at 1.9 s); the frame at the replan
    # instant 2.0 s is a miss
    est = Estimate(t=2.0, mean=[0, 0, 5, 0], cov=P, accepted=None, t_measured=1.9)
    assert not is_lost(2.0, est, s)
    assert not is_lost(3.9, est, s)
    assert is_lost(4.0, est, s)
    assert is_lost(0.0, Estimate(t=0.0, mean=[0, 0, 5, 0], cov=np.diag([300.0, 300, 1, 0.1]),
                                 t_measured=0.0), s)     # trace 600 m^2 > 400 m^2
    assert not is_lost(9.0, est, RecaptureSettings(enabled=False))
    assert not is_lost(9.0, None, s)


def test_shifted_plan_starts_at_the_node_in_force():
    from boresight.planning.base import Plan, SolverStats, shift_plan

    U = np.arange(10 * 6, dtype=float).reshape(10, 6)
    plan = Plan(t0=0.0, horizon_s=6.25, node_dt=0.625, controls=U,
                stats=SolverStats(time_s=0.0))
    for t in (1.0, 1.2, 2.0, 3.1, 0.625, 1.25):
        sh = shift_plan(plan, t)
        assert sh.t0 <= t + 1e-9 < sh.t0 + sh.node_dt
        for dt in (0.0, 0.3, 0.7, 1.4):
            np.testing.assert_array_equal(sh.control(t + dt, None), plan.control(t + dt, None))
    # predicted states on their own (short near nodes) times: the setpoints stay the plan's
    rng = np.random.default_rng(0)
    ts = np.r_[0.0, np.cumsum([0.3, 0.3, 0.3, 0.3, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])]
    X = rng.normal(size=(11, 12))
    fine = Plan(t0=0.0, horizon_s=7.2, node_dt=0.3, controls=U, predicted_states=X,
                predicted_t=ts, stats=SolverStats(time_s=0.0))
    for t in (0.7, 1.5, 2.0):
        sh = shift_plan(fine, t)
        for dt in (0.0, 0.4, 1.7, 3.3):
            assert sh.setpoint(t + dt, None) == fine.setpoint(t + dt, None)


def test_envelope_rows_are_where_the_documentation_says():
    from boresight.aircraft import AircraftParams, Envelope
    from boresight.planning.mpc.layout import X_SCALE
    from boresight.planning.mpc.settings import MPCSettings, SolverSettings, TranscriptionSettings
    from boresight.planning.mpc.transcription import Transcription

    env = Envelope()
    tr = Transcription(AircraftParams.aerosonde(), env, MPCSettings(
        transcription=TranscriptionSettings(nodes=4, substeps=3),
        solver=SolverSettings(jit=False)))
    blk = tr.g_block
    assert blk == 12 + 9 * 2 + 4      # defects, 9 rows at each inner sub-step, 4 at the end
    ub = tr.ubg[:blk]
    inner = ub[12:21]
    ma = tr.s.transcription.margin_angle
    assert inner[4] == pytest.approx(env.roll_max - ma) and inner[5] == pytest.approx(
        env.pitch_max - ma)
    np.testing.assert_allclose(inner[6:9], [env.p_max - ma, env.q_max - ma, env.r_max - ma])
    ubw = tr.ubw[:12] * X_SCALE
    assert ubw[9] == pytest.approx(env.p_max - ma)       # body rates: node-end bounds too
    assert ubw[2] == pytest.approx(-(env.altitude_min + tr.s.transcription.margin_altitude))


def test_operational_scenarios_weigh_the_horizon_end_more():
    # under the 120-m ceiling the built-ins aim the camera at the target at the horizon's end
    # harder (and hold the aim point there less); the paper's scenarios keep the defaults --
    # and what the scenario file says is what the NLP's parameter vector carries
    from boresight.config import load_scenario
    from boresight.sim.build import build_setup

    x0 = initial_state(north=0.0, east=-150.0, altitude=120.0, airspeed=20.0, heading=0.0)
    for name, cos_w, off_w in (("ops-straight", 4.0, 0.3), ("ops-grid", 4.0, 0.3),
                               ("paper-sine", 0.5, 1.0)):
        planner = build_setup(load_scenario(name)).planner
        N = planner.tr.N
        path = NodeTargets(np.zeros((N, 2)), np.zeros((N, 2)), 0.0, np.zeros(N), np.zeros(N))
        p = planner.tr.parameters(x0, np.zeros(6), path, 1.0, 0.02, 0.001, planner.camera)
        assert (p[INDEX["w_term_cos"]], p[INDEX["w_term_offset"]]) == (cos_w, off_w), name


def test_planners_of_one_shape_share_what_is_compiled_in(parts):
    """The second planner of a shape reuses the first's NLP functions (a sweep's next case
    builds nothing); its own settings (bounds, weights) stay its own; another shape builds."""
    params, env, cam = parts
    a = _planner(parts)
    low = Envelope(altitude_max=120.0)
    b = MPCPlanner(params, low, cam, FAST, FixedHorizon(10.0))
    assert b.tr.variants[0]["hess_l"] is a.tr.variants[0]["hess_l"]
    assert b.tr.integrate is a.tr.integrate and not b.compiled_now
    assert b.tr.lbw[2] != a.tr.lbw[2]            # the ceiling is the planner's own
    c = _planner(parts, settings(nodes=8, max_solve_time_s=2.0))
    assert c.tr.variants[0]["hess_l"] is not a.tr.variants[0]["hess_l"]
    assert c.tr.nw == 8 * 18


def test_an_airframes_plan_needs_no_more_lift_than_its_wing_gives():
    """With an airframe's lift curve and ``lift_cap`` the NLP has one row per sub-step that
    caps the planned normal force at the lift at the angle-of-attack limit; a hard turn at low
    airspeed is planned within it (the paper's rigid body has no such rows)."""
    from dataclasses import replace

    from boresight.plant.aerosonde import AerodynamicPlant

    params = AircraftParams.aerosonde()
    env = Envelope(airspeed_min=20.0, alpha_max=math.radians(15.0), fy_max=3.0)
    cam = Camera(Mount.degrees(90.0), fov=math.radians(60.0), max_range=600.0)
    k0, k1 = AerodynamicPlant(params).lift_curve()
    s = settings(recapture=False, max_solve_time_s=5.0)
    s = replace(s, transcription=replace(s.transcription, lift=(k0, k1), lift_cap=True))
    pl = MPCPlanner(params, env, cam, s, FixedHorizon(10.0))
    M = pl.tr.M
    assert pl.tr.g_block == 12 + 9 * (M - 1) + 4 + M and _planner(
        (params, env, cam)).tr.g_block == 12 + 9 * (M - 1) + 4
    from boresight.config import load_scenario
    from boresight.sim.build import build_setup

    for name, rows, more in (("aero-side", True, []), ("aero-sine", True, []),
                             ("paper-sine", False, ["plant.kind=aerosonde",
                                                    "aircraft.envelope.airspeed_min_mps=20",
                                                    "aircraft.envelope.alpha_max_deg=15"])):
        tr = build_setup(load_scenario(name, ["planner.mpc.jit=false", *more])).planner.tr
        assert tr.n_lift == (tr.M if rows else 0), name
    np.testing.assert_array_equal(pl.tr.lbg[pl.tr.g_block - M:pl.tr.g_block], 0.0)
    x0 = initial_state(north=0.0, east=0.0, altitude=200.0, airspeed=21.0, heading=0.0)
    tgt = Straight(-60.0, 120.0, 5.0, math.pi).state(0.0)      # behind and to the right
    plan = pl.plan(0.0, x0, tgt)
    assert not plan.stats.fallback
    X, fz = plan.predicted_states[1:], plan.controls[:, 2]        # node ends, node forces
    a = env.alpha_max - s.transcription.margin_angle
    cap = (k0 + k1 * a) * math.cos(a) * np.sum(X[:, 3:6] ** 2, axis=1)
    assert np.all(-fz <= cap + 0.5)                  # within the solver's tolerance [N]
    assert np.max(-fz / cap) > 0.9                   # and the turn does use the wing
    # the lift gap a replan checks an iterate by: the converged plan's normal force is near the
    # lift of its angle of attack; asking one weight more is a 1-g gap, by hand at every node
    from boresight.planning.mpc.layout import INDEX, NG
    from boresight.planning.mpc.lift import lift_gap

    p = np.zeros(NG)
    p[INDEX["lift_k0"]], p[INDEX["lift_k1"]] = k0, k1
    Xp, U = pl.tr.unpack(pl._prev.w)
    weight = params.mass * 9.81
    alpha = np.arctan2(Xp[:, 5], Xp[:, 3])
    hand = np.abs(U[:, 2] + (k0 + k1 * alpha) * np.sum(Xp[:, 3:6] ** 2, axis=1)
                  * np.cos(alpha)) / weight
    assert lift_gap(Xp, U, p, weight) == pytest.approx(np.max(hand), rel=1e-9)
    assert lift_gap(Xp, U, p, weight) < 0.4
    U2 = U.copy()
    U2[:, 2] -= weight
    assert lift_gap(Xp, U2, p, weight) == pytest.approx(1.0 + np.max(hand), abs=0.4)
    assert lift_gap(Xp, U2, p, weight) > 0.6
    # what a replan refuses with max_lift_gap_g: the shifted weight, not the converged plan
    rc = pl.receding
    assert rc.lift_consistent(pl.tr.pack(Xp, U2), p)          # no bound: every plan
    rc.s = replace(rc.s, max_lift_gap_g=0.5)
    assert rc.lift_consistent(pl._prev.w, p) and not rc.lift_consistent(pl.tr.pack(Xp, U2), p)


def test_the_oracle_path_is_the_true_future_and_on_a_straight_target_the_prediction():
    """``target_path: oracle`` plans on the target's true future: node by node on a weaving
    target, and on a straight one exactly the constant-velocity prediction, so the flight is
    the same (to rounding: the same path computed another way)."""
    from boresight.config import load_scenario
    from boresight.planning.mpc.recapture import node_targets, oracle_targets
    from boresight.planning.mpc.settings import RecaptureSettings
    from boresight.sim.build import build_setup
    from boresight.target import Sinusoid

    sine = Sinusoid(0.0, 0.0, 5.0, 0.0, amplitude=50.0, period=40.0)
    bounds = np.r_[0.0, np.cumsum(np.full(20, 0.8))]
    cv = node_targets(10.0, bounds, sine.state(10.0), None, RecaptureSettings(), False, 0.0,
                      math.radians(60), 300.0)
    orc = oracle_targets(sine.state, 10.0, bounds, cv)
    truth = np.array([[sine.state(10.0 + b).north, sine.state(10.0 + b).east] for b in bounds])
    assert orc.pos == pytest.approx(truth[:-1], abs=1e-9)
    assert orc.vel == pytest.approx(np.diff(truth, axis=0) / 0.8, abs=1e-9)
    assert np.max(np.abs(cv.pos - orc.pos)) > 20.0     # a weave leaves the straight line
    assert orc.tau_extra is cv.tau_extra and orc.down == cv.down

    runs = {}
    for path in ("constant-velocity", "oracle"):
        setup = build_setup(load_scenario("paper-straight", [
            "duration_s=12", "estimator.kind=truth", f"planner.mpc.target_path={path}",
            "planner.mpc.max_solve_time_s=10"]))
        assert (setup.planner.oracle is not None) == (path == "oracle")
        runs[path] = simulate(setup)
    a, b = runs["constant-velocity"], runs["oracle"]
    assert np.array_equal(a.visible, b.visible)
    assert np.max(np.abs(a.x[:, :3] - b.x[:, :3])) < 0.05


def test_a_grown_horizon_flies_its_new_seconds_on_the_autopilot_not_held_forces(parts):
    """eq. 27 growing the horizon back (6 s -> 10 s): the shifted plan's new seconds beyond
    the old horizon either hold the last node's forces and moments open loop or, past
    ``hold_tail_s``, are the autopilot holding the plan's end bank. The nodes inside the old
    horizon are the same either way; the autopilot's tail keeps the envelope at the end bank,
    level, and stays nearer that bank than the held forces do."""
    from dataclasses import replace

    from boresight.planning.mpc.receding import Solution
    from boresight.planning.mpc.settings import RecedingSettings

    params, env, _ = parts
    out = {}
    for hold in (None, 2.0):
        s = replace(FAST, receding=RecedingSettings(hold_tail_s=hold))
        rec = _planner(parts, s).receding
        N = rec.tr.N
        x0 = initial_state(north=0.0, east=0.0, altitude=150.0, airspeed=20.0, heading=0.0)
        bank = math.radians(30.0)
        w, _ = rec.rollout(x0, 6.0 / N, bank, 20.0)      # a 6-s plan in a steady 30-deg turn
        X, _ = rec.tr.unpack(w)
        prev = Solution(0.0, 6.0 / N, w, None, None, x0)
        sh = rec.shifted(prev, 1.0, 10.0 / N, X[int(round(N / 6.0)) - 1])  # 1 s on, 10 s ahead
        out[hold] = (rec, sh, X[-1])
    (rec, held, end), (_, flown, _) = out[None], out[2.0]
    Xh, Uh = rec.tr.unpack(held.w)
    Xa, Ua = rec.tr.unpack(flown.w)
    t_s, lens = rec.tr.node_times()
    inside = 1.0 + 10.0 / N * (t_s + lens) <= 6.0 + 1e-9
    assert inside.sum() == 5 and not inside[5:].any()
    np.testing.assert_array_equal(Xh[inside], Xa[inside])
    np.testing.assert_array_equal(Uh[inside], Ua[inside])
    assert not np.array_equal(Xh[~inside], Xa[~inside])
    tail = Xa[~inside]
    assert max(env.excess(tail.T).values()) == 0.0
    np.testing.assert_allclose(tail[:, 6], end[6], atol=math.radians(2.0))   # the end bank
    np.testing.assert_allclose(tail[:, 7], 0.0, atol=math.radians(2.0))      # level pitch
    np.testing.assert_allclose(np.linalg.norm(tail[:, 3:6], axis=1), 20.0, atol=0.5)
    # the same length held open loop: the forces of a turn held through 5 s drift off it
    assert np.max(np.abs(Xh[~inside][:, 6] - end[6])) > np.max(np.abs(tail[:, 6] - end[6]))


@pytest.mark.parametrize("bank_deg", [35.0, -35.0, 45.0])
def test_a_constant_bank_rollout_on_long_nodes_stays_in_the_envelope(parts, bank_deg):
    """The autopilot of a rollout is stepped at most ``rollout_step_s`` at a time with its
    control held: on 1-s nodes of 3 sub-steps a 0.33-s step made the body-rate loop (8/s)
    oscillate out of the envelope; the default step keeps the turn steady and coordinated."""
    rec = _planner(parts).receding
    N = rec.tr.N
    x0 = initial_state(north=0.0, east=0.0, altitude=150.0, airspeed=20.0, heading=0.0)
    _, xs = rec.rollout(x0, 10.0 / N, math.radians(bank_deg), 20.0)  # 1-s nodes
    assert max(parts[1].excess(xs.T).values()) == 0.0
    late = xs[len(xs) // 2:]
    bank = min(abs(math.radians(bank_deg)), 0.92 * parts[1].roll_max)   # the autopilot margin
    np.testing.assert_allclose(np.abs(late[:, 6]), bank, atol=math.radians(1.0))
    va = np.linalg.norm(late[:, 3:6], axis=1)
    assert np.degrees(np.max(np.abs(np.arcsin(late[:, 4:6] / va[:, None])))) < 0.5  # beta, alpha


def test_a_plan_sees_ahead_only_if_the_target_is_in_view_at_some_node(parts):
    """The rule that scores the rollouts when the shifted plan has given up: a straight plan
    that passes over the predicted target sees it ahead; the same plan with the target behind
    it, or far to the side, does not."""
    rec = _planner(parts).receding
    N = rec.tr.N
    dt = 10.0 / N
    x0 = initial_state(north=0.0, east=0.0, altitude=150.0, airspeed=20.0, heading=0.0)
    w, _ = rec.rollout(x0, dt, 0.0, 20.0)                 # 200 m north in 10 s

    def path(north, east):
        pos = np.tile([north, east], (N, 1)).astype(float)
        return NodeTargets(pos=pos, vel=np.zeros((N, 2)), down=0.0, tau_extra=np.zeros(N),
                           rho=np.zeros(N))

    assert rec.sees_ahead(w, path(150.0, 0.0), dt)        # passed over at ~7.5 s
    assert not rec.sees_ahead(w, path(-300.0, 0.0), dt)   # behind
    assert not rec.sees_ahead(w, path(100.0, 400.0), dt)  # far to the side
    rec.camera = None                                     # no camera: nothing to judge
    assert rec.sees_ahead(w, path(-300.0, 0.0), dt)
