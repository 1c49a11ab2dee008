"""One test suite over every estimator (EKF, UKF, IMM), FilterPy cross-check, truth
estimator and the forecast (paper §VI)."""

import math

import numpy as np
import pytest
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from boresight.camera import Camera, Mount
from boresight.estimation import (
    EKF,
    UKF,
    Estimate,
    Estimator,
    MerweSigmaPoints,
    PixelMeasurementModel,
    Pose,
    ProcessModel,
    TruthEstimator,
    average_nees_bounds,
    nees,
    propagate,
    sigma_point_forecast,
    simulate_target,
)
from boresight.estimation.base import residual_x, state_add, state_mean
from boresight.estimation.imm import IMM
from boresight.estimation.sigma_points import unscented_transform
from boresight.sensor import DetectionModel

CAM = Camera(Mount(np.pi / 2), fov=np.deg2rad(60))
PROC = ProcessModel(q_accel=0.05, q_turn=0.002)
MEAS = PixelMeasurementModel(CAM, sigma_px=2.0)
DT = 0.2
P0 = np.diag([4.0 ** 2, 4.0 ** 2, 1.0, 0.2 ** 2])

FILTERS = {
    "ekf": lambda **kw: EKF(PROC, MEAS, **kw),
    "ekf-casadi": lambda **kw: EKF(PROC, MEAS, jacobians="casadi", **kw),
    "ukf": lambda **kw: UKF(PROC, MEAS, **kw),
    "imm": lambda **kw: IMM(MEAS, **kw),
}


@pytest.fixture(params=list(FILTERS))
def make(request):
    return FILTERS[request.param]


def orbit_pose(p_target, t, radius=60.0, rate=0.1):
    """A banked aircraft circling with its belly camera on the target (outside the turn)."""
    a = rate * t
    p = np.array([p_target[0] - radius * math.cos(a), p_target[1] - radius * math.sin(a),
                  -200.0])
    return p, np.array([0.29, 0.02, a + math.pi / 2])


def run_filter(f, X, rng, det=None):
    """Filter one truth run ``X`` (K + 1, 4); returns the estimates after each update."""
    det = det or DetectionModel(CAM, sigma_px=2.0)
    out = []
    for k in range(1, len(X)):
        f.predict(DT)
        p_u, att = orbit_pose(X[k], k * DT)
        d = det.detect(p_u, att, [X[k, 0], X[k, 1], 0.0], rng)
        out.append(f.update(d.z, d.pose))
    return out


def converged(make, heading=0.4, steps=15, seed=0, **kw):
    rng = np.random.default_rng(seed)
    X = simulate_target([0.0, 0.0, 5.0, heading], DT, steps, PROC, rng, substeps=2)
    f = make(mean=X[0] + [2.0, -2.0, 0.5, 0.1], cov=P0, **kw)
    run_filter(f, X, rng)
    return f, X


# ---------------------------------------------------------------------------- common suite
def test_protocol_and_estimate_invariants(make):
    f, _ = converged(make)
    assert isinstance(f, Estimator)
    e = f.estimate
    assert isinstance(e, Estimate) and e.t == pytest.approx(15 * DT)
    np.testing.assert_array_equal(e.cov, e.cov.T)
    assert np.all(np.linalg.eigvalsh(e.cov) > 0)
    assert -math.pi < e.mean[3] <= math.pi
    with pytest.raises(ValueError):
        e.mean[0] = 1.0  # read-only
    ts = e.to_target_state()
    assert (ts.north, ts.speed) == (e.mean[0], e.mean[2])


