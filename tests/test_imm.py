"""The interacting-multiple-model filter (boresight.estimation.imm) and its motion modes: the
mode probabilities follow a manoeuvre and a stop, it is consistent on its own model, and its
Markov chain and modes are what they say."""

import math

import numpy as np
import pytest

from boresight.camera import Camera, Mount, Pose
from boresight.estimation import PixelMeasurementModel, average_nees_bounds, nees
from boresight.estimation.imm import DEFAULT_CHAIN, IMM, ModeChain, default_modes, moment_match
from boresight.estimation.modes import ConstantVelocityMode, ManoeuvreMode, StoppedMode
from boresight.sensor import DetectionModel
from boresight.target import ConstantTurn, StopAndGo

CAM = Camera(Mount(np.pi / 2), fov=np.deg2rad(60))
MEAS = PixelMeasurementModel(CAM, sigma_px=2.0)
DT = 0.1


def _above(p):
    """A level aircraft 200 m above the target, looking straight down."""
    return Pose([p[0], p[1], -200.0], [0.0, 0.0, 0.0])


def _fly(imm, track, seed=0):
    det = DetectionModel(CAM, sigma_px=2.0)
    rng = np.random.default_rng(seed)
    mu, est = [], []
    for k in range(1, len(track)):
        imm.predict(DT)
        pose = _above([track.north[k], track.east[k]])
        d = det.detect(pose.p_ned, pose.attitude, [track.north[k], track.east[k], 0.0], rng)
        est.append(imm.update(d.z, d.pose))
        mu.append(imm.mu.copy())
    return np.array(mu), est


def test_mode_probabilities_switch_on_a_turn_and_back():
    t = np.arange(0.0, 40.0 + DT / 2, DT)
    straight, turn = 12.0, 8.0
    a = ConstantTurn(0.0, 0.0, 8.0, 0.0, 0.0).states(t[t <= straight])
    b = ConstantTurn(a.north[-1], a.east[-1], 8.0, 0.0, math.radians(20.0)).states(
        t[(t > straight) & (t <= straight + turn)] - straight)
    h = math.radians(20.0) * turn
    c = ConstantTurn(b.north[-1], b.east[-1], 8.0, h, 0.0).states(
        t[t > straight + turn] - straight - turn)
    from boresight.target.state import TargetTrack
    track = TargetTrack(t, *[np.r_[getattr(a, k), getattr(b, k), getattr(c, k)]
                             for k in ("north", "east", "down", "speed", "heading")])
    imm = IMM(MEAS, mean=[0.0, 0.0, 8.0, 0.0], cov=np.diag([4.0, 4.0, 1.0, 0.05]))
    mu, est = _fly(imm, track)
    tt = t[1:]
    man = mu[:, 1]
    assert np.mean(man[(tt > 6) & (tt < straight)]) < 0.2            # straight: cv
    assert np.mean(man[(tt > straight + 2) & (tt < straight + turn)]) > 0.7    # turning
    assert np.mean(man[tt > straight + turn + 8]) < 0.2                # straight again
    assert np.mean(mu[(tt > 6) & (tt < straight), 0]) > 0.8
    err = np.degrees(np.abs([e.mean[3] - x for e, x in zip(est, track.heading[1:],
                                                           strict=True)]))
    assert np.mean(err[tt > straight + 2]) < 3.0


