"""A replan that starts outside the envelope (a gust's angle of attack or sideslip, an
overshot roll): its NLP is given the start's excess, shrinking to none over ``recovery_s``,
instead of being infeasible from the first sub-step."""

from __future__ import annotations

import math

import numpy as np
import pytest

import boresight.planning.mpc.planner as planner_module
from boresight.aircraft import AircraftParams, Envelope
from boresight.camera import Camera, Mount
from boresight.objectives import Objective
from boresight.planning.horizon import FixedHorizon
from boresight.planning.mpc import MPCPlanner, MPCSettings, SolverSettings, TranscriptionSettings
from boresight.planning.mpc.recovery import Bounds
from boresight.sim.closed_loop import initial_state
from boresight.target import Straight

CAM = Camera(Mount.degrees(90.0), fov=math.radians(60.0), max_range=600.0)
ENV = Envelope()
HORIZON = 10.0


def _planner() -> MPCPlanner:
    s = MPCSettings(transcription=TranscriptionSettings(nodes=10, substeps=2, fine_nodes=0),
                    objective=Objective(method=1),
                    solver=SolverSettings(jit=False, first_deadline_s=1e4))   # iterations decide
    return MPCPlanner(AircraftParams.aerosonde(), ENV, CAM, s, FixedHorizon(HORIZON))


def _gusted(alpha_deg: float = 0.0, beta_deg: float = 0.0, roll_deg: float = 0.0) -> np.ndarray:
    """Level flight at 22 m/s whose air velocity a gust has turned by ``alpha``/``beta``."""
    x = initial_state(north=-60.0, east=20.0, altitude=120.0, airspeed=22.0, heading=0.0)
    a, b = math.radians(alpha_deg), math.radians(beta_deg)
    x[3:6] = 22.0 * np.array([math.cos(a) * math.cos(b), math.sin(b),
                              math.sin(a) * math.cos(b)])
    x[6] = math.radians(roll_deg)
    return x