def test_no_measurement_keeps_prior_and_prediction_grows_uncertainty(make):
    f, _ = converged(make)
    prior = f.predict(DT)
    e = f.update(None, None)
    assert e.accepted is None and math.isnan(e.nis)
    np.testing.assert_array_equal(e.mean, prior.mean)
    np.testing.assert_array_equal(e.cov, prior.cov)
    traces = [np.trace(f.predict(1.0).cov[:2, :2]) for _ in range(5)]
    assert np.all(np.diff(traces) > 0)
    assert f.estimate.t == pytest.approx(prior.t + 5.0)
    # the mean moves on along the heading while predicting blind (the IMM's mixture a little
    # less far: it gives some probability to a stop)
    m0 = prior.mean
    ahead = f.estimate.mean[:2] - m0[:2]
    unit = np.array([np.cos(m0[3]), np.sin(m0[3])])
    travel = 5.0 * m0[2]
    if isinstance(f, IMM):
        assert 0.6 * travel < ahead @ unit <= 1.02 * travel
        assert abs(ahead @ [-unit[1], unit[0]]) < 0.1 * travel
    else:
        np.testing.assert_allclose(ahead, travel * unit, rtol=0.05, atol=0.5)


def test_outlier_is_gated_and_state_unchanged(make):
    f, X = converged(make)
    prior = f.predict(DT)
    p_u, att = orbit_pose(X[-1], 16 * DT)
    pose = Pose(p_u, att)
    z_pred = MEAS.h(prior.mean, pose)
    e = f.update(z_pred + [250.0, -120.0], pose)
    assert e.accepted is False and e.nis > f.gate == pytest.approx(11.6183, abs=1e-3)
    np.testing.assert_array_equal(e.mean, prior.mean)
    np.testing.assert_array_equal(e.cov, prior.cov)
    assert f.n_rejected == 1
    n_acc = f.n_accepted
    e2 = f.update(z_pred + [1.0, -1.0], pose)  # a plausible one is used
    assert e2.accepted is True and e2.nis < f.gate and f.n_accepted == n_acc + 1
    assert e.t_measured < prior.t == e2.t_measured   # only the accepted update counts
    assert np.trace(e2.cov) < np.trace(prior.cov)
    # no gating: the same outlier is accepted
    g, _ = converged(make, gate_probability=None)
    g.predict(DT)
    assert g.update(z_pred + [250.0, -120.0], pose).accepted is True


def test_measurement_behind_camera_is_invalid(make):
    f, X = converged(make)
    prior = f.predict(DT)
    pose = Pose([X[-1, 0], X[-1, 1], -100.0], [math.pi, 0.0, 0.0])  # inverted: ground behind
    e = f.update([640.0, 480.0], pose)
    assert e.accepted is False and f.n_invalid == 1
    np.testing.assert_array_equal(e.mean, prior.mean)


def test_heading_wraps_at_pi(make):
    """A target driving across psi = +-pi, filter started on the other side of the cut."""
    rng = np.random.default_rng(11)
    X = [np.array([0.0, 0.0, 6.0, math.pi - 0.1])]
    for _ in range(60):  # a steady 0.02 rad/s right turn through heading pi
        x = propagate(X[-1], DT, (0.0, 0.02))
        X.append(state_add(x, 0.0))
    X = np.array(X)
    assert np.any(X[:, 3] > 3.0) and np.any(X[:, 3] < -3.0)
    f = make(mean=[1.0, -1.0, 6.3, -math.pi + 0.05], cov=P0)
    assert residual_x(f.estimate.mean, X[0])[3] == pytest.approx(0.15)
    ests = run_filter(f, X, rng)
    psi = np.array([e.mean[3] for e in ests])
    err = np.array([residual_x(e.mean, x)[3] for e, x in zip(ests, X[1:], strict=True)])
    assert np.all((psi > -math.pi) & (psi <= math.pi))
    assert np.max(np.abs(err)) < 0.3  # never a 2 pi jump
    assert abs(err[-1]) < 0.05
    assert abs(ests[-1].mean[2] - X[-1, 2]) < 0.5
    assert max(np.trace(e.cov) for e in ests) <= np.trace(P0) + 1.0
    assert f.n_rejected <= 1


