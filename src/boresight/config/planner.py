"""The planner block: the baseline guidance (also the MPC's last resort), the look-ahead
horizon (eq. 27) and the MPC's settings."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Literal

from pydantic import Field, model_validator

from boresight.aircraft import AircraftParams, Envelope
from boresight.camera import Camera
from boresight.config._base import Spec, build_dataclass, default
from boresight.config.objective import ObjectiveSpec, build_objective
from boresight.estimation.wind import WindEstimator
from boresight.planning.base import Planner
from boresight.planning.baselines import BaselinePlanner, BaselineSettings
from boresight.planning.horizon import DynamicHorizon, FixedHorizon, HorizonPolicy
from boresight.planning.mpc.settings import (
    FALLBACKS,
    GUESSES,
    TARGET_PATHS,
    MPCSettings,
    RecaptureSettings,
    RecedingSettings,
    RewardSettings,
    SolverSettings,
    TranscriptionSettings,
)

__all__ = ["BaselineSpec", "HorizonSpec", "MPCSpec", "PlannerSpec", "build_planner",
           "build_horizon", "build_mpc_settings"]


class BaselineSpec(Spec):
    """Orbit / stand-off and pursuit guidance with an attitude and airspeed autopilot."""

    mode: Literal["auto", "orbit", "pursuit"] = Field(
        default(BaselineSettings, "mode"), description="auto: orbit for a side-looking camera "
        "(|azimuth| >= 45 deg), pursuit (fly over the target and turn back) otherwise.")
    radius_m: float | None = Field(default(BaselineSettings, "radius_m"), gt=0, le=5000,
                                   description="Orbit radius; None picks the radius at which "
                                   "the camera axis meets the target.")
    direction: Literal["auto", "left", "right"] = Field(
        default(BaselineSettings, "direction"), description="Orbit direction; auto turns "
        "toward the camera side.")
    airspeed_mps: float = Field(default(BaselineSettings, "airspeed_mps"), gt=0, le=300)
    altitude_m: float | None = Field(default(BaselineSettings, "altitude_m"), gt=0, le=10000,
                                     description="None: hold the start altitude.")


class HorizonSpec(Spec):
    """Look-ahead horizon of the MPC: fixed, or the dynamic rule of eq. 27 / Fig. 4."""

    kind: Literal["fixed", "dynamic"] = Field("dynamic", description="fixed: always fixed_s; "
                                              "dynamic: eq. 27 between min_s and max_s.")
    fixed_s: float = Field(20.0, gt=0, le=120, description="Fixed horizon.")
    max_s: float = Field(20.0, gt=0, le=120, description="T_hor^max, used when the target "
                         "is not seen.")
    min_s: float = Field(12.0, gt=0, le=120, description="Lower bound of T_hor.")
    gain_s_per_m: float = Field(1.0, ge=0, le=100, description="Gain k of eq. 27.")

    @model_validator(mode="after")
    def _ordered(self) -> HorizonSpec:
        if self.min_s > self.max_s:
            raise ValueError("min_s must not exceed max_s")
        return self


class MPCSpec(Spec):
    """Receding-horizon planner over body forces and moments (paper §III, §V)."""

    nodes: int = Field(default(TranscriptionSettings, "nodes"), ge=4, le=200,
                       description="Shooting nodes N (node length = T_hor / N).")
    substeps: int = Field(default(TranscriptionSettings, "substeps"), ge=1, le=20,
                          description="RK4 sub-steps per node.")
    fine_nodes: int = Field(default(TranscriptionSettings, "fine_nodes"), ge=0, le=200,
                            description="The first nodes are half as long as the others "
                            "(the near horizon, where turn-arounds are flown, resolved finely).")
    recovery_s: float = Field(default(TranscriptionSettings, "recovery_s"), gt=0, le=60,
                              description="A replan that starts beyond an envelope limit (a "
                              "gust, an overshoot) may be that far out at first, less and less "
                              "until this many seconds into the horizon.")
    lift_cap: bool = Field(default(TranscriptionSettings, "lift_cap"), description="On an "
                           "airframe with a lift curve, cap the planned normal force at the lift "
                           "at the angle-of-attack limit (a constraint; the lift penalty alone "
                           "only pulls the planned force toward the lift).")
    tau: float = Field(default(RewardSettings, "tau"), gt=0, le=1, description="Sharpness of "
                       "the smooth visibility 0.5 (1 + tanh((cos xi - cos(mu/2)) / tau)) at "
                       "the start of the horizon.")
    tau_uncertainty: float = Field(default(RewardSettings, "tau_uncertainty"), ge=0, le=100,
                                   description="With a filter's estimate, tau also grows along "
                                   "the horizon with the estimate's predicted spread (speed "
                                   "and heading uncertainty), times this factor; 0 plans on the "
                                   "mean alone.")
    tau_slow: float = Field(default(RewardSettings, "tau_slow"), gt=0, le=1, description="The "
                            "sharpness tau for a slow target (its speed through the air -- the "
                            "ground speed less the planner's wind -- up to "
                            "slow_speeds_mps[0]); tau from slow_speeds_mps[1] on, linear "
                            "between. Set it to tau for one sharpness at every speed.")
    slow_speeds_mps: tuple[float, float] = Field(default(RewardSettings, "slow_speeds"),
                                                 description="Where tau_slow ends and tau "
                                                 "begins [m/s].")
    slow_speed_window_s: float = Field(default(RewardSettings, "speed_window_s"), gt=0,
                                       le=600, description="The target's speed that sets "
                                       "tau is its speed now or its low-pass over this "
                                       "window, whichever is larger (a pause keeps tau).")
    tau_rate_per_s: float = Field(default(RewardSettings, "tau_rate"), ge=0, le=1,
                                  description="Growth of tau along the horizon: tau(t) = tau + "
                                  "tau_rate_per_s * t.")
    max_iter: int = Field(default(SolverSettings, "max_iter"), ge=1, le=3000,
                          description="IPOPT iteration cap of one solve per replan "
                          "(repeatable, unlike a wall-time cap).")
    hessian: Literal["exact", "convexified"] = Field(
        default(SolverSettings, "hessian"), description="The Lagrangian Hessian IPOPT "
        "solves with: exact, or convexified -- each node's interior and end blocks projected "
        "onto the positive semi-definite cone (the same NLP and solutions, fewer iterations "
        "where the reward bends the wrong way). Measured better under a 120-m ceiling (the "
        "ops-* built-ins fly it), worse at the paper's 300-m one (README).")
    acceptable_iter: int = Field(default(SolverSettings, "acceptable_iter"), ge=1, le=100,
                                 description="IPOPT's acceptable_iter: a solve ends once this "
                                 "many successive iterates meet its acceptable tolerance.")
    hessian_perturbation_decrease: float | None = Field(
        default(SolverSettings, "perturb_dec_fact"), gt=0, lt=1, description="IPOPT's "
        "perturb_dec_fact: the next iteration's inertia correction first tries this fraction "
        "of the last Hessian regularisation (None: IPOPT's 1/3).")
    max_solve_time_s: float | None = Field(
        default(SolverSettings, "max_solve_time_s"), gt=0, le=10, description="Wall-clock "
        "deadline of one replan; None: deadline_fraction of the replan period. A safety net: "
        "the iteration cap ends solves long before it, so a run repeats on a loaded machine; "
        "at the deadline the best acceptable iterate (else the best candidate) is flown.")
    deadline_fraction: float = Field(default(SolverSettings, "deadline_fraction"), gt=0,
                                     le=1, description="The replan deadline as a fraction of "
                                     "the replan period (when max_solve_time_s is None).")
    recapture: bool = Field(default(RecaptureSettings, "enabled"), description="While the "
                            "target is lost, maximise the expected visibility over the sigma "
                            "points of the predicted target distribution (paper §VI) instead "
                            "of the mean's.")
    target_path: Literal[TARGET_PATHS] = Field(
        default(RecaptureSettings, "path"), description="With a manoeuvring filter's estimate "
        "(the IMM): the mean path the reward tracks -- its mean at constant velocity, widened "
        "by its speed and heading spread (as for the EKF and UKF), or its forecast's mixture "
        "mean and spread node by node. A lost target's sigma points come from the forecast "
        "either way. 'oracle': the target's true future (with estimator.kind truth; a "
        "diagnostic of what the prediction costs).")
    fallback: Literal[FALLBACKS] = Field(
        default(RecedingSettings, "fallback"), description="What flies when no candidate "
        "keeps the envelope: the baseline guidance (pursuit or orbit, bank and pitch at once) "
        "or the constant-bank, level-flight-path rollout that leaves it least (for a wing).")
    max_lift_gap_g: float | None = Field(
        default(RecedingSettings, "max_lift_gap_g"), gt=0, le=10, description="On an airframe "
        "with a lift curve, an unconverged iterate whose normal force is further than this from "
        "the lift its planned angle of attack makes is not flown; None: no check.")
    guesses: Literal[GUESSES] = Field(
        default(RecedingSettings, "guesses"), description="When a replan also scores the "
        "constant-bank autopilot rollouts (and the pursuit guess) as starts beside the shifted "
        "plan: 'stuck', when the last solve was rejected or the shifted plan has the predicted "
        "target in view at no node; 'unseen', also whenever the target is out of view or "
        "lost; always; never.")
    pursuit_guess: bool = Field(
        default(RecedingSettings, "pursuit_guess"), description="With the constant-bank "
        "rollouts a replan starts from when the target is out of view, also one that turns "
        "toward the predicted target (brings back a target left far behind, e.g. downwind).")
    retry_from_rollouts: bool = Field(
        default(RecedingSettings, "retry_from_rollouts"), description="When a replan's solve "
        "from the shifted plan and every candidate fail the acceptance check, solve once more "
        "from the best constant-bank rollout before the previous plan or the baseline "
        "guidance flies (fewer failed replans; on a loaded machine the second solve may meet "
        "the replan deadline, so the run may not repeat the idle one).")
    hold_tail_s: float | None = Field(
        default(RecedingSettings, "hold_tail_s"), ge=0, description="The shifted previous "
        "plan holds its last forces and moments over the seconds beyond its old horizon (eq. "
        "27 growing the horizon back, the last node of a fixed one) when they are at most "
        "this many (null: always); a longer tail is flown by the autopilot holding its end "
        "bank at level pitch.")
    jit: bool = Field(default(SolverSettings, "jit"), description="Compile the solver's "
                      "functions with the C compiler (once per machine, cached; several times "
                      "faster solves).")

    @model_validator(mode="after")
    def _slow_speeds(self) -> MPCSpec:
        lo, hi = self.slow_speeds_mps
        if not 0.0 <= lo < hi <= 100.0:
            raise ValueError(f"slow_speeds_mps must be two speeds 0 <= low < high <= 100 m/s, "
                             f"got {list(self.slow_speeds_mps)}")
        return self


class PlannerSpec(Spec):
    kind: Literal["baseline", "mpc"] = Field("baseline", description="baseline: guidance + "
                                             "autopilot; mpc: the receding-horizon planner.")
    replan_period_s: float = Field(1.0, gt=0, le=60, description="Planner call period T_s; a "
                                   "whole number of plant steps.")
    baseline: BaselineSpec = Field(BaselineSpec(), description="Baseline guidance (also the "
                                   "MPC's last-resort fallback).")
    mpc: MPCSpec = MPCSpec()
    horizon: HorizonSpec = HorizonSpec()
    wind: Literal["estimate", "truth", "none"] = Field(
        "estimate", description="The steady wind the planner's air-relative model flies in: "
        "the on-board estimate (ground minus air velocity, filtered), the true steady wind, "
        "or none (wind-blind).")
    wind_tau_s: float = Field(default(WindEstimator, "tau_s"), gt=0, le=600, description="Time "
                              "constant [s] of the on-board wind estimate's low-pass: longer "
                              "passes less of the turbulence to the planner's steady wind, and "
                              "follows a change of the wind later.")
    belief: Literal["estimate", "truth"] = Field(
        "estimate", description="What the planner is given of the target: the filter's "
        "estimate, or the true state while the filter still runs and is scored -- its errors "
        "then come from a flight that does not depend on it, the same for every filter.")


def build_horizon(spec: HorizonSpec, replan_period_s: float) -> HorizonPolicy:
    if spec.kind == "fixed":
        return FixedHorizon(spec.fixed_s)
    return DynamicHorizon(t_max=spec.max_s, t_min=spec.min_s, gain=spec.gain_s_per_m,
                          period=replan_period_s)


def build_mpc_settings(spec: MPCSpec, objective: ObjectiveSpec,
                       lift: tuple[float, float] | None = None) -> MPCSettings:
    """Every ``planner.mpc`` field lands on the settings of its role (one iteration cap serves
    warm and cold solves); ``lift`` is the flown airframe's lift curve."""
    rep = dataclasses.replace
    return MPCSettings(
        transcription=rep(TranscriptionSettings(), nodes=spec.nodes, substeps=spec.substeps,
                          fine_nodes=spec.fine_nodes, recovery_s=spec.recovery_s, lift=lift,
                          lift_cap=spec.lift_cap),
        objective=build_objective(objective),
        reward=rep(RewardSettings(), tau=spec.tau, tau_rate=spec.tau_rate_per_s,
                   tau_uncertainty=spec.tau_uncertainty, tau_slow=spec.tau_slow,
                   slow_speeds=tuple(spec.slow_speeds_mps),
                   speed_window_s=spec.slow_speed_window_s),
        solver=rep(SolverSettings(), max_iter=spec.max_iter, max_cold_iter=spec.max_iter,
                   max_solve_time_s=spec.max_solve_time_s,
                   deadline_fraction=spec.deadline_fraction, jit=spec.jit,
                   perturb_dec_fact=spec.hessian_perturbation_decrease,
                   hessian=spec.hessian, acceptable_iter=spec.acceptable_iter),
        recapture=rep(RecaptureSettings(), enabled=spec.recapture,
                      path=spec.target_path),
        receding=rep(RecedingSettings(), fallback=spec.fallback,
                     max_lift_gap_g=spec.max_lift_gap_g, pursuit_guess=spec.pursuit_guess,
                     guesses=spec.guesses,
                     retry_from_rollouts=spec.retry_from_rollouts,
                     hold_tail_s=spec.hold_tail_s))


def build_planner(spec: PlannerSpec, objective: ObjectiveSpec, params: AircraftParams,
                  envelope: Envelope, camera: Camera, altitude_hold_m: float,
                  on_build: Callable[[str], None] | None = None,
                  lift: tuple[float, float] | None = None) -> Planner:
    """The scenario's planner; the MPC falls back on the baseline guidance. ``lift`` is the
    lift curve of the airframe that flies (None for the paper's rigid body)."""
    baseline = BaselinePlanner(params, envelope, camera,
                               build_dataclass(BaselineSettings, spec.baseline),
                               altitude_hold=altitude_hold_m)
    if spec.kind == "baseline":
        return baseline
    from boresight.planning.mpc import MPCPlanner

    return MPCPlanner(params, envelope, camera, build_mpc_settings(spec.mpc, objective, lift),
                      horizon_policy=build_horizon(spec.horizon, spec.replan_period_s),
                      fallback=baseline, on_build=on_build,
                      replan_period=spec.replan_period_s)
