"""IPOPT on the MPC's NLP: the solver instances (cold, first-call multistart, warm-started) and
one *anytime* solve with its statistics.

The solver is IPOPT with MUMPS, the exact Lagrangian Hessian and the hand-assembled sparse
derivatives of :mod:`boresight.planning.mpc.transcription`, warm-started primal and dual.

**Anytime.** IPOPT calls :class:`Watch` after every iteration (its ``iteration_callback``). The
watch keeps the best iterate so far whose shooting defects are below ``accept_defect`` (the
lowest objective), and stops the solve when the wall-clock deadline of the replan has passed.
The iteration caps (``max_iter`` ...) decide what is flown -- the same iterates on an idle and
on a loaded machine; the deadline is a safety net for a machine too slow for them: the solve
ends where it is, and the planner flies the final or the best kept iterate if it passes the
acceptance check, else its best candidate (never the fallback guidance for want of time).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from boresight.planning.mpc.recovery import Bounds
from boresight.planning.mpc.settings import SolverSettings
from boresight.planning.mpc.transcription import Transcription

__all__ = ["Solvers", "SolveResult", "Watch", "solve", "ipopt_split_ms", "derivative_options"]


@dataclass
class SolveResult:
    """One solve: the final iterate and its multipliers, whether IPOPT converged, its status
    and iteration count, its statistics, the best kept iterate ``(w, lam_x, lam_g)`` (None if
    no iterate had small defects) and whether the deadline ended it."""

    w: np.ndarray
    f: float
    ok: bool
    lam_x: np.ndarray
    lam_g: np.ndarray
    status: str
    iterations: int
    stats: dict[str, Any]
    best: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    deadline_hit: bool = False


class Watch(ca.Callback):
    """IPOPT's iteration callback (module doc): keeps the best iterate with shooting defects
    below ``accept_defect`` and asks IPOPT to stop once ``deadline`` (``time.perf_counter``) has
    passed. ``delay_s`` makes every iteration that much slower (a machine under load, for
    tests and benchmarks)."""

    def __init__(self, tr: Transcription, accept_defect: float) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.npar = tr.nw, tr.g_block * tr.N, tr.np
        self.N, self.block, self.accept = tr.N, tr.g_block, accept_defect
        self.delay_s = 0.0
        self.reset(math.inf)
        self.construct("mpc_watch", {})

    def reset(self, deadline: float) -> None:
        self.deadline, self.hit, self.best_f = deadline, False, math.inf
        self.best: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = {"x": self.nx, "f": 1, "g": self.ng, "lam_x": self.nx, "lam_g": self.ng,
             "lam_p": self.npar, "p": self.npar}[ca.nlpsol_out(i)]
        return ca.Sparsity.dense(n, 1)

    def has_eval_buffer(self) -> bool:
        return True

    def eval_buffer(self, arg: tuple[memoryview, ...], res: tuple[memoryview, ...]) -> int:
        """One iteration (raw buffers, no copies but of a kept iterate)."""
        if self.delay_s > 0.0:
            time.sleep(self.delay_s)
        f = float(np.frombuffer(arg[1])[0])
        if np.isfinite(f) and f < self.best_f:   # the defects only of a better iterate
            g = np.frombuffer(arg[2]).reshape(self.N, self.block)
            if float(np.max(np.abs(g[:, :12]))) < self.accept:
                self.best_f = f
                self.best = tuple(np.frombuffer(arg[k]).copy() for k in (0, 3, 4))
        self.hit = time.perf_counter() > self.deadline
        np.frombuffer(res[0])[0] = 1.0 if self.hit else 0.0
        return 0


def derivative_options(variant: dict[str, Any], exact_hessian: bool = True) -> dict[str, Any]:
    """The nlpsol options that hand IPOPT the transcription's own sparse derivatives (the
    objective gradient, the constraint Jacobian and, for the exact Hessian, the Lagrangian's)
    instead of CasADi's automatic ones."""
    opts: dict[str, Any] = {"grad_f": variant["grad_f"], "jac_g": variant["jac_g"],
                            "calc_lam_p": False, "no_nlp_grad": True}
    if exact_hessian:
        opts["hess_lag"] = variant["hess_l"]
    return opts