def _alpha_beta(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    va = np.linalg.norm(X[:, 3:6], axis=1)
    return np.degrees(np.arctan2(X[:, 5], X[:, 3])), np.degrees(np.arcsin(X[:, 4] / va))


TARGET = Straight(0.0, 0.0, 4.0, 0.0)


def test_a_start_inside_the_envelope_keeps_the_transcriptions_bounds():
    pl = _planner()
    pl.plan(0.0, _gusted(alpha_deg=3.0), TARGET.state(0.0))
    b, tr = pl.receding.bounds, pl.tr
    assert isinstance(b, Bounds)
    assert b.lbg is tr.lbg and b.ubg is tr.ubg and b.lbw is tr.lbw and b.ubw is tr.ubw


GUSTS = [dict(alpha_deg=24.0), dict(beta_deg=14.0), dict(alpha_deg=20.0, beta_deg=10.0)]


@pytest.mark.parametrize("start", GUSTS)
def test_a_gusted_start_is_planned_back_inside_instead_of_falling_back(start):
    """From 24 deg of angle of attack (limit 12) or 14 deg of sideslip (limit 5; with the
    side force bounded the sideslip cannot be gone in a sub-step, so the NLP with the envelope
    from the first sub-step is infeasible and the replan falls back, below), the start's excess
    shrinking over ``recovery_s``: solved, and the plan is back inside the limits from
    ``recovery_s`` on."""
    x0, tgt = _gusted(**start), TARGET.state(0.0)
    plan = _planner().plan(0.0, x0, tgt)
    assert not plan.stats.fallback, plan.stats.status
    rec = _planner().s.transcription.recovery_s
    t = np.arange(len(plan.predicted_states)) * plan.node_dt
    alpha, beta = _alpha_beta(plan.predicted_states)
    later = t >= rec - 1e-9
    assert later.sum() >= 3
    assert np.all(alpha[later] <= math.degrees(ENV.alpha_max) + 1e-3)
    assert np.all(np.abs(beta[later]) <= math.degrees(ENV.beta_max) + 1e-3)
    # before that the plan may be outside a limit, never further out than its start
    a_lim, b_lim = math.degrees(ENV.alpha_max), math.degrees(ENV.beta_max)
    assert np.all(alpha <= max(alpha[0], a_lim) + 1e-6)
    assert np.all(np.abs(beta) <= max(abs(beta[0]), b_lim) + 1e-6)


@pytest.mark.parametrize("start", GUSTS[1:])
def test_without_the_widening_a_sideslipped_start_falls_back(monkeypatch, start):
    """The check that the test above can fail: the transcription's own bounds from the same
    sideslipped start make IPOPT report the problem infeasible and the planner fly a guess."""
    def plain(tr, x0, p, dt):
        return Bounds(tr.lbw, tr.ubw, tr.lbg, tr.ubg)

    monkeypatch.setattr(planner_module, "start_bounds", plain)
    plan = _planner().plan(0.0, _gusted(**start), TARGET.state(0.0))
    assert plan.stats.fallback and "Infeasible" in plan.stats.status


def test_the_widening_is_the_start_excess_and_gone_by_recovery_s():
    pl = _planner()
    x0 = _gusted(alpha_deg=24.0, roll_deg=55.0)
    pl.plan(0.0, x0, TARGET.state(0.0))
    b, tr = pl.receding.bounds, pl.tr
    N, M, blk = tr.N, tr.M, tr.g_block
    ub, ub0 = b.ubg.reshape(N, blk), tr.ubg.reshape(N, blk)
    dt = HORIZON / N
    t_s, lens = tr.node_times()
    sub_t = dt * (t_s[:, None] + lens[:, None] * np.arange(1, M + 1)[None, :] / M)
    rec = pl.s.transcription.recovery_s
    # the upper angle-of-attack row (w - u tan(alpha_max - margin) <= 0) at each sub-step
    cols = [12 + j * 9 + 1 for j in range(M)]
    widen = ub[:, cols] - ub0[:, cols]
    ma = pl.s.transcription.margin_angle
    row0 = x0[5] - x0[3] * math.tan(ENV.alpha_max - ma)
    np.testing.assert_allclose(widen, row0 * np.clip(1 - sub_t / rec, 0, None), rtol=1e-12,
                               atol=1e-12)
    assert np.all(widen[sub_t >= rec] == 0.0) and widen[0, 0] > 0.0
    # the roll bound of the node-end states likewise (scaled variables)
    ubw, ubw0 = b.ubw.reshape(N, 18), tr.ubw.reshape(N, 18)
    assert ubw[0, 6] > ubw0[0, 6]
    assert np.all(ubw[sub_t[:, -1] >= rec, 6] == ubw0[sub_t[:, -1] >= rec, 6])
    # rows the start keeps are not touched: the lower alpha row, the airspeed rows
    np.testing.assert_array_equal(b.lbg, tr.lbg)


def test_with_no_candidate_inside_a_wing_flies_the_rollout_that_leaves_the_envelope_least():
    """Diving at 40 deg, 48 m up (floor 40 m): the NLP is infeasible and every candidate
    passes the floor. The baseline fallback flies the pursuit guidance; ``fallback: rollout``
    flies the constant-bank rollout whose trajectory goes least far out -- a setpoint law of
    one bank and a level flight path, what the inner loop of a wing flies."""
    import dataclasses

    from boresight.planning.mpc.settings import RecedingSettings

    # (at 35 deg and 50 m the straight rollout pulls up inside the accept tolerances)
    x0 = initial_state(north=-60.0, east=20.0, altitude=48.0, airspeed=25.0, heading=0.0)
    x0[7] = math.radians(-40.0)
    tgt = TARGET.state(0.0)
    base = _planner().plan(0.0, x0, tgt)
    assert base.stats.fallback and base.stats.status.startswith("fallback baseline")
    pl = _planner()
    pl.s = dataclasses.replace(pl.s, receding=RecedingSettings(fallback="rollout"))
    pl.receding.s = pl.s.receding
    plan = pl.plan(0.0, x0, tgt)
    assert plan.stats.fallback and plan.stats.status.startswith("guess")
    sp = plan.setpoint(0.0, x0)
    bank = math.radians(float(plan.stats.status.split()[1]))
    assert sp.roll == pytest.approx(bank) and sp.pitch == pytest.approx(
        math.atan2(x0[5], x0[3]))
    rc, dt = pl.receding, HORIZON / pl.tr.N
    excess = {b: rc.excess_ok(rc.rollout(x0, dt, b, sp.airspeed)[1], x0)[1]
              for b in rc.s.bank_guesses}
    assert all(not rc.excess_ok(rc.rollout(x0, dt, b, sp.airspeed)[1], x0)[0] for b in excess)
    assert excess[bank] == pytest.approx(min(excess.values()), rel=0.05)
    with pytest.raises(ValueError, match="fallback must be one of"):
        RecedingSettings(fallback="pursuit")


def test_the_run_record_says_what_flew_when_the_solve_did_not():
    """``replan.flown_instead`` tells the baseline guidance, the previous plan replayed and a
    candidate start apart, from what the planner itself reported: the infeasible dive of the
    test above flies the baseline (no previous plan), and with ``fallback: rollout`` a
    candidate; a replan that flew its own solve counts in none."""
    import dataclasses

    from boresight.metrics import _flown_instead, failures_text
    from boresight.planning.mpc.settings import RecedingSettings
    from boresight.sim.closed_loop import plan_record

    x0 = initial_state(north=-60.0, east=20.0, altitude=48.0, airspeed=25.0, heading=0.0)
    x0[7] = math.radians(-40.0)
    tgt = TARGET.state(0.0)
    base = plan_record(_planner().plan(0.0, x0, tgt), 0.0)
    pl = _planner()
    pl.s = dataclasses.replace(pl.s, receding=RecedingSettings(fallback="rollout"))
    pl.receding.s = pl.s.receding
    guess = plan_record(pl.plan(0.0, x0, tgt), 0.0)
    level = initial_state(north=-150.0, east=60.0, altitude=120.0, airspeed=22.0,
                          heading=0.0)
    own = plan_record(_planner().plan(0.0, level, tgt), 0.0)
    assert not own["fallback"]
    counts = _flown_instead([base, guess, own, base])
    assert counts == {"candidate": 1, "previous_plan": 0, "baseline": 2}
    replan = {"failures": 3, "flown_instead": counts}
    assert failures_text(replan) == "3 (candidate 1, baseline 2)"
    assert failures_text({"failures": 0, "flown_instead": _flown_instead([own])}) == "0"


def test_the_pursuit_guess_turns_back_toward_a_target_left_far_behind():
    """The target 500 m away, 60 deg to the right of the track (as after a flight swept far
    downwind): a constant-bank rollout either flies on past it or circles where it is; the
    pursuit rollout turns toward it, flies at it and ends 10 s later nearest, and with
    ``pursuit_guess`` a replan scores it as one more candidate."""
    import dataclasses

    from boresight.planning.mpc.settings import RecedingSettings

    x0 = initial_state(north=0.0, east=0.0, altitude=150.0, airspeed=22.0, heading=0.0)
    pl = _planner()
    rc, dt = pl.receding, HORIZON / pl.tr.N
    t_s, lens = pl.tr.node_times()
    start = np.array([250.0, 433.0])
    vel = np.tile([0.0, 5.0], (pl.tr.N, 1))
    pos = start + vel * (dt * t_s)[:, None]
    end = start + vel[0] * dt * (t_s[-1] + lens[-1])

    def miss(w: np.ndarray) -> float:
        X, _ = pl.tr.unpack(w)
        return float(np.hypot(*(X[-1, :2] - end)))

    va = rc.rollout_airspeed(x0)
    w, xsub = rc.pursuit(x0, dt, pos, vel, va)
    banks = [miss(rc.rollout(x0, dt, b, va)[0]) for b in rc.s.bank_guesses]
    assert miss(w) < min(banks) - 40.0
    assert miss(w) < float(np.hypot(*(x0[:2] - end)))            # closer than it started
    assert np.max(np.abs(xsub[:, 6])) <= max(rc.s.bank_guesses) + 0.05
    tgt = Straight(north0=250.0, east0=433.0, speed=5.0, heading=math.pi / 2).state(0.0)
    counts = {}
    for on in (False, True):
        p = _planner()
        p.s = dataclasses.replace(p.s, receding=RecedingSettings(pursuit_guess=on))
        p.receding.s = p.s.receding
        counts[on] = p.plan(0.0, x0, tgt).info["candidates"]
    assert counts[True] == counts[False] + 1


def _fine_planner() -> MPCPlanner:
    """Sub-steps short enough to see a roll overshoot of ~0.2 s (as the aero-* built-ins')."""
    s = MPCSettings(transcription=TranscriptionSettings(nodes=12, substeps=3, fine_nodes=6),
                    objective=Objective(method=1),
                    solver=SolverSettings(jit=False, first_deadline_s=1e4))
    return MPCPlanner(AircraftParams.aerosonde(), ENV, CAM, s, FixedHorizon(8.0))


def _rolling(roll_deg: float, rate_degps: float) -> np.ndarray:
    x = initial_state(north=-60.0, east=20.0, altitude=120.0, airspeed=24.0, heading=0.0)
    x[6], x[9] = math.radians(roll_deg), math.radians(rate_degps)
    return x


def _planner_path(pl: MPCPlanner):
    from boresight.planning.mpc.layout import NodeTargets

    N = pl.tr.N
    return NodeTargets(pos=np.zeros((N, 2)), vel=np.zeros((N, 2)), down=0.0,
                       tau_extra=np.zeros(N), rho=np.zeros(N))


def test_the_roll_a_start_cannot_stop_is_carried_on_in_the_model():
    """At 41 deg of bank rolling outward at 45 deg/s, the plan's opposing roll and yaw moments
    (half the envelope's 6 and 4 N m: p_dot = G3 l + G4 n = 3.84 rad/s^2 by eq. 4) stop it
    near 41 + rate^2 / (2 p_dot) = 45.6 deg by hand (the turn's own terms move it a little):
    beyond the tightened 43.5 deg. Rolling inward, the start's roll is returned as it is."""
    from boresight.planning.mpc.recovery import roll_overshoot

    pl = _fine_planner()
    p = pl.tr.parameters(_rolling(41.0, 45.0), np.zeros(6), _planner_path(pl), 8.0 / 12,
                         0.05, 0.0, CAM)
    g = AircraftParams.aerosonde().gammas
    hand = 41.0 + math.degrees(math.radians(45.0) ** 2 / (2.0 * (3.0 * g[2] + 2.0 * g[3])))
    assert math.degrees(roll_overshoot(pl.tr, _rolling(41.0, 45.0), p)) == pytest.approx(
        hand, abs=0.2)
    assert roll_overshoot(pl.tr, _rolling(41.0, -45.0), p) == pytest.approx(math.radians(41.0))
    assert roll_overshoot(pl.tr, _rolling(-41.0, -45.0), p) == pytest.approx(
        -math.radians(hand), abs=math.radians(0.2))


def test_the_roll_overshoot_ends_where_the_body_roll_rate_stops():
    """A start rolling outward at 81 deg/s while pitching up at 52 deg/s on the last plan's
    pitch moment (a turn-back over a fast boat, ``harbor-fleet``): the opposing roll moment
    stops the body roll rate near -26.4 - rate^2 / (2 p_dot) = -41.4 deg by hand. Carried on
    past that with the pitch moment held, the pitch reaches 70 deg and the Euler roll tips to
    -144 deg -- which the planner once took for the start's overshoot and allowed the plan
    99 deg past the limit (it flew 15 deg past it)."""
    from boresight.planning.mpc.recovery import roll_overshoot

    pl = _fine_planner()
    x = _rolling(-26.4, -81.2)
    x[7], x[10], x[11] = math.radians(-5.2), math.radians(51.6), math.radians(-31.7)
    u_prev = np.array([-38.95, -24.67, -127.53, -1.73, 2.85, -1.19])
    p = pl.tr.parameters(x, u_prev, _planner_path(pl), 8.0 / 12, 0.05, 0.0, CAM)
    g = AircraftParams.aerosonde().gammas
    hand = -26.4 - math.degrees(math.radians(81.2) ** 2 / (2.0 * (3.0 * g[2] + 2.0 * g[3])))
    peak = math.degrees(roll_overshoot(pl.tr, x, p))
    assert peak == pytest.approx(hand, abs=1.5)
    assert abs(peak) < 43.5          # inside the tightened limit: nothing to allow


def test_a_start_rolling_into_its_limit_is_solved_with_the_overshoot_allowed(monkeypatch):
    """From that start the NLP with the roll limit from the first sub-step is infeasible (below,
    the check that this test can fail); with the unavoidable overshoot as the start's excess
    it is solved, the allowance is the peak's excess over the envelope's own 45 deg, and a
    start rolling inward keeps the transcription's bounds (the same arrays)."""
    pl = _fine_planner()
    plan = pl.plan(0.0, _rolling(41.0, 45.0), TARGET.state(0.0))
    assert plan.stats.success, plan.stats.status
    allow = pl.receding.bounds.allowance["roll_deg"]
    assert 0.5 < allow < 1.1
    assert np.degrees(np.max(plan.predicted_states[:, 6])) <= 45.0 + allow + 1e-3
    inward = _fine_planner()
    inward.plan(0.0, _rolling(41.0, -45.0), TARGET.state(0.0))
    b, tr = inward.receding.bounds, inward.tr
    assert b.ubg is tr.ubg and b.ubw is tr.ubw and b.allowance == {}
    import boresight.planning.mpc.recovery as recovery

    monkeypatch.setattr(recovery, "roll_overshoot", lambda tr, x0, p: float(x0[6]))
    stuck = _fine_planner().plan(0.0, _rolling(41.0, 45.0), TARGET.state(0.0))
    assert not stuck.stats.success and "Infeasible" in stuck.stats.status
