"""Settings of the MPC planner, one dataclass per role (SI units, radians).

:class:`MPCSettings` composes them; every default is written here once (the scenario's
``planner.mpc`` block reads its defaults from these classes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from boresight.estimation.models import ProcessModel
from boresight.objectives import Objective

__all__ = ["TranscriptionSettings", "RewardSettings", "SolverSettings", "RecedingSettings",
           "RecaptureSettings", "MPCSettings"]


@dataclass(frozen=True)
class TranscriptionSettings:
    """The shape of the NLP (compiled in, except the penalties, which are parameters).

    nodes, substeps, node_growth : shooting nodes ``N``, RK4 sub-steps per node and ratio of
        successive node lengths (1: uniform).
    fine_nodes, fine_split : the first ``fine_nodes`` nodes are ``1 / fine_split`` as long as
        the others (the near horizon, where a turn-around is flown, is resolved finely; the far
        horizon only plans where it will be). With the long nodes as long as the replan period
        the receding shift maps old nodes onto new ones exactly.
    margin_angle, margin_airspeed, margin_altitude : tightening of the envelope limits.
    margin_recovery_mps : a start beyond the tightened altitude limits (at the ceiling) is
        led back inside at this vertical speed.
    recovery_s : a start beyond any other tightened limit (a gust's angle of attack or
        sideslip, an overshot roll) is given its excess, shrinking to none over this time
        (:mod:`boresight.planning.mpc.recovery`).
    moment_fraction : fraction of the envelope's moment bounds the planner may use.
    w_rates, w_du, w_vw : penalties on body rates, on input changes (scaled) and on v, w, which
        keep the undamped rigid body from chattering between nodes.
    lift, w_lift : the airframe's lift curve ``(k0, k1)`` [N s^2/m^2], lift = ``(k0 + k1
        alpha) Va^2``, and the weight that holds the planned normal force to it (an airframe
        with aerodynamics flies the angle of attack its lift needs; the paper's rigid body has
        no lift curve: None).
    lift_cap : with a lift curve, cap the planned normal force at the lift at the
        angle-of-attack limit (a constraint row per sub-step, :mod:`.lift`).
    """

    nodes: int = 20
    substeps: int = 3
    node_growth: float = 1.0
    fine_nodes: int = 0
    fine_split: int = 2
    margin_angle: float = math.radians(1.5)
    margin_airspeed: float = 0.5
    margin_altitude: float = 2.0
    margin_recovery_mps: float = 2.0
    recovery_s: float = 2.0
    moment_fraction: float = 0.5
    w_rates: float = 0.05
    w_du: float = 0.02
    w_vw: float = 0.01
    lift: tuple[float, float] | None = None
    w_lift: float = 1.0
    lift_cap: bool = False


@dataclass(frozen=True)
class RewardSettings:
    """Sharpness of the smooth visibility ``0.5 (1 + tanh((cos xi - cos(mu/2)) / tau))``.

    tau, tau_cold : tanh sharpness for warm-started / cold solves at the start of the horizon.
    tau_rate : growth of tau along the horizon [1/s]: ``tau(t) = tau + tau_rate t`` -- sharp
        near (what is flown), smoother far ahead, where the constant-velocity prediction is
        least sure and long nodes make a sharp reward hard to optimise.
    tau_uncertainty : with a filter's estimate, tau also grows with the predicted spread of the
        target: ``tau_uncertainty * sin(mu/2) * sqrt((v s_psi)^2 + s_v^2) / h`` per second, so
        the plan does not ride the edge of the view where an estimation error loses the target.
    tau_slow, slow_speeds, speed_window_s : a slow target's sharpness: at a speed through the
        air (the ground speed less the planner's wind) up to ``slow_speeds[0]`` [m/s] the warm
        solves' tau is ``tau_slow``, from ``slow_speeds[1]`` on ``tau``, linear between; the
        speed is the target's now or its low-pass over ``speed_window_s``, whichever is larger,
        so a target that only pauses keeps the moving target's tau. An aircraft that cannot
        stay over a still target keeps it longest on chords along the edge of the view with
        short turns; a smooth edge makes the plan pass over it and turn back far out
        (README, "Operating conditions": a still target under the 120-m ceiling 0.693 ->
        0.866 in view over 12 starts).
    """

    tau: float = 0.02
    tau_cold: float = 0.05
    tau_rate: float = 0.001
    tau_uncertainty: float = 1.5
    tau_slow: float = 0.01
    slow_speeds: tuple[float, float] = (2.5, 5.0)
    speed_window_s: float = 20.0

    def tau_at(self, speed: float) -> float:
        """The warm solves' tau for a target predicted to move at ``speed`` [m/s]."""
        lo, hi = self.slow_speeds
        if not speed < hi:
            return self.tau
        if speed <= lo:
            return self.tau_slow
        return self.tau_slow + (self.tau - self.tau_slow) * (speed - lo) / (hi - lo)


@dataclass(frozen=True)
class SolverSettings:
    """IPOPT and code generation.

    max_iter, max_cold_iter, max_first_iter : iteration caps of warm-started solves, solves
        from a guess and each solve of the first-call multistart. They, not wall time, decide
        what is flown, so a run repeats on a loaded machine.
    deadline_fraction : a replan's wall-clock deadline, as a fraction of the replan period:
        a solve still running then is stopped and the planner flies the best iterate that
        passes its acceptance check, else its best candidate (a safety net that degrades
        gracefully: the caps are meant to end every solve long before it).
    max_solve_time_s : the deadline of a replan in seconds instead (None: from the period).
    first_deadline_s : the deadline of the first call (the planner's start-up multistart).
    first_multistart : at the first call (and after the fallback planner flew) solve from every
        guess and keep the best.
    hessian : the Lagrangian Hessian IPOPT is given: "exact", "convexified" (each node's
        blocks projected onto the positive semi-definite cone, :mod:`.assembly`) or
        "limited-memory" (IPOPT's own quasi-Newton approximation).
    tol, acceptable_tol, acceptable_iter, mu_strategy, mu_init_warm : IPOPT options.
    perturb_dec_fact : IPOPT's ``perturb_dec_fact``, the factor on the last Hessian
        regularisation that the next iteration's inertia correction tries first (None: IPOPT's
        1/3).
    jit, jit_flags : compile the node functions with gcc (cached on disk).
    """

    max_iter: int = 60
    max_cold_iter: int = 60
    max_first_iter: int = 300
    deadline_fraction: float = 0.8
    max_solve_time_s: float | None = None
    first_deadline_s: float = 10.0
    first_multistart: bool = True
    tol: float = 1e-4
    acceptable_tol: float = 5e-2
    acceptable_iter: int = 1
    hessian: str = "exact"
    mu_strategy: str = "monotone"
    mu_init_warm: float = 1e-3
    perturb_dec_fact: float | None = None
    jit: bool = True
    jit_flags: str = "-O1"


@dataclass(frozen=True)
class RecedingSettings:
    """The receding-horizon policy: candidates, what may be flown, fallbacks.

    guesses : when to roll out and score the ``bank_guesses`` beside the shifted plan:
        "always"; "stuck" (the last solve was rejected, or the shifted plan has the predicted
        target in view at no node); "unseen" (also whenever the target is out of view or
        lost); "never". The first call always starts from them.
    bank_guesses : constant-bank autopilot rollouts scored as candidates [rad].
    switch_margin : a guess replaces the shifted plan only if it scores better by this much.
    rollout_step_s : the rollouts update the autopilot control at least this often [s]. The
        control is held between updates, so its fastest loop (body rates, ``k_rate`` = 8/s)
        is stable only for steps under 2 / k_rate = 0.25 s: at 0.35 s a 35-degree rollout on
        1-s nodes oscillates out of the envelope (angle of attack and sideslip 5-6 degrees
        past their limits); 0.2 s damps it.
    accept_excess_deg, accept_excess_mps, accept_excess_m : largest envelope excess on the
        sub-step grid (angles and rates / airspeed / altitude) of a plan that is flown.
    accept_defect : largest scaled shooting defect of an unconverged iterate that is flown.
    min_shift_horizon_s, max_open_loop_s : the shifted previous plan is a fallback (after an
        exception) only while it has this much horizon left and is at most this old.
    fallback : what flies when no candidate keeps the envelope: "baseline" (the planner's
        fallback guidance: pursuit or orbit, which commands bank and pitch at once) or
        "rollout" (the constant-bank, level-flight-path rollout that leaves it least).
    pursuit_guess, pursuit_gain : with the rollouts, also a rollout that banks toward the
        predicted target (``pursuit_gain`` rad of bank per rad of ground-track error, within
        the largest bank guess).
    max_lift_gap_g : an unconverged iterate whose normal force is further than this [g] from
        the lift its planned angle of attack makes is not flown (an airframe's planner; None:
        no check).
    retry_from_rollouts : when a replan's solve started from the shifted plan and neither it
        nor any candidate passes, solve once more from the best constant-bank rollout (scored
        then if it was not), before the previous plan or the fallback flies. Off by default:
        the second solve shares the replan's deadline, so on a loaded machine it may be
        stopped by it and the run no longer repeats the idle one.
    hold_tail_s : the shifted previous plan holds its last forces and moments open loop over
        the seconds beyond the old horizon (eq. 27 growing the horizon back, the last node of
        a fixed one) when they are at most this many [s] (None: always); a longer tail is
        flown by the attitude autopilot holding the plan's end bank (within the largest bank
        guess) at level pitch and the current airspeed.
    """

    guesses: str = "stuck"
    bank_guesses: tuple[float, ...] = (0.0, math.radians(35.0), -math.radians(35.0))
    switch_margin: float = 0.5
    rollout_step_s: float = 0.2
    accept_excess_deg: float = 0.5
    accept_excess_mps: float = 0.3
    accept_excess_m: float = 1.0
    accept_defect: float = 0.02
    min_shift_horizon_s: float = 2.0
    max_open_loop_s: float = 3.0
    fallback: str = "baseline"
    max_lift_gap_g: float | None = None
    pursuit_guess: bool = False
    pursuit_gain: float = 1.5
    retry_from_rollouts: bool = False
    hold_tail_s: float | None = None

    def __post_init__(self) -> None:
        if self.guesses not in GUESSES:
            raise ValueError(f"guesses must be one of {GUESSES}, got {self.guesses!r}")
        if self.fallback not in FALLBACKS:
            raise ValueError(f"fallback must be one of {FALLBACKS}, got {self.fallback!r}")


#: what flies when no candidate keeps the envelope
FALLBACKS = ("baseline", "rollout")

#: when a replan scores the autopilot rollouts beside the shifted plan
GUESSES = ("always", "stuck", "unseen", "never")

#: the mean paths a manoeuvring filter's estimate can be planned against (and the oracle: the
#: target's true future, a diagnostic of what the prediction costs)
TARGET_PATHS = ("constant-velocity", "forecast", "oracle")


@dataclass(frozen=True)
class RecaptureSettings:
    """Sigma-point recapture while the target is lost (paper §VI).

    enabled : use the expected visibility over the predicted sigma points while lost.
    after_s, min_trace_m2 : lost when no measurement was taken in for more than ``after_s``
        and the position covariance trace ``P_nn + P_ee`` exceeds ``min_trace_m2`` (a planned
        blind turn-around of a few seconds leaves the prediction sharp: nothing to recapture)
        ...
    trace_m2 : ... or the trace exceeds this.
    weight, tau : weight and tanh sharpness of the expected visibility.
    horizon_s : the expected visibility replaces the mean's reward on the nodes that end
        within this time; beyond, the mean is tracked.
    process : target process model of the sigma-point forecast when the estimate carries no
        forecast of its filter's own.
    path : the mean path the reward tracks when the estimate's filter forecasts manoeuvres
        (the IMM): ``"constant-velocity"`` -- its mean predicted by the paper's model, the
        reward widened by its speed and heading spread, as for the EKF and UKF -- or
        ``"forecast"`` -- the forecast's mixture mean and spread node by node. Either way the
        sigma points of a lost target come from the forecast. ``"oracle"``: the target's true
        future, node by node (a diagnostic of what the prediction costs; the planner must be
        given the target's motion, :attr:`MPCPlanner.oracle`).
    """

    enabled: bool = True
    after_s: float = 2.0
    min_trace_m2: float = 50.0
    trace_m2: float = 400.0
    weight: float = 1.0
    tau: float = 0.1
    horizon_s: float = math.inf
    process: ProcessModel = field(default_factory=ProcessModel)
    path: str = "constant-velocity"

    def __post_init__(self) -> None:
        if self.path not in TARGET_PATHS:
            raise ValueError(f"path must be one of {', '.join(TARGET_PATHS)}, got {self.path!r}")


@dataclass(frozen=True)
class MPCSettings:
    """All settings of :class:`~boresight.planning.mpc.MPCPlanner`, by role."""

    transcription: TranscriptionSettings = field(default_factory=TranscriptionSettings)
    objective: Objective = field(default_factory=Objective)
    reward: RewardSettings = field(default_factory=RewardSettings)
    solver: SolverSettings = field(default_factory=SolverSettings)
    receding: RecedingSettings = field(default_factory=RecedingSettings)
    recapture: RecaptureSettings = field(default_factory=RecaptureSettings)