class Solvers:
    """The three IPOPT instances of one NLP variant: ``cold`` (from a guess), ``first`` (the
    first call's multistart, a larger cap) and ``warm`` (primal + dual warm start), sharing
    one :class:`Watch`."""

    def __init__(self, variant: dict[str, Any], s: SolverSettings, tr: Transcription,
                 accept_defect: float) -> None:
        self.watch = Watch(tr, accept_defect)
        opts: dict[str, Any] = {
            **derivative_options(variant, s.hessian != "limited-memory"),
            "print_time": False, "record_time": True, "iteration_callback": self.watch,
            "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.max_iter": s.max_cold_iter, "ipopt.tol": s.tol,
            "ipopt.acceptable_tol": s.acceptable_tol,
            "ipopt.acceptable_iter": s.acceptable_iter,
            "ipopt.hessian_approximation": "limited-memory" if s.hessian == "limited-memory"
            else "exact",
            "ipopt.mu_strategy": s.mu_strategy,
            "ipopt.linear_solver": "mumps",
            # measured (benchmarks/solver_replay.py): ~15 % less time per iteration without
            # MUMPS's scaling, same iterations and solutions on these well-scaled variables
            "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0,
        }
        if s.perturb_dec_fact is not None:
            opts["ipopt.perturb_dec_fact"] = s.perturb_dec_fact
        nlp = variant["nlp"]
        warm = dict(opts)
        warm.update({"ipopt.warm_start_init_point": "yes",
                     "ipopt.warm_start_bound_push": 1e-6,
                     "ipopt.warm_start_slack_bound_push": 1e-6,
                     "ipopt.warm_start_mult_bound_push": 1e-6,
                     "ipopt.mu_init": s.mu_init_warm,
                     "ipopt.max_iter": s.max_iter})
        first = dict(opts)
        first["ipopt.max_iter"] = s.max_first_iter
        self.cold = ca.nlpsol("mpc_cold", "ipopt", nlp, opts)
        self.first = ca.nlpsol("mpc_first", "ipopt", nlp, first)
        self.warm = ca.nlpsol("mpc_warm", "ipopt", nlp, warm)
        self.fg = variant["fg"]


def solve(solver: Any, tr: Transcription, w0: np.ndarray, p: np.ndarray,
          lam_x: np.ndarray | None = None, lam_g: np.ndarray | None = None,
          bounds: Bounds | None = None, watch: Watch | None = None,
          deadline: float = math.inf) -> SolveResult:
    """One IPOPT solve from ``w0`` (with multipliers when given) within ``bounds`` (default:
    the transcription's; a replan's come from :func:`.recovery.start_bounds`), stopped by
    ``watch`` at ``deadline`` (``time.perf_counter``) if it is not done by then."""
    b = bounds if bounds is not None else Bounds(tr.lbw, tr.ubw, tr.lbg, tr.ubg)
    args = dict(x0=w0, p=p, lbx=b.lbw, ubx=b.ubw, lbg=b.lbg, ubg=b.ubg)
    if lam_x is not None and lam_g is not None:
        args.update(lam_x0=lam_x, lam_g0=lam_g)
    if watch is not None:
        watch.reset(deadline)
    r = solver(**args)
    st = solver.stats()
    ok = st["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    hit = watch is not None and watch.hit and not ok
    status = "Deadline_Reached" if hit else st["return_status"]
    return SolveResult(np.asarray(r["x"]).ravel(), float(r["f"]), ok,
                       np.asarray(r["lam_x"]).ravel(), np.asarray(r["lam_g"]).ravel(),
                       status, int(st["iter_count"]), st,
                       watch.best if watch is not None else None, hit)


def ipopt_split_ms(st: dict[str, Any]) -> dict[str, float]:
    """Where one IPOPT solve spent its wall time [ms]: function evaluations (objective,
    constraints, their derivatives, Hessian), the iteration watch (:class:`Watch`), the rest
    (linear algebra and IPOPT itself), and the total; and its processor time (``ipopt_cpu_ms``,
    what the solve costs on an idle machine)."""
    if "t_wall_total" not in st:
        return {}
    evals = sum(float(v) for k, v in st.items() if k.startswith("t_wall_nlp_"))
    total = float(st["t_wall_total"])
    watch = float(st.get("t_wall_callback_fun", 0.0))
    return {"ipopt_total_ms": 1e3 * total, "ipopt_eval_ms": 1e3 * evals,
            "ipopt_watch_ms": 1e3 * watch,
            "ipopt_linalg_other_ms": 1e3 * max(total - evals - watch, 0.0),
            "ipopt_cpu_ms": 1e3 * float(st.get("t_proc_total", math.nan)),
            "ipopt_iterations": float(st.get("iter_count", 0))}
