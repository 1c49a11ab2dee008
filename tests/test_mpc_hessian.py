"""The MPC's convexified Lagrangian Hessian (``planner.mpc.hessian: convexified``): its split
is exact, it is positive semi-definite and lies above the exact Hessian, and the NLP it solves
has the exact Hessian's solutions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from boresight.aircraft import AircraftParams, Envelope
from boresight.camera import Camera, Mount
from boresight.planning.horizon import FixedHorizon
from boresight.planning.mpc import (
    MPCPlanner,
    MPCSettings,
    RecaptureSettings,
    SolverSettings,
    TranscriptionSettings,
)
from boresight.planning.mpc.assembly import global_index, project_psd
from boresight.planning.mpc.layout import NodeTargets
from boresight.planning.mpc.solver import Solvers, solve
from boresight.plant.aerosonde import AerodynamicPlant
from boresight.sim.closed_loop import initial_state
from boresight.target import Straight

N = 6


def _planner(hessian: str, recapture: bool = False, lift: bool = False) -> MPCPlanner:
    """A small, uncompiled planner (the paper's objective, Method 2); with ``lift`` an
    airframe's lift curve, its penalty and its rows (one per sub-step)."""
    curve = AerodynamicPlant(AircraftParams.aerosonde()).lift_curve() if lift else None
    s = MPCSettings(transcription=TranscriptionSettings(nodes=N, lift=curve, lift_cap=lift),
                    solver=SolverSettings(jit=False, hessian=hessian, max_solve_time_s=10.0),
                    recapture=RecaptureSettings(enabled=recapture))
    cam = Camera(Mount.degrees(90.0), fov=math.radians(60.0), max_range=600.0)
    return MPCPlanner(AircraftParams.aerosonde(), Envelope(), cam, s, FixedHorizon(12.0))


@pytest.fixture(scope="module")
def planners() -> tuple[MPCPlanner, MPCPlanner]:
    return _planner("exact", recapture=True), _planner("convexified", recapture=True)


def _point(tr, seed: int, recapture: bool = False):
    """An NLP point: a plausible state and control at every node, the target 80 m ahead
    driving north, random multipliers of both signs."""
    rng = np.random.default_rng(seed)
    x0 = initial_state(north=-80.0, east=20.0, altitude=150.0, airspeed=20.0, heading=0.3)
    X = np.tile(x0, (N, 1)) + rng.normal(0.0, 1.0, (N, 12)) * [20, 20, 5, 1, 1, 1, .2, .2, .3,
                                                               .2, .2, .2]
    X[:, 0] += 20.0 * 2.0 * np.arange(1, N + 1)
    U = rng.normal(0.0, 1.0, (N, 6)) * [5, 2, 30, .5, .5, .3] + [0, 0, -130, 0, 0, 0]
    pos = np.c_[2.0 * 3.0 * np.arange(N), np.zeros(N)]
    rho = np.full(N, 0.5) if recapture else np.zeros(N)
    sigma = (pos[None] + rng.normal(0.0, 20.0, (9, N, 2))) if recapture else None
    path = NodeTargets(pos, np.tile([3.0, 0.0], (N, 1)), 0.0, np.zeros(N), rho, sigma,
                       np.full(9, 1.0 / 9.0) if recapture else None)
    p = tr.parameters(x0, np.zeros(6), path, 2.0, 0.02, 0.001, Camera(
        Mount.degrees(90.0), fov=math.radians(60.0), max_range=600.0))
    lam_g = rng.normal(0.0, 1.0, tr.g_block * N)
    return tr.pack(X, U), p, 1.0, lam_g


def _dense_upper(H) -> np.ndarray:
    A = np.asarray(H.full()) if hasattr(H, "full") else np.asarray(H)
    return A + np.triu(A, 1).T


@pytest.mark.parametrize("variant, lift", [(0, False), (1, False), (0, True)],
                         ids=["tracking", "recapture", "airframe-lift-rows"])
def test_the_split_blocks_sum_to_the_exact_hessian(planners, variant, lift):
    exact, convex = planners if not lift else (_planner("exact", lift=True),
                                               _planner("convexified", lift=True))
    if lift:
        assert exact.tr.n_lift == exact.tr.M
    w, p, lf, lg = _point(exact.tr, seed=variant, recapture=variant == 1)
    H = _dense_upper(exact.tr.variants[variant]["hess_l"](w, p, lf, lg))
    cb = convex.tr.variants[variant]["hess_l"]
    blocks = [np.asarray(b) for b in cb.blocks(w, p, lf, lg)]
    gidx, S = global_index(N), np.zeros_like(H)
    for B, (local, _) in zip(blocks, cb.parts, strict=True):
        m = len(local)
        B = B.reshape(m, N, m).transpose(1, 0, 2)
        for k in range(N):
            g = gidx[k, local]
            ok = g >= 0
            S[np.ix_(g[ok], g[ok])] += B[k][np.ix_(ok, ok)]
    assert np.abs(H).max() > 1.0            # a Hessian with something in it
    np.testing.assert_allclose(S, H, rtol=1e-9, atol=1e-9 * np.abs(H).max())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_convexified_hessian_is_psd_and_above_the_exact_one(planners, seed):
    exact, convex = planners
    w, p, lf, lg = _point(exact.tr, seed)
    H = _dense_upper(exact.tr.variants[0]["hess_l"](w, p, lf, lg))
    C = _dense_upper(convex.tr.variants[0]["hess_l"](w, p, lf, lg))
    scale = np.abs(H).max()
    assert np.linalg.eigvalsh(H).min() < -1e-3 * scale     # indefinite: there is work to do
    assert np.linalg.eigvalsh(C).min() > -1e-9 * scale      # positive semi-definite
    assert np.linalg.eigvalsh(C - H).min() > -1e-9 * scale  # only negative curvature removed
    assert not np.allclose(C, H)


def test_both_hessians_solve_to_the_same_plan(planners):
    """The convexified Hessian changes IPOPT's path, not the NLP: started from the exact
    Hessian's converged plan, it stays there; the exact Hessian started from the convexified
    one's plan and multipliers stays there too (its iterations only bring the barrier
    parameter down from the warm start's ``mu_init``)."""
    exact, convex = planners
    x0 = initial_state(north=-60.0, east=30.0, altitude=150.0, airspeed=20.0, heading=0.0)
    plan = exact.plan(0.0, x0, Straight(0.0, 0.0, 3.0, 0.0).state(0.0))
    assert not plan.stats.fallback
    tr = exact.tr
    path = NodeTargets(np.c_[3.0 * plan.node_dt * np.arange(N), np.zeros(N)],
                       np.tile([3.0, 0.0], (N, 1)), 0.0, np.zeros(N), np.zeros(N))
    p = tr.parameters(x0, np.zeros(6), path, plan.node_dt, 0.02, 0.001, exact.camera)
    tight = SolverSettings(jit=False, tol=1e-8, acceptable_tol=1e-8, acceptable_iter=15,
                           max_iter=300, max_cold_iter=300)
    se = Solvers(tr.variants[0], tight, tr, 0.02)
    sc = Solvers(convex.tr.variants[0], SolverSettings(**{**tight.__dict__,
                                                          "hessian": "convexified"}),
                 convex.tr, 0.02)
    ref = solve(se.cold, tr, tr.pack(plan.predicted_states[1:], plan.controls), p)
    assert ref.ok
    mine = solve(sc.cold, convex.tr, ref.w, p)
    assert mine.ok
    np.testing.assert_allclose(mine.w, ref.w, atol=1e-4)
    assert mine.f == pytest.approx(ref.f, abs=1e-6 * max(1.0, abs(ref.f)))
    back = solve(se.warm, tr, mine.w, p, mine.lam_x, mine.lam_g)
    assert back.ok and back.iterations <= 8
    np.testing.assert_allclose(back.w, mine.w, atol=1e-5)


def test_the_projection_splits_uncoupled_variables_and_equals_the_full_eigenproblem():
    """Projected component by component (variables no matrix couples) or as a whole: the
    same matrices; negative eigenvalues gone, positive ones kept."""
    rng = np.random.default_rng(5)
    n, K = 9, 4
    B = np.zeros((K, n, n))
    for comp in ([0, 3, 4], [1, 7], [2], [5, 6, 8]):   # three couplings and a lone variable
        A = rng.normal(size=(K, len(comp), len(comp)))
        B[:, np.array(comp)[:, None], np.array(comp)[None, :]] = A + A.transpose(0, 2, 1)
    B[:, 2, 2] = [-1.0, 2.0, -3.0, 0.5]
    lam, Q = np.linalg.eigh(B)
    full = np.matmul(Q * np.maximum(lam, 0.0)[:, None, :], Q.transpose(0, 2, 1))
    got = project_psd(B)
    np.testing.assert_allclose(got, full, atol=1e-12)
    assert np.linalg.eigvalsh(got).min() > -1e-12
    assert lam.min() < -0.1                        # there was something to remove
    np.testing.assert_allclose(got[:, 2, 2], [0.0, 2.0, 0.0, 0.5])
