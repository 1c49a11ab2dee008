"""What is possible: one trajectory optimisation over a whole run with full knowledge of the
target's future, against which the online planner is judged. Writes one JSON (default
benchmarks/results/offline_optimum.json) and prints one line per scenario.

    python benchmarks/offline_optimum.py [--scenarios a,b] [--set key=value ...]
        [--node-s 0.5] [--duration S] [--tail S] [--no-margins] [--out FILE]

The NLP is the MPC's own (:class:`boresight.planning.mpc.transcription.Transcription`: the same
model, envelope rows at every RK4 sub-step, objective, weights and -- for an airframe with a
lift curve -- the lift penalty), stretched over the whole run and a ``tail`` beyond it (default
30 s): uniform nodes of ``node-s`` from the scenario's start state, the true target's path node
by node. Only the run's own ``duration`` is counted: without the tail the optimum spends its
last seconds flying away with the camera pitched back, a turn-around it never has to fly
(measured: up to +0.07, on the Aerosonde's straight target), which no online planner can copy.
It is solved from several starts -- the online planner's own closed-loop flight (a start near
what the planner flew; its optimisation need not end above that flight: the smooth reward is
not the fraction in view) and the planner's constant-bank rollouts -- with the reward sharpened
in steps (tau 0.05 -> 0.02 with the scenario's weights, then 0.01 -> 0.005 on visibility alone:
the shaping terms only guide the first steps). Each solution is checked on a 0.1-s grid: every
node is re-integrated from its start state with its own forces and moments (RK4, the plant's
model) and the fraction of grid points with the target in the camera's cone and range is
reported, with the largest envelope excess there and each loss of the target (start and
duration [s]). In a scenario's steady wind the NLP is the planner's air-relative model with
the true steady wind (turbulence and gusts are not foreseen). These are lower bounds on the
true optimum (local optima) and upper references for an online planner, in the conditions of
the scenario they come from. Single thread; one scenario takes 5-10 minutes.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

TAUS = (0.05, 0.02, 0.01, 0.005)
#: the last steps maximise visibility alone (the shaping terms only guide the first ones)
PURE_FROM = 2
SHAPING = ("w_centring", "w_cos", "w_offset", "w_term_cos", "w_term_offset")
CHECK_DT = 0.1


def _nlp(setup, node_s: float, span: float, no_margins: bool = False):
    """The planner's transcription over the whole run (uniform nodes) and its settings;
    ``no_margins``: the envelope's own limits and the full moment bounds instead of the
    planner's tightened ones."""
    from boresight.planning.mpc.transcription import Transcription

    s = setup.planner.s
    n = int(round(span / node_s))
    rep = dataclasses.replace
    ts = rep(s.transcription, nodes=n, node_growth=1.0, fine_nodes=0)
    if no_margins:
        ts = rep(ts, margin_angle=0.0, margin_airspeed=0.0, margin_altitude=0.0,
                 moment_fraction=1.0)
    s = rep(s, transcription=ts, recapture=rep(s.recapture, enabled=False))
    return Transcription(setup.params, setup.envelope, s), s


def _target_path(setup, tr, node_s: float):
    """The true target at the node boundaries: node starts and straight chords."""
    from boresight.planning.mpc.layout import NodeTargets

    t = node_s * np.arange(tr.N + 1)
    states = [setup.target.state(float(tk)) for tk in t]
    pos = np.array([[s.north, s.east] for s in states])
    return NodeTargets(pos=pos[:-1], vel=np.diff(pos, axis=0) / node_s,
                       down=float(states[0].p_ned[2]), tau_extra=np.zeros(tr.N),
                       rho=np.zeros(tr.N)), states


