import casadi as ca
import numpy as np
import pytest

from boresight.aircraft import (
    AircraftParams,
    Envelope,
    dynamics,
    gravity_body,
    rigid_body_derivative,
    rk4_step,
)
from boresight.frames import R_bv

P = AircraftParams.aerosonde()


def test_gammas_match_reference_values():
    ref = [0.121472, 0.774655, 1.225252, 0.083866, 0.823436, 0.106079, -0.168263, 0.574245]
    np.testing.assert_allclose(P.gammas, ref, atol=1e-6)


def independent_derivative(x, f, mom, prm):
    """eqs. 1-4 written out with matrices, independently of the library."""
    pn, pe, pd, u, v, w, phi, th, psi, p, q, r = x
    Jx, Jy, Jz, Jxz = prm.Jx, prm.Jy, prm.Jz, prm.Jxz
    J = np.array([[Jx, 0, -Jxz], [0, Jy, 0], [-Jxz, 0, Jz]])
    om = np.array([p, q, r])
    om_dot = np.linalg.solve(J, mom - np.cross(om, J @ om))  # Euler's equations
    vel = np.array([u, v, w])
    v_dot = -np.cross(om, vel) + np.asarray(f) / prm.mass
    W = np.array([[1, np.sin(phi) * np.tan(th), np.cos(phi) * np.tan(th)],
                  [0, np.cos(phi), -np.sin(phi)],
                  [0, np.sin(phi) / np.cos(th), np.cos(phi) / np.cos(th)]])
    return np.r_[R_bv(phi, th, psi) @ vel, v_dot, W @ om, om_dot]


def random_state(rng):
    return np.r_[rng.uniform(-500, 500, 2), rng.uniform(-300, -50), rng.uniform(10, 30),
                 rng.uniform(-3, 3, 2), rng.uniform(-1, 1, 2), rng.uniform(-3, 3),
                 rng.uniform(-1, 1, 3)]


def test_rigid_body_matches_independent_euler_equations():
    rng = np.random.default_rng(0)
    for _ in range(200):
        x = random_state(rng)
        f, m = rng.uniform(-100, 100, 3), rng.uniform(-5, 5, 3)
        np.testing.assert_allclose(rigid_body_derivative(x, f, m, P),
                                   independent_derivative(x, f, m, P), rtol=1e-10, atol=1e-10)


def test_numeric_and_casadi_are_one_definition():
    X, F, M = ca.SX.sym("x", 12), ca.SX.sym("f", 3), ca.SX.sym("m", 3)
    fun = ca.Function("f", [X, F, M], [rigid_body_derivative(X, F, M, P)])
    rng = np.random.default_rng(1)
    for _ in range(20):
        x, f, m = random_state(rng), rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(np.array(fun(x, f, m)).ravel(),
                                   rigid_body_derivative(x, f, m, P), atol=1e-12)
    U = ca.SX.sym("u", 6)
    step = ca.Function("s", [X, U], [rk4_step(X, U, P, 0.1)])
    x, u = random_state(rng), rng.normal(size=6)
    np.testing.assert_allclose(np.array(step(x, u)).ravel(), rk4_step(x, u, P, 0.1), atol=1e-10)


def test_gravity_body_is_rotated_weight():
    phi, th, psi = 0.3, -0.2, 1.1
    g_b = gravity_body(phi, th, P.mass, P.gravity)
    np.testing.assert_allclose(R_bv(phi, th, psi) @ g_b, [0, 0, P.mass * P.gravity], atol=1e-12)


def test_free_rigid_body_conserves_energy_and_angular_momentum():
    x = np.array([0, 0, -100, 20, 1, -0.5, 0.2, 0.1, 0.3, 0.8, -0.6, 0.5])
    J = np.array([[P.Jx, 0, -P.Jxz], [0, P.Jy, 0], [-P.Jxz, 0, P.Jz]])

    def invariants(x):
        om = x[9:12]
        vel_ned = R_bv(*x[6:9]) @ x[3:6]
        h_ned = R_bv(*x[6:9]) @ (J @ om)
        ke = 0.5 * P.mass * x[3:6] @ x[3:6] + 0.5 * om @ J @ om
        return ke, h_ned, vel_ned

    ke0, h0, v0 = invariants(x)
    zero = np.zeros(3)
    for _ in range(1000):  # 10 s
        k1 = rigid_body_derivative(x, zero, zero, P)
        k2 = rigid_body_derivative(x + 0.005 * k1, zero, zero, P)
        k3 = rigid_body_derivative(x + 0.005 * k2, zero, zero, P)
        k4 = rigid_body_derivative(x + 0.01 * k3, zero, zero, P)
        x = x + 0.01 / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    ke1, h1, v1 = invariants(x)
    assert ke1 == pytest.approx(ke0, rel=1e-6)
    np.testing.assert_allclose(h1, h0, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(v1, v0, rtol=1e-5, atol=1e-6)  # no force: straight line


def test_dynamics_adds_gravity_and_level_trim_holds():
    x = np.array([0, 0, -100, 20, 0, 0, 0, 0, 0, 0, 0, 0.0])
    u = np.array([0, 0, -P.mass * P.gravity, 0, 0, 0])  # lift = weight
    np.testing.assert_allclose(dynamics(x, u, P), [20, 0, 0] + [0] * 9, atol=1e-12)
    x1 = rk4_step(x, u, P, 0.5)
    np.testing.assert_allclose(x1, x + np.r_[10, 0, 0, [0] * 9], atol=1e-12)
    falling = dynamics(x, np.zeros(6), P)
    assert falling[5] == pytest.approx(P.gravity)


def test_rk4_converges_fourth_order():
    x = np.array([0, 0, -100, 20, 1, 0.5, 0.3, 0.1, 0.2, 0.4, 0.2, -0.3])
    u = np.array([5, 1, -140, 0.5, -0.3, 0.2])

    def integrate(dt, T=2.0):
        y = x.copy()
        for _ in range(int(round(T / dt))):
            y = rk4_step(y, u, P, dt)
        return y

    ref = integrate(0.001)
    e1 = np.linalg.norm(integrate(0.1) - ref)
    e2 = np.linalg.norm(integrate(0.05) - ref)
    assert 10 < e1 / e2 < 22  # ~16 for a fourth-order method


def test_envelope_excess_reports_largest_excess_per_limit():
    env = Envelope()
    x = np.zeros((12, 3))
    x[2] = [-100, -30, -350]          # altitude 100, 30 (10 below), 350 (50 above)
    x[3] = [20, 14, 20]               # 1 m/s below airspeed_min
    x[6] = np.deg2rad([0, 50, -47])   # roll 5 deg over
    ex = env.excess(x, f_aero=np.array([[70, 0, 0], [0, 0, 30], [0, -500, 0]]))
    assert ex["altitude_m"] == pytest.approx(50)
    assert ex["airspeed_mps"] == pytest.approx(1.0)
    assert ex["roll_deg"] == pytest.approx(5.0)
    assert ex["fx_N"] == pytest.approx(10)
    assert ex["fy_N"] == pytest.approx(5)
    assert ex["fz_N"] == pytest.approx(100)
    assert ex["pitch_deg"] == 0.0
    viol = env.violations(x)
    assert set(viol) == {"altitude_m", "airspeed_mps", "roll_deg"}