def test_a_stop_is_recognised_and_the_heading_kept_through_it():
    t = np.arange(0.0, 45.0, DT)
    track = StopAndGo(0.0, 0.0, 8.0, math.radians(30.0), go_s=10.0, stop_s=12.0,
                      accel=2.0).states(t)
    imm = IMM(MEAS, mean=[0.0, 0.0, 8.0, math.radians(30.0)],
              cov=np.diag([4.0, 4.0, 1.0, 0.05]))
    mu, est = _fly(imm, track, seed=1)
    tt = t[1:]
    start, end = 10.0 + 4.0, 10.0 + 4.0 + 12.0          # the standstill
    stopped = (tt > start + 3.0) & (tt < end)
    assert np.mean(mu[stopped, 2]) > 0.5 and np.mean(mu[(tt > 3) & (tt < 9), 2]) < 0.05
    speed = np.array([e.mean[2] for e in est])
    v = np.abs(speed[stopped])
    print(f"stop: mu_stop {np.mean(mu[stopped, 2]):.2f}, |v| mean {v.mean():.3f} max {v.max():.3f}")
    assert np.mean(np.abs(speed[stopped])) < 0.1 and np.max(np.abs(speed[stopped])) < 0.5
    psi = np.degrees([e.mean[3] for e in est])
    print(f"heading while stopped: max error {np.max(np.abs(psi[stopped] - 30.0)):.1f} deg")
    assert np.max(np.abs(psi[stopped] - 30.0)) < 10.0       # a stopped car does not turn


def _simulate_own_model(rng, n_steps, x0):
    """The IMM's generative model: the Markov chain picks the mode, the mode's mean motion
    and process noise move the state (runs that leave a vehicle's envelope, faster than
    15 m/s or turning faster than 0.6 rad/s, are drawn again: the model's random walks allow
    them, no target the filter is for does)."""
    while True:
        X = _draw_own_model(rng, n_steps, x0)
        if np.max(np.abs(X[:, 2])) < 15.0 and np.max(np.abs(X[:, 2] * X[:, 4])) < 0.6:
            return X


def _draw_own_model(rng, n_steps, x0):
    modes = default_modes()
    Pi = DEFAULT_CHAIN.transition(DT)
    j = 0
    x = np.array(x0, dtype=float)
    out = [x.copy()]
    for _ in range(n_steps):
        j = rng.choice(3, p=Pi[j])
        Q = modes[j].Q(x, DT)
        x = np.asarray(modes[j].f(x, DT), dtype=float) + \
            np.linalg.cholesky(Q + 1e-15 * np.eye(6)) @ rng.standard_normal(6)
        out.append(x.copy())
    return np.array(out)


def test_nees_consistency_on_its_own_model():
    """On targets drawn from its own model the IMM's average NEES lies inside the 95 % bounds
    of 20 runs. Step by step its errors are those of a mixture, not of one Gaussian: heavy
    tails at the mode switches (the spikes carry the mean), a median below the chi-square's,
    so the seed-averaged NEES sits under the lower bound at many steps although its mean is
    right; the test bounds the over-confident steps and the under-confidence."""
    rng = np.random.default_rng(2025)
    M, K = 20, 200
    P0 = np.diag([9.0, 9.0, 1.0, 0.04])
    runs = []
    for _ in range(M):
        x0 = np.r_[0.0, 0.0, 6.0, rng.uniform(-math.pi, math.pi), 0.0, 0.0]
        X = _simulate_own_model(rng, K, x0)
        m0 = x0[:4] + np.linalg.cholesky(P0) @ rng.standard_normal(4)
        imm = IMM(MEAS, mean=m0, cov=P0)
        det = DetectionModel(CAM, sigma_px=2.0)
        est = []
        for k in range(1, K + 1):
            imm.predict(DT)
            pose = _above(X[k, :2] + rng.normal(0.0, 20.0, 2))
            d = det.detect(pose.p_ned, pose.attitude, [X[k, 0], X[k, 1], 0.0], rng)
            est.append(imm.update(d.z, d.pose))
        runs.append(nees(X[1:, :4], [e.mean for e in est], [e.cov for e in est]))
    anees = np.mean(runs, axis=0)
    lo, hi = average_nees_bounds(M)
    inside = np.mean((anees >= lo) & (anees <= hi))
    print(f"IMM ANEES {anees.mean():.2f} in ({lo:.2f}, {hi:.2f}), steps inside {inside:.1%}, "
          f"below {np.mean(anees < lo):.1%}, median {np.median(anees):.2f}")
    assert lo <= anees.mean() <= hi
    assert np.mean(anees > hi) < 0.1 and np.median(anees) > 2.0