def _from_run(run, setup, tr, node_s: float, wind: np.ndarray | None) -> np.ndarray:
    """The closed-loop flight as a start: states at the node ends (air-relative in wind),
    forces averaged per node; past the run's end its last forces held (the tail)."""
    from boresight.aircraft import air_relative, rk4_step

    X, U = np.empty((tr.N, 12)), np.empty((tr.N, 6))
    lo, hi = tr.u_bounds(-1), tr.u_bounds(1)
    for k in range(tr.N):
        a, b = np.searchsorted(run.t, [k * node_s - 1e-9, (k + 1) * node_s - 1e-9])
        if b < len(run.t):
            X[k] = run.x[b] if wind is None else air_relative(run.x[b], wind)
            U[k] = np.clip(run.u[a:max(b, a + 1)].mean(axis=0), lo, hi)
            continue
        U[k], x = U[k - 1], X[k - 1]
        for _ in range(5):
            x = rk4_step(x, U[k], setup.params, node_s / 5, wind)
        X[k] = x
    return tr.pack(X, U)


def _check(setup, tr, w: np.ndarray, x0: np.ndarray, node_s: float, duration: float,
           wind: np.ndarray | None = None) -> dict:
    """Fraction in view over ``[0, duration)`` and envelope excess on a CHECK_DT grid, each
    node re-integrated from its start state with its own controls (in the steady ``wind``)."""
    from boresight.aircraft import rk4_step

    X, U = tr.unpack(w)
    n_sub = max(1, int(round(node_s / CHECK_DT)))
    h = node_s / n_sub
    seen, xs = [], []
    for k in range(tr.N):
        x = x0 if k == 0 else X[k - 1]
        for j in range(n_sub):
            tk = k * node_s + j * h
            if tk >= duration - 1e-9:
                break
            p_t = setup.target.state(tk).p_ned
            seen.append(bool(setup.camera.sees(x[:3], x[6:9], p_t)))
            xs.append(x)
            x = rk4_step(x, U[k], setup.params, h, wind)
    ex = setup.envelope.excess(np.array(xs).T)
    out = np.diff(np.r_[0, ~np.array(seen), 0].astype(int))
    losses = [[round(a * CHECK_DT, 1), round((b - a) * CHECK_DT, 1)]
              for a, b in zip(np.flatnonzero(out == 1), np.flatnonzero(out == -1), strict=True)]
    return {"fraction_in_view": float(np.mean(seen)),
            "envelope_excess": {k: round(float(v), 4) for k, v in ex.items() if v > 1e-6},
            "losses_s": losses}


def _solve(tr, variant, w0, params_for_tau, bounds, max_iter: int) -> tuple[np.ndarray, dict]:
    from boresight.planning.mpc.solver import derivative_options

    opts = {**derivative_options(variant), "print_time": False, "ipopt.print_level": 0,
            "ipopt.sb": "yes", "ipopt.max_iter": max_iter, "ipopt.tol": 1e-6,
            "ipopt.acceptable_tol": 1e-3, "ipopt.acceptable_iter": 10,
            "ipopt.mu_strategy": "adaptive", "ipopt.linear_solver": "mumps"}
    solver = ca.nlpsol("offline", "ipopt", variant["nlp"], opts)
    w, log = np.asarray(w0, dtype=float), []
    for i, tau in enumerate(TAUS):
        t0 = time.perf_counter()
        r = solver(x0=w, p=params_for_tau(tau, i >= PURE_FROM), lbx=bounds.lbw, ubx=bounds.ubw,
                   lbg=bounds.lbg, ubg=bounds.ubg)
        st = solver.stats()
        w_new = np.asarray(r["x"]).ravel()
        g = np.asarray(r["g"]).ravel().reshape(tr.N, tr.g_block)
        defect = float(np.max(np.abs(g[:, :12])))
        log.append({"tau": tau, "status": st["return_status"], "iterations": st["iter_count"],
                    "objective": float(r["f"]), "defect": defect,
                    "time_s": round(time.perf_counter() - t0, 2)})
        if np.all(np.isfinite(w_new)) and defect < 1e-3:
            w = w_new
    return w, {"steps": log}


