"""MPC in operating conditions: anytime solves on a slow machine, a closed loop under a 120-m
ceiling, and a plan against the filter's own forecast."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from boresight.aircraft import AircraftParams, Envelope
from boresight.camera import Camera, Mount
from boresight.estimation.base import Estimate
from boresight.estimation.forecast import Forecast, UnscentedForecaster
from boresight.estimation.models import ProcessModel
from boresight.objectives import Objective
from boresight.planning.horizon import FixedHorizon
from boresight.planning.mpc import (
    MPCPlanner,
    MPCSettings,
    RecaptureSettings,
    SolverSettings,
    TranscriptionSettings,
)
from boresight.planning.mpc.layout import NG, NK, NODE_INDEX
from boresight.planning.mpc.recapture import node_targets
from boresight.sim.closed_loop import Setup, initial_state, simulate
from boresight.target import Straight
from boresight.target.model import predict_constant_velocity

CAM = Camera(Mount.degrees(90.0), fov=math.radians(60.0), max_range=600.0)
PARAMS = AircraftParams.aerosonde()


def small(nodes=10, fine=0, **solver) -> MPCSettings:
    """Small, uncompiled settings so a test builds in about a second."""
    return MPCSettings(transcription=TranscriptionSettings(nodes=nodes, substeps=2,
                                                           fine_nodes=fine),
                       objective=Objective(method=1),
                       solver=SolverSettings(jit=False, **solver))


def _replans(planner: MPCPlanner, n: int = 4):
    """``n`` replans 1 s apart, moving on along each plan; (status, iterations, controls)."""
    x = initial_state(north=-50.0, east=10.0, altitude=120.0, airspeed=20.0, heading=0.0)
    tg = Straight(0.0, 0.0, 4.0, 0.0)
    out = []
    for k in range(n):
        plan = planner.plan(float(k), x, tg.state(float(k)))
        out.append((plan.stats.status, plan.stats.iterations, plan.controls.copy(),
                    plan.info.get("deadline_hit", 0.0), plan))
        x = plan.predicted_states[1].copy()
    return out


def test_a_slow_machine_flies_the_same_replans_while_the_caps_bind():
    """Every IPOPT iteration made 5 ms slower (a loaded machine), the deadline far off: the
    iteration caps decide, so the replans are exactly those of the fast machine."""
    fast = _replans(MPCPlanner(PARAMS, Envelope(), CAM, small(), FixedHorizon(10.0)))
    planner = MPCPlanner(PARAMS, Envelope(), CAM, small(max_solve_time_s=10.0),
                         FixedHorizon(10.0))
    for s in planner.solvers:
        s.watch.delay_s = 0.005
    slow = _replans(planner)
    for (st_a, it_a, u_a, hit_a, _), (st_b, it_b, u_b, hit_b, _) in zip(fast, slow, strict=True):
        assert (st_a, it_a, hit_a) == (st_b, it_b, hit_b) == (st_a, it_a, 0.0)
        np.testing.assert_array_equal(u_a, u_b)


def test_a_deadline_never_sends_the_fallback_guidance():
    """Iterations made so slow that every solve after the first meets the replan deadline
    (40 ms of a 50-ms budget each): each is stopped where it is, and the planner flies the
    best acceptable iterate or its own best candidate -- never the fallback guidance."""
    planner = MPCPlanner(PARAMS, Envelope(), CAM, small(max_solve_time_s=0.05),
                         FixedHorizon(10.0))
    first = _replans(planner, 1)[0]
    for s in planner.solvers:
        s.watch.delay_s = 0.04
    later = _replans_from(planner, first[4], 4)
    hits = [hit for _, _, _, hit, _ in later]
    assert sum(hits) >= 3                       # the deadline did stop the solves
    for status, it, u, _hit, plan in later:
        assert not status.startswith("fallback"), status
        assert "baseline" not in status
        assert it <= 3 and np.all(np.isfinite(u))
        ex = Envelope().excess(plan.predicted_states.T)
        assert ex["roll_deg"] < 1.0 and ex["airspeed_mps"] < 0.5


def _replans_from(planner, plan, n):
    x, tg, out = plan.predicted_states[1].copy(), Straight(0.0, 0.0, 4.0, 0.0), []
    for k in range(1, n + 1):
        p = planner.plan(float(k), x, tg.state(float(k)))
        out.append((p.stats.status, p.stats.iterations, p.controls.copy(),
                    p.info.get("deadline_hit", 0.0), p))
        x = p.predicted_states[1].copy()
    return out


@pytest.fixture(scope="module")
def ceiling_run():
    """A 3-m/s target under a 120-m ceiling, the aircraft starting at the ceiling (the NLP
    leads it back inside its margin instead of being infeasible)."""
    env = replace(Envelope(), altitude_max=120.0)
    planner = MPCPlanner(PARAMS, env, CAM, small(nodes=16, fine=8), FixedHorizon(12.0))
    setup = Setup("ceiling", PARAMS, env, CAM, Straight(0.0, 0.0, 3.0, 0.0), planner,
                  initial_state(north=-40.0, east=10.0, altitude=120.0, airspeed=18.0,
                                heading=0.0), duration=40.0)
    return simulate(setup)


def test_closed_loop_under_the_ceiling_keeps_a_slow_target_in_view(ceiling_run):
    run = ceiling_run
    # measured 0.78 (it overtakes the target and turns back); the baseline pursuit gets 0.21
    assert np.mean(run.visible) > 0.7
    assert not any(str(r["status"]).startswith("fallback") for r in run.replans)
    assert np.max(-run.x[:, 2]) <= 120.0 + 1e-6             # never above the ceiling
    assert run.info.envelope.violations(run.x.T, run.u[:, :3].T, run.u[:, 3:].T) == {}


def test_a_still_target_under_the_ceiling_is_kept_on_chords_along_the_edge():
    """``ops-still`` on the true target: the slow-target reward keeps a target that stands
    still in view most of the time (measured 0.87 over 60 s; 0.83-0.88 from 12 starts over
    100 s, against 0.65-0.75 with the moving targets' smoother edge), inside the envelope."""
    from boresight.pipeline import run_scenario

    r = run_scenario("ops-still", ["duration_s=60", "estimator.kind=truth"])
    assert r.metrics["fraction_in_view"] > 0.8
    assert r.metrics["replan"]["flown_instead"]["baseline"] == 0
    assert r.metrics["envelope_ok"]


class TurningPredictor:
    """A filter that predicts a turn at 6 deg/s (the mean state says north)."""

    manoeuvres = True

    def forecast(self, est, times):
        ts = np.asarray(times, dtype=float)
        psi = math.radians(6.0) * (ts - est.t)
        v = est.mean[2]
        r = v / math.radians(6.0)
        means = np.column_stack([est.mean[0] + r * np.sin(psi),
                                 est.mean[1] + r * (1.0 - np.cos(psi)),
                                 np.full(len(ts), v), psi])
        covs = np.repeat(est.cov[None], len(ts), axis=0)
        pos = np.repeat(means[None, :, :2], 9, axis=0)
        return Forecast(ts, pos, np.full(9, 1.0 / 9.0), means, covs)


def test_the_plan_follows_the_filters_forecast_when_asked_and_its_mean_by_default():
    est = Estimate(t=0.0, mean=[0.0, 0.0, 6.0, 0.0], cov=np.diag([1.0, 1, 0.1, 0.01]),
                   accepted=True, t_measured=0.0, predictor=TurningPredictor())
    x0 = initial_state(north=-30.0, east=0.0, altitude=120.0, airspeed=18.0, heading=0.0)
    seen = []

    def planner(path):
        s = replace(small(nodes=10), recapture=RecaptureSettings(enabled=False, path=path))
        p = MPCPlanner(PARAMS, Envelope(), CAM, s, FixedHorizon(20.0))
        build = p.tr.parameters
        p.tr.parameters = lambda *a, **kw: seen.append(build(*a, **kw)) or seen[-1]
        return p

    def node_path():
        return seen[-1][NG:].reshape(10, NK)[:, [NODE_INDEX["tg_n"], NODE_INDEX["tg_e"]]]

    t_s = 2.0 * np.arange(10)                   # node starts of a 20-s horizon of 10 nodes
    cv = np.asarray(predict_constant_velocity(np.asarray(est.mean), t_s))[:2].T
    on = planner("forecast").plan(0.0, x0, est.to_target_state(), estimate=est)
    np.testing.assert_allclose(node_path(), est.forecast(t_s).means[:, :2], atol=1e-9)
    # by default the manoeuvring filter's mean is planned at constant velocity, as the UKF's
    planner("constant-velocity").plan(0.0, x0, est.to_target_state(), estimate=est)
    np.testing.assert_allclose(node_path(), cv, atol=1e-9)
    # a filter on the paper's constant-velocity model (the UKF's predictor): the §V prediction
    plain = Estimate(t=0.0, mean=est.mean, cov=est.cov, accepted=True, t_measured=0.0,
                     predictor=UnscentedForecaster(ProcessModel()))
    off = planner("forecast").plan(0.0, x0, plain.to_target_state(), estimate=plain)
    np.testing.assert_allclose(node_path(), cv, atol=1e-9)
    # the plan against the turn ends east of the plan against a straight target
    assert on.predicted_states[-1, 1] > off.predicted_states[-1, 1] + 20.0


@pytest.mark.parametrize("path", ["constant-velocity", "forecast"])
def test_a_lost_targets_sigma_points_come_from_the_forecast_whatever_the_path(path):
    est = Estimate(t=0.0, mean=[0.0, 0.0, 6.0, 0.0], cov=np.diag([100.0, 100, 0.1, 0.01]),
                   accepted=True, t_measured=-10.0, predictor=TurningPredictor())
    s = RecaptureSettings(path=path)
    bounds = 2.0 * np.arange(11)
    nt = node_targets(5.0, bounds, est.to_target_state().predicted(5.0), est, s, True, 1.5,
                      math.radians(60.0), 120.0)
    fc = est.forecast(5.0 + bounds)
    np.testing.assert_allclose(nt.sigma, fc.positions[:, 1:, :], atol=1e-12)
    assert np.all(nt.rho == 1.0)
    moving = path == "forecast"
    np.testing.assert_allclose(nt.pos, fc.means[:-1, :2] if moving else np.asarray(
        predict_constant_velocity(np.r_[est.mean[:2] + [30.0, 0.0], est.mean[2:]], bounds)
    )[:2].T[:-1], atol=1e-9)


def test_an_unknown_target_path_is_refused():
    with pytest.raises(ValueError, match="path must be one of constant-velocity, forecast"):
        RecaptureSettings(path="curved")


@pytest.mark.parametrize("retry", [True, False])
def test_a_replan_whose_only_start_fails_solves_again_from_the_rollouts(retry):
    """The target in view, so the shifted plan is the only start; its solve and the shifted
    plan are made to fail the acceptance check once (``choose`` raises, as when nothing keeps
    the envelope). With ``retry_from_rollouts`` the planner scores the constant-bank rollouts
    and flies the solve from the best of them; without, the previous plan or the fallback
    guidance flies, counted as a failure."""
    from boresight.planning.mpc.settings import RecedingSettings

    s = replace(small(), receding=RecedingSettings(retry_from_rollouts=retry))
    planner = MPCPlanner(PARAMS, Envelope(), CAM, s, FixedHorizon(10.0))
    first = _replans(planner, 1)[0]
    rc, choose, calls = planner.receding, planner.receding.choose, []

    def fail_once(fg, r, start, cands, *args):
        calls.append([c.name for c in cands])
        if len(calls) == 1:
            raise RuntimeError("no candidate within the envelope (injected)")
        return choose(fg, r, start, cands, *args)

    rc.choose = fail_once
    (status, iterations, controls, _, plan), = _replans_from(planner, first[4], 1)
    assert calls[0] == ["shifted"]                    # the target in view: no rollout scored
    if retry:
        assert len(calls) == 2 and all(n.startswith("guess") for n in calls[1])
        assert status.startswith("retry from guess") and not plan.stats.fallback
        assert plan.info["start"].startswith("guess") and iterations > 0
    else:
        assert len(calls) == 1 and plan.stats.fallback
        assert plan.info["fallback"] in (1.0, 2.0)
