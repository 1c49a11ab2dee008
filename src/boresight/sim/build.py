"""Turn a validated :class:`~boresight.sim.scenario.Scenario` into the objects of a run.

This is the one place where the scenario's edge units (degrees) become SI radians.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from boresight.aircraft import AircraftParams, Envelope
from boresight.camera import Camera
from boresight.planning.baselines import BaselinePlanner, BaselineSettings
from boresight.sim.closed_loop import Setup, initial_state
from boresight.sim.scenario import RecordedTarget, Scenario, WaypointsTarget, recorded_track
from boresight.sim.sensing import Occlusion, Sensing
from boresight.target import (
    ConstantTurn,
    RandomAgile,
    RecordedTrack,
    Sinusoid,
    StopAndGo,
    Straight,
    TargetMotion,
)

__all__ = ["build_setup", "build_envelope", "build_camera", "build_target", "build_params"]

rad = math.radians


def build_params(sc: Scenario) -> AircraftParams:
    p = AircraftParams.aerosonde()
    if sc.aircraft.mass_kg is not None:
        p = dataclasses.replace(p, mass=sc.aircraft.mass_kg)
    return p


def build_envelope(sc: Scenario) -> Envelope:
    e = sc.aircraft.envelope
    return Envelope(
        airspeed_min=e.airspeed_min_mps, airspeed_max=e.airspeed_max_mps,
        roll_max=rad(e.roll_max_deg), pitch_max=rad(e.pitch_max_deg),
        alpha_min=rad(e.alpha_min_deg), alpha_max=rad(e.alpha_max_deg),
        beta_max=rad(e.beta_max_deg), p_max=rad(e.p_max_dps), q_max=rad(e.q_max_dps),
        r_max=rad(e.r_max_dps), altitude_min=e.altitude_min_m, altitude_max=e.altitude_max_m,
        fx_min=e.fx_min_N, fx_max=e.fx_max_N, fy_max=e.fy_max_N, fz_min=e.fz_min_N,
        fz_max=e.fz_max_N, l_max=e.l_max_Nm, m_max=e.m_max_Nm, n_max=e.n_max_Nm)


def build_camera(sc: Scenario) -> Camera:
    c = sc.camera
    return Camera(elevation=rad(c.elevation_deg), azimuth=rad(c.azimuth_deg),
                  fov=rad(c.fov_deg), max_range=c.max_range_m, width_px=c.width_px,
                  height_px=c.height_px)


def build_target(sc: Scenario, rng: np.random.Generator) -> TargetMotion:
    tg = sc.target
    if isinstance(tg, WaypointsTarget):
        pts = np.asarray(tg.points, dtype=float)
        seg = np.hypot(*np.diff(pts, axis=0).T)
        t = np.r_[0.0, np.cumsum(seg)] / tg.speed_mps
        return RecordedTrack(t, pts[:, 0], pts[:, 1])
    if isinstance(tg, RecordedTarget):
        return recorded_track(tg)
    common = dict(north0=tg.north_m, east0=tg.east_m, speed=tg.speed_mps,
                  heading=rad(tg.heading_deg))
    match tg.kind:
        case "straight":
            return Straight(**common)
        case "sinusoid":
            return Sinusoid(**common, amplitude=tg.amplitude_m, period=tg.period_s)
        case "turn":
            return ConstantTurn(**common, turn_rate=rad(tg.turn_rate_dps))
        case "agile":
            return RandomAgile(**common, duration=sc.duration_s, rng=rng,
                               max_accel=tg.max_accel_mps2,
                               max_turn_rate=rad(tg.max_turn_rate_dps),
                               speed_min=tg.speed_min_mps, speed_max=tg.speed_max_mps,
                               change_interval=(tg.change_min_s, tg.change_max_s))
        case "stop-and-go":
            return StopAndGo(**common, go_s=tg.go_s, stop_s=tg.stop_s, accel=tg.accel_mps2)
    raise AssertionError(f"unhandled target kind {tg.kind!r}")  # pragma: no cover


def build_sensing(sc: Scenario, camera: Camera, target: TargetMotion,
                  rng: np.random.Generator) -> Sensing:
    """Detector and estimator; the filter starts from a cue: the truth perturbed by one draw of
    the initial uncertainty (so the start error is consistent with the initial covariance)."""
    from boresight.estimation import (
        EKF,
        UKF,
        DetectionModel,
        MerweSigmaPoints,
        PixelMeasurementModel,
        ProcessModel,
        TruthEstimator,
    )

    e = sc.estimator
    att_sigma = rad(e.sigma_pose_att_deg)
    detection = DetectionModel(camera, sigma_px=e.sigma_px, p_miss=e.p_miss,
                               p_clutter=e.p_clutter, sigma_pos_m=e.sigma_pose_pos_m,
                               sigma_att_rad=att_sigma)
    occl = tuple(Occlusion(o.north_m, o.east_m, o.radius_m) for o in sc.occlusions)
    period = 1.0 / e.camera_rate_hz
    if e.kind == "truth":
        return Sensing(detection, TruthEstimator(), period, occl, rng)
    process = ProcessModel(q_accel=e.q_accel, q_turn=e.q_turn)
    meas = PixelMeasurementModel(camera, sigma_px=max(e.sigma_px, 1e-3),
                                 sigma_pos_m=e.sigma_pose_pos_m, sigma_att_rad=att_sigma)
    sig = np.array([e.init_sigma_pos_m, e.init_sigma_pos_m, e.init_sigma_speed_mps,
                    rad(e.init_sigma_heading_deg)])
    mean0 = target.state(0.0).x + sig * rng.standard_normal(4)
    mean0[2] = max(mean0[2], 0.0)
    cov0 = np.diag(sig**2)
    if e.kind == "ekf":
        est = EKF(process, meas, gate_probability=e.gate_probability, mean=mean0, cov=cov0)
    else:
        pts = MerweSigmaPoints(alpha=e.ukf.alpha, beta=e.ukf.beta, kappa=e.ukf.kappa)
        est = UKF(process, meas, points=pts, gate_probability=e.gate_probability, mean=mean0,
                  cov=cov0)
    return Sensing(detection, est, period, occl, rng)


def build_planner(sc: Scenario, params: AircraftParams, env: Envelope, cam: Camera,
                  on_build=None):
    """The scenario's planner; the MPC falls back on the baseline guidance."""
    b = sc.planner.baseline
    baseline = BaselinePlanner(params, env, cam, BaselineSettings(
        mode=b.mode, radius_m=b.radius_m, direction=b.direction, airspeed_mps=b.airspeed_mps,
        altitude_m=b.altitude_m), altitude_hold=sc.initial.altitude_m)
    if sc.planner.kind == "baseline":
        return baseline
    from boresight.objectives import ObjectiveWeights
    from boresight.planning.horizon import DynamicHorizon, FixedHorizon
    from boresight.planning.mpc import MPCPlanner, MPCSettings

    h = sc.planner.horizon
    policy = (FixedHorizon(h.fixed_s) if h.kind == "fixed" else
              DynamicHorizon(t_max=h.max_s, t_min=h.min_s, gain=h.gain_s_per_m,
                             period=sc.planner.replan_period_s))
    m, o = sc.planner.mpc, sc.objective
    wanted = dict(nodes=m.nodes, substeps=m.substeps, tau=m.tau, tau_rate=m.tau_rate_per_s,
                  tau_uncertainty=m.tau_uncertainty,
                  max_solve_time_s=m.max_solve_time_s,
                  max_cold_solve_time_s=m.max_solve_time_s, max_iter=m.max_iter,
                  max_cold_iter=m.max_iter, recapture=m.recapture, jit=m.jit,
                  method=o.method,
                  d0=o.d0_m, weights=ObjectiveWeights(**o.weights.model_dump()))
    known = {f.name for f in dataclasses.fields(MPCSettings)}
    settings = MPCSettings(**{k: v for k, v in wanted.items() if k in known})
    return MPCPlanner(params, env, cam, settings, horizon_policy=policy, fallback=baseline,
                      on_build=on_build)


def build_setup(sc: Scenario, on_build=None) -> Setup:
    """All run objects for ``sc``; randomness flows from one generator seeded by the scenario.

    ``on_build(message)`` is told when the MPC's solver is compiled (once per machine)."""
    rng = np.random.default_rng(sc.seed)
    params, env, cam = build_params(sc), build_envelope(sc), build_camera(sc)
    target = build_target(sc, rng)
    sensing = build_sensing(sc, cam, target, np.random.default_rng([sc.seed, 1]))
    ini = sc.initial
    x0 = initial_state(ini.north_m, ini.east_m, ini.altitude_m, ini.airspeed_mps,
                       rad(ini.heading_deg), rad(ini.roll_deg), rad(ini.pitch_deg))
    planner = build_planner(sc, params, env, cam, on_build)
    return Setup(name=sc.name, params=params, envelope=env, camera=cam, target=target,
                 planner=planner, x0=x0, duration=sc.duration_s, dt=sc.sim.dt_s,
                 replan_period=sc.planner.replan_period_s, objective_method=sc.objective.method,
                 sensing=sensing, description=sc.description)