def one(name: str, overrides: list[str], node_s: float, duration: float | None,
        tail: float, max_iter: int, no_margins: bool = False) -> dict:
    from boresight.aircraft import air_relative
    from boresight.config import load_scenario
    from boresight.planning.mpc.layout import INDEX
    from boresight.planning.mpc.receding import Receding
    from boresight.planning.mpc.recovery import start_bounds
    from boresight.sim.build import build_setup
    from boresight.sim.closed_loop import simulate

    sc = load_scenario(name, overrides)
    setup = build_setup(sc)
    if getattr(setup.planner, "tr", None) is None:
        raise SystemExit(f"{name}: the offline optimum needs the MPC planner (planner.kind: mpc)")
    duration = float(duration or setup.duration)
    run = simulate(setup)
    online = float(np.mean(run.visible[run.t < duration - 1e-9]))
    tr, s = _nlp(setup, node_s, duration + tail, no_margins)
    path, _ = _target_path(setup, tr, node_s)
    # in wind: the planner's air-relative model with the true steady wind (turbulence and
    # gusts are not foreseen), the states' body velocity relative to the air
    wind = (None if setup.wind is None or setup.planner_wind == "none"
            else np.asarray(setup.wind.steady_ned, dtype=float))
    x0 = np.asarray(setup.x0, dtype=float)
    if wind is not None:
        x0 = air_relative(x0, wind)

    def params_for_tau(tau: float, pure: bool) -> np.ndarray:
        p = tr.parameters(x0, run.u[0], path, node_s, tau, 0.0, setup.camera, wind)
        if pure:
            p[[INDEX[k] for k in SHAPING]] = 0.0
        return p

    bounds = start_bounds(tr, x0, params_for_tau(TAUS[0], False), node_s)
    rec = Receding(tr, setup.params, setup.envelope, s.receding)
    rec.wind = np.zeros(3) if wind is None else wind
    va = rec.rollout_airspeed(x0)
    starts = {"online flight": _from_run(run, setup, tr, node_s, wind)}
    for bank in s.receding.bank_guesses:
        starts[f"rollout {math.degrees(bank):+.0f} deg"] = rec.rollout(x0, node_s, bank, va)[0]
    results = {}
    for label, w0 in starts.items():
        t0 = time.perf_counter()
        w, info = _solve(tr, tr.variants[0], w0, params_for_tau, bounds, max_iter)
        info.update(_check(setup, tr, w, x0, node_s, duration, wind),
                    time_s=round(time.perf_counter() - t0, 1))
        results[label] = info
        print(f"  {name} from {label}: in view {info['fraction_in_view']:.3f} "
              f"({info['time_s']} s)", flush=True)
    best = max(results, key=lambda k: results[k]["fraction_in_view"])
    return {"scenario": name, "overrides": overrides, "no_margins": no_margins,
            "duration_s": duration, "tail_s": tail,
            "steady_wind_ned_mps": None if wind is None else [round(float(v), 3) for v in wind],
            "node_s": node_s,
            "nodes": tr.N, "online_fraction_in_view": online, "best_start": best,
            "offline_fraction_in_view": results[best]["fraction_in_view"], "starts": results}


def main(argv: list[str] | None = None) -> int:
    from boresight import __version__
    from boresight.io import write_json_atomic

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default="paper-straight")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE")
    ap.add_argument("--node-s", type=float, default=0.5)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--tail", type=float, default=30.0,
                    help="seconds optimised beyond the run and not counted")
    ap.add_argument("--max-iter", type=int, default=1500)
    ap.add_argument("--no-margins", action="store_true",
                    help="the envelope's own limits and full moment bounds, not the planner's")
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).parent / "results" / "offline_optimum.json")
    a = ap.parse_args(argv)
    rows = []
    for name in a.scenarios.split(","):
        r = one(name, a.overrides, a.node_s, a.duration, a.tail, a.max_iter, a.no_margins)
        rows.append(r)
        print(f"{name:16s} offline {r['offline_fraction_in_view']:.3f} (from {r['best_start']})"
              f", online {r['online_fraction_in_view']:.3f}", flush=True)
    write_json_atomic(a.out, {"benchmark": "offline_optimum", "boresight_version": __version__,
                              "check_dt_s": CHECK_DT, "taus": list(TAUS), "results": rows})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