@pytest.mark.parametrize("sigma_deg", [60.0, 120.0, 170.0])
def test_a_wide_heading_spread_survives_the_prediction(make, sigma_deg):
    """A heading known only to within +-sigma keeps that spread through a short prediction,
    up to what the unscented filters' sigma points represent (pi / sqrt(n): 90 deg for the
    UKF, 73 deg for an IMM mode's 6 states), where it is held. Wrapping the points' residuals
    folded the outer ones back and collapsed it instead (120 deg -> 2 deg)."""
    cov = np.diag([25.0, 25.0, 1.0, math.radians(sigma_deg) ** 2])
    f = make(mean=[0.0, 0.0, 6.0, 2.5], cov=cov)
    e = f.predict(0.1)
    sd = math.degrees(math.sqrt(e.cov[3, 3]))
    held = {"ukf": 90.0, "imm": math.degrees(math.pi / math.sqrt(6))}
    kind = "imm" if isinstance(f, IMM) else "ukf" if isinstance(f, UKF) else "ekf"
    assert sd == pytest.approx(min(sigma_deg, held.get(kind, math.inf)), rel=0.02)
    assert -math.pi < e.mean[3] <= math.pi


def test_the_heading_spread_is_held_with_its_correlations():
    from boresight.estimation.sigma_points import cap_heading_spread

    A = np.random.default_rng(1).normal(size=(6, 6))
    P = A @ A.T + np.diag([1, 1, 1, 30.0, 1, 1])
    C = cap_heading_spread(P, 1.0)
    assert C[3, 3] == pytest.approx(1.0) and np.all(np.linalg.eigvalsh(C) > 0)
    corr = lambda M: M / np.sqrt(np.outer(np.diag(M), np.diag(M)))  # noqa: E731
    np.testing.assert_allclose(corr(C), corr(P), atol=1e-12)
    np.testing.assert_array_equal(np.delete(np.delete(C, 3, 0), 3, 1),
                                  np.delete(np.delete(P, 3, 0), 3, 1))
    assert cap_heading_spread(P, 10.0) is P


def test_the_unscented_transform_of_points_wider_than_pi_is_the_prior():
    pts = MerweSigmaPoints(n=4)
    P = np.diag([4.0, 4.0, 1.0, math.radians(150.0) ** 2])
    sig = pts.points([1.0, 2.0, 3.0, 3.0], P)
    assert np.ptp(sig[:, 3]) > 2 * math.pi            # the outer points lie beyond +-pi
    mean, cov = unscented_transform(sig, *pts.weights(), np.zeros((4, 4)))
    np.testing.assert_allclose(cov, P, atol=1e-12)
    assert mean[3] == pytest.approx(3.0)


def test_reset(make):
    f, _ = converged(make)
    e = f.reset([1.0, 2.0, 3.0, 4.0], np.eye(4), t=7.0)
    assert e.t == 7.0 and f.n_accepted == 0 and f.n_rejected == 0
    assert e.mean[3] == pytest.approx(4.0 - 2 * math.pi)
    assert e.t_measured == -math.inf                 # an external cue is not a measurement
    assert f.predict(0.5).t_measured == -math.inf
    e = f.reset([1.0, 2.0, 3.0, 4.0], np.eye(4), t=7.0, t_measured=6.5)
    assert e.t_measured == 6.5 and f.update(None, None).t_measured == 6.5


@pytest.fixture(scope="module")
def monte_carlo_truth():
    """20 independent noise-driven targets, 30 s each, and their initial estimates."""
    rng = np.random.default_rng(2024)
    M, K = 20, 150
    x0 = np.column_stack([np.zeros(M), np.zeros(M), np.full(M, 5.0),
                          rng.uniform(-math.pi, math.pi, M)])
    X = simulate_target(x0, DT, K, PROC, rng, substeps=5)  # (K+1, M, 4)
    m0 = x0 + rng.standard_normal((M, 4)) @ np.linalg.cholesky(P0).T
    return X, m0