def test_the_mode_chain():
    Pi = DEFAULT_CHAIN.transition(0.1)
    np.testing.assert_allclose(Pi.sum(axis=1), 1.0)
    assert np.all(Pi >= 0) and np.all(np.diag(Pi) > 0.95)
    np.testing.assert_allclose(DEFAULT_CHAIN.transition(0.0), np.eye(3), atol=1e-12)
    p = DEFAULT_CHAIN.stationary()
    np.testing.assert_allclose(p @ DEFAULT_CHAIN.transition(3.0), p, atol=1e-12)
    # the mean time in a mode is its sojourn time: P(still there after dt) ~ exp(-dt / T)
    assert DEFAULT_CHAIN.transition(0.01)[1, 1] == pytest.approx(math.exp(-0.01 / 5.0),
                                                                  abs=1e-5)
    np.testing.assert_allclose(DEFAULT_CHAIN.transition(1.0) @ DEFAULT_CHAIN.transition(2.0),
                               DEFAULT_CHAIN.transition(3.0), atol=1e-12)
    with pytest.raises(ValueError):
        ModeChain((1.0, 2.0), ((0.0, 0.5), (1.0, 0.0)))
    with pytest.raises(ValueError):
        IMM(MEAS, chain=ModeChain((1.0, 2.0), ((0.0, 1.0), (1.0, 0.0))))


def test_the_modes():
    x = np.array([1.0, 2.0, 6.0, 0.4, 0.0, 0.0])
    cv, man, stop = ConstantVelocityMode(), ManoeuvreMode(), StoppedMode()
    # no curvature, no acceleration: the manoeuvre mode moves like the straight one
    np.testing.assert_allclose(man.f(x, 0.7)[:4], cv.f(x, 0.7)[:4], atol=1e-9)
    # a steady turn: the heading turns by v kappa t, the speed is kept, kappa decays
    y = man.f(np.r_[0.0, 0.0, 5.0, 0.0, 0.02, 0.0], 0.1)
    assert y[3] == pytest.approx(5.0 * 0.02 * 0.1, rel=1e-3) and y[2] == pytest.approx(5.0)
    assert y[4] == pytest.approx(0.02 * math.exp(-0.1 / man.tau_kappa_s))
    # braking hard for long: the target stops, it does not reverse
    z = man.f(np.r_[0.0, 0.0, 3.0, 0.0, 0.0, -3.0], 20.0)
    assert z[2] == 0.0 and z[0] > 0.0
    assert stop.f(x, 1.0)[2] == 0.0 and stop.f(x, 1.0)[3] == x[3]
    for mode in (cv, man, stop):
        Q = mode.Q(x, 0.5)
        np.testing.assert_allclose(Q, Q.T)
        assert np.all(np.linalg.eigvalsh(Q) > -1e-12)
    # a stopped target's heading does not wander, a moving one's does (curvature noise)
    assert cv.Q(np.r_[x[:2], 0.0, x[3:]], 1.0)[3, 3] == 0.0 < cv.Q(x, 1.0)[3, 3]
    w, m, P = [0.5, 0.5], np.array([[0, 0, 1, math.pi - 0.1], [0, 0, 1, -math.pi + 0.1]]), \
        np.array([np.eye(4), np.eye(4)])
    mean, cov = moment_match(w, m, P)
    assert abs(abs(mean[3]) - math.pi) < 1e-12 and cov[3, 3] == pytest.approx(1.0 + 0.01)


def test_mode_filters_other_than_the_ukf_are_refused_without_jacobians():
    with pytest.raises(ValueError, match="needs modes with Jacobians F; cv, manoeuvre, stop"):
        IMM(MEAS, mode_filter="ekf")
    with pytest.raises(ValueError, match="'ukf' or 'ekf'"):
        IMM(MEAS, mode_filter="pf")