@pytest.mark.parametrize("kind", ["ekf", "ekf-casadi", "ukf"])
def test_nees_consistency_over_monte_carlo_runs(kind, monte_carlo_truth):
    """EKF and UKF on their own model (the IMM on its own: test_imm.py)."""
    make = FILTERS[kind]
    X, m0 = monte_carlo_truth
    M = X.shape[1]
    runs, nis = [], []
    for i in range(M):
        f = make(mean=m0[i], cov=P0)
        ests = run_filter(f, X[:, i], np.random.default_rng(100 + i))
        runs.append(nees(X[1:, i], [e.mean for e in ests], [e.cov for e in ests]))
        nis += [e.nis for e in ests if e.accepted]
    anees = np.mean(runs, axis=0)  # average over runs at each time step
    lo, hi = average_nees_bounds(M)
    inside = np.mean((anees >= lo) & (anees <= hi))
    late = anees[len(anees) // 2:].mean()
    print(f"ANEES: bounds ({lo:.2f}, {hi:.2f}), time-mean {anees.mean():.2f}, "
          f"late-half {late:.2f}, final {anees[-1]:.2f}, steps inside {inside:.1%}, "
          f"mean NIS {np.mean(nis):.3f} over {len(nis)}")
    assert lo <= late <= hi and lo <= anees.mean() <= hi
    assert inside >= 0.85
    # innovations are white for a consistent filter: mean NIS ~ 2 (a little less: gated tail)
    assert abs(np.mean(nis) - 2.0) < 4 * 2.0 / np.sqrt(len(nis))


# -------------------------------------------------------------------------------- cross checks
def test_ekf_casadi_and_analytic_jacobians_agree():
    a, _ = converged(FILTERS["ekf"], seed=3)
    b, _ = converged(FILTERS["ekf-casadi"], seed=3)
    np.testing.assert_allclose(a.estimate.mean, b.estimate.mean, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(a.estimate.cov, b.estimate.cov, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("alpha,beta,kappa", [(1.0, 2.0, 0.0), (0.5, 2.0, 1.0),
                                              (0.3, 2.0, -1.0)])
def test_ukf_matches_filterpy(alpha, beta, kappa):
    """Same fx/hx, residual and mean functions and sigma-point settings as FilterPy."""
    rng = np.random.default_rng(7)
    x0 = np.array([0.0, 0.0, 6.0, math.pi - 0.05])  # sigma points straddle +-pi
    X = simulate_target(x0, DT, 40, PROC, rng, substeps=2)
    P = np.diag([9.0, 9.0, 1.0, 0.3 ** 2])
    m0 = x0 + [2.0, -1.0, 0.5, 0.15]
    ours = UKF(PROC, MEAS, points=MerweSigmaPoints(alpha, beta, kappa), gate_probability=None,
               mean=m0, cov=P)
    fp = UnscentedKalmanFilter(
        dim_x=4, dim_z=2, dt=DT, fx=PROC.f, hx=lambda x, pose: MEAS.h(x, pose),
        points=MerweScaledSigmaPoints(4, alpha=alpha, beta=beta, kappa=kappa),
        x_mean_fn=state_mean, residual_x=residual_x, state_add=state_add)
    fp.x, fp.P, fp.R = state_add(m0, 0.0), P.copy(), MEAS.sigma_px ** 2 * np.eye(2)
    det = DetectionModel(CAM, sigma_px=2.0, p_miss=0.25)
    n_updates, psi = 0, [ours.estimate.mean[3]]
    for k in range(1, len(X)):
        fp.Q = PROC.Q(fp.x, DT)
        fp.predict()
        e = ours.predict(DT)
        np.testing.assert_allclose(e.mean, fp.x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(e.cov, fp.P, rtol=1e-9, atol=1e-9)
        p_u, att = orbit_pose(X[k], k * DT)
        d = det.detect(p_u, att, [X[k, 0], X[k, 1], 0.0], rng)
        e = ours.update(d.z, d.pose)
        if d.z is not None:
            fp.update(d.z, pose=d.pose)
            n_updates += 1
        np.testing.assert_allclose(e.mean, fp.x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(e.cov, fp.P, rtol=1e-9, atol=1e-9)
        psi.append(e.mean[3])
    assert n_updates > 20 and ours.n_accepted == n_updates
    psi = np.array(psi)  # the estimate crossed the +-pi cut
    assert np.any(psi > 2.5) and np.any(psi < -2.5)


def test_state_mean_is_circular():
    sig = np.array([[0, 0, 1, math.pi - 0.1], [0, 0, 1, -math.pi + 0.1]], float)
    assert abs(abs(state_mean(sig, [0.5, 0.5])[3]) - math.pi) < 1e-12
    assert residual_x([0, 0, 0, math.pi - 0.01], [0, 0, 0, -math.pi + 0.01])[3] == \
        pytest.approx(-0.02)


# ------------------------------------------------------------------------- truth and forecast
def test_truth_estimator():
    truth = lambda t: [t, 2 * t, 1.0, 4.0]  # noqa: E731
    est = TruthEstimator(truth)
    assert isinstance(est, Estimator)
    e = est.predict(0.5)
    np.testing.assert_allclose(e.mean, [0.5, 1.0, 1.0, 4.0 - 2 * math.pi])
    assert np.all(e.cov == 0) and est.update([1, 2], None) is e
    fed = TruthEstimator()
    fed.set_truth([3, 4, 5, 0.1], t=2.0)
    assert fed.estimate.t == 2.0 and fed.estimate.mean[0] == 3.0
    assert fed.reset([0, 0, 0, 0], np.eye(4), 1.0).mean[0] == 0.0


def test_sigma_point_forecast_grows_and_matches_ukf_prediction():
    f, _ = converged(FILTERS["ukf"])
    e = f.estimate
    times = e.t + np.arange(0, 21) * 0.5
    fc = sigma_point_forecast(e, times, PROC)
    assert fc.positions.shape == (9, 21, 2) and fc.weights.shape == (9,)
    assert fc.weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(fc.positions[:, 0], MerweSigmaPoints().points(e.mean, e.cov)[:, :2])
    np.testing.assert_allclose(np.einsum("i,ikj->kj", fc.weights, fc.positions),
                               fc.means[:, :2], atol=1e-9)
    spread = np.linalg.det(fc.covs[:, :2, :2])
    assert np.all(np.diff(spread) > 0)
    for _ in range(20):  # the forecast is the filter's own blind prediction
        f.predict(0.5)
    np.testing.assert_allclose(fc.means[-1], f.estimate.mean, atol=1e-9)
    np.testing.assert_allclose(fc.covs[-1], f.estimate.cov, rtol=1e-9, atol=1e-9)
    # a zero-covariance truth still grows uncertainty from the process noise
    tfc = sigma_point_forecast(Estimate(0.0, [0, 0, 5, 0], np.zeros((4, 4))), [0, 1, 2], PROC)
    assert np.ptp(tfc.positions[:, 0, 0]) < 1e-5 < np.ptp(tfc.positions[:, 2, 0])
    np.testing.assert_allclose(tfc.means[:, 0], [0, 5, 10], rtol=1e-3)  # E[cos psi] < 1
    with pytest.raises(ValueError):
        sigma_point_forecast(e, [e.t - 1.0], PROC)


def test_filter_keeps_the_time_of_its_last_measurement():
    from boresight.config import load_scenario
    from boresight.sim.build import build_setup

    setup = build_setup(load_scenario("straight", ["estimator.kind=ukf"]))
    tracker, cam = setup.tracker, setup.camera
    tracker.reset()
    from boresight.camera import Pose

    pose = Pose([0.0, 0.0, -120.0], [0.0, 0.0, 0.0])
    assert tracker.estimate.t_measured == -math.inf          # the cue is not a measurement
    last = -math.inf
    for k in range(1, 16):
        t = 0.1 * k
        truth = np.array([5.0 * t, 0.0, 0.0])
        z = cam.pixels(pose.p_ned, pose.attitude, truth) if k % 4 else None   # misses
        est = tracker.step(t, z, pose)
        if z is not None and est.accepted:
            last = t
        assert est.t_measured == last
    assert est.t_measured == pytest.approx(1.5)


def test_every_filter_forecasts_with_its_own_model(make):
    """``Estimate.forecast(times) -> Forecast``: the moment-matched Gaussian of the filter's
    own blind prediction at each time, its 9 sigma points and their weights."""
    f, _ = converged(make)
    e = f.estimate
    times = e.t + np.arange(0, 11) * 0.5
    fc = e.forecast(times)
    assert fc.positions.shape == (9, 11, 2) and fc.weights.shape == (9,)
    assert fc.means.shape == (11, 4) and fc.covs.shape == (11, 4, 4)
    assert fc.weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(np.einsum("i,ikj->kj", fc.weights, fc.positions),
                               fc.means[:, :2], atol=1e-9)
    np.testing.assert_allclose(fc.means[0], e.mean, atol=1e-9)
    assert np.all(np.diff(np.linalg.det(fc.covs[:, :2, :2])) > 0)
    assert np.all((fc.means[:, 3] > -math.pi) & (fc.means[:, 3] <= math.pi))
    blind = [f.predict(0.5) for _ in range(10)]
    tol = 0.05 if isinstance(f, EKF) else 1e-9    # the EKF predicts linearised, not by the UT
    np.testing.assert_allclose(fc.means[-1], blind[-1].mean, rtol=tol, atol=tol)
    np.testing.assert_allclose(fc.covs[-1], blind[-1].cov, rtol=3 * tol, atol=tol)
    if isinstance(f, IMM):
        assert fc.modes == ("cv", "manoeuvre", "stop")
        np.testing.assert_allclose(fc.mode_probabilities.sum(axis=1), 1.0)
        np.testing.assert_allclose(fc.mode_probabilities[0], e.predictor.mu)
    else:
        assert fc.modes == () and fc.mode_probabilities is None
    with pytest.raises(ValueError):
        e.forecast([e.t - 1.0])


@pytest.mark.parametrize("pose_bias", ["consider", "states", "inflate"])
def test_filters_told_the_navigation_error_stay_consistent(pose_bias, monte_carlo_truth):
    """The reported pose carries Gauss-Markov biases (and white noise) as the world draws them.
    Carrying them as states keeps the UKF's NEES inside its bounds; inflating R with their
    variance as if they were white does not (the filter averages a bias down)."""
    from boresight.camera import PoseErrorModel
    from boresight.sensor import NavigationErrors, Sensor
    from boresight.target import TargetState

    errors = PoseErrorModel.ins(pos_bias_m=1.3, alt_bias_m=2.5, att_bias_rad=0.0035,
                                yaw_bias_rad=0.0087, pos_tau_s=1100.0, att_tau_s=60.0,
                                pos_white_m=0.3, att_white_rad=0.001)
    meas = PixelMeasurementModel(CAM, sigma_px=2.0, pose_errors=errors, pose_bias=pose_bias)
    X, m0 = monte_carlo_truth
    M = X.shape[1]
    runs = []
    for i in range(M):
        rng = np.random.default_rng(300 + i)
        sensor = Sensor(DetectionModel(CAM, sigma_px=2.0, sigma_pos_m=0.3, sigma_att_rad=0.001),
                        DT, navigation=NavigationErrors(errors, DT, seed=(i, 2)))
        f = UKF(PROC, meas, mean=m0[i], cov=P0)
        ests = []
        for k in range(1, len(X)):
            f.predict(DT)
            p_u, att = orbit_pose(X[k, i], k * DT)
            x = np.zeros(12)
            x[0:3], x[6:9] = p_u, att
            d = sensor.frame(x, TargetState(k * DT, X[k, i, 0], X[k, i, 1], 0.0, 0.0, 0.0), rng)
            ests.append(f.update(d.z, d.pose))
        runs.append(nees(X[1:, i], [e.mean for e in ests], [e.cov for e in ests]))
    anees = np.mean(runs, axis=0)
    lo, hi = average_nees_bounds(M)
    inside = np.mean((anees >= lo) & (anees <= hi))
    print(f"{pose_bias}: ANEES {anees.mean():.2f} ({lo:.2f}, {hi:.2f}), inside {inside:.0%}")
    if pose_bias == "inflate":
        assert anees.mean() > 2 * hi
    else:
        assert lo <= anees.mean() <= hi and inside >= 0.7


def test_a_reinitialised_track_forecasts_with_its_filter(make):
    """The estimate a re-initialisation returns (what the planner gets on that frame) keeps
    the filter's own predictor, as every other estimate does."""
    from boresight.estimation.track import Tracker

    f = make(mean=[0.0, 0.0, 5.0, 0.0], cov=np.diag([1.0, 1.0, 0.5, 0.05]))
    tr = Tracker(f, [300.0, -200.0, 5.0, 0.0], np.diag([1.0, 1.0, 0.5, 0.05]), "x")
    det = DetectionModel(CAM, sigma_px=0.5)
    rng = np.random.default_rng(3)
    target = np.array([0.0, 0.0, 0.0, 0.0])
    e = None
    for k in range(1, 40):
        t = 0.1 * k
        d = det.detect(*orbit_pose(target, t), [target[0], target[1], 0.0], rng)
        e = tr.step(t, d.z, d.pose)
        if tr.reinit_times:
            break
    assert tr.reinit_times and e is not None and e.accepted is True
    assert e.predictor is not None and type(e.predictor) is type(f.estimate.predictor)
    assert np.hypot(*e.mean[:2]) < 10.0


@pytest.mark.parametrize("kind", ["ukf", "imm"])
@pytest.mark.parametrize("pose_bias", ["states", "consider"])
def test_a_reinitialised_track_keeps_what_it_knows_of_the_navigation_biases(kind, pose_bias):
    """The pose biases are the aircraft's, not the target's: a re-initialisation restarts the
    target part at the detections and keeps the bias states' mean and covariance (a reset to
    the cue returns them to their prior)."""
    from boresight.camera import PoseErrorModel
    from boresight.estimation.track import Tracker

    errors = PoseErrorModel.ins(pos_bias_m=1.3, att_bias_rad=0.0035, pos_tau_s=1100.0,
                                att_tau_s=60.0)
    meas = PixelMeasurementModel(CAM, sigma_px=0.5, pose_errors=errors, pose_bias=pose_bias)
    cov0 = np.diag([1.0, 1.0, 0.5, 0.05])
    f = UKF(PROC, meas, mean=[0.0, 0.0, 5.0, 0.0], cov=cov0) if kind == "ukf" \
        else IMM(meas, mean=[0.0, 0.0, 5.0, 0.0], cov=cov0)
    modes = [f] if kind == "ukf" else f.filters
    nk = [m.nk for m in modes]
    prior = modes[0].P[nk[0]:, nk[0]:].copy()
    assert prior.shape[0] >= 4
    tr = Tracker(f, [0.0, 0.0, 0.0, 0.0], cov0, kind)
    det = DetectionModel(CAM, sigma_px=0.5)
    rng = np.random.default_rng(3)
    target = np.zeros(4)
    bias = meas.bias_states()
    phi, Q = np.diag(bias.phi(0.1)), bias.Q(0.1)
    # a good track for 10 s (the bias block learns or correlates), then the target jumps 60 m
    held = None
    for k in range(1, 200):
        t = 0.1 * k
        if k >= 100:
            target = np.array([60.0, -40.0, 0.0, 0.0])
        held = [(m.x[n:].copy(), m.P[n:, n:].copy()) for m, n in zip(modes, nk, strict=True)]
        d = det.detect(*orbit_pose(target, t), [target[0], target[1], 0.0], rng)
        tr.step(t, d.z, d.pose)
        if tr.reinit_times:
            break
    assert tr.reinit_times and held is not None
    assert np.hypot(*(f.estimate.mean[:2] - target[:2])) < 10.0
    for m, n, (xb, Pb) in zip(modes, nk, held, strict=True):
        # the bias block as the frame's prediction left it (a Gauss-Markov step, no update;
        # the IMM's mixing of its modes moves it by a little more)
        sd = np.sqrt(np.diag(prior))
        tol = 1e-6 if kind == "ukf" else 0.03
        np.testing.assert_allclose(m.x[n:] / sd, phi @ xb / sd, rtol=0, atol=tol)
        np.testing.assert_allclose(m.P[n:, n:] / np.outer(sd, sd),
                                   (phi @ Pb @ phi + Q) / np.outer(sd, sd), rtol=0, atol=tol)
        np.testing.assert_allclose(m.P[:n, n:], 0.0, atol=1e-12)
        if pose_bias == "states":
            assert not np.allclose(Pb, prior, rtol=0.05)    # it had learnt something to keep
    tr.reset()
    for m, n in zip(modes, nk, strict=True):
        np.testing.assert_allclose(m.P[n:, n:], prior)
        np.testing.assert_allclose(m.x[n:], 0.0)
