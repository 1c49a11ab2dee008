"""Compose a validated :class:`~boresight.config.Scenario` into the objects of a run.

Composition only: each block's builder (in :mod:`boresight.config`) takes its own spec.
Randomness flows from the scenario's seed: the target's random manoeuvres from one generator,
the filter's starting cue and the detector's noise from another, the navigation bias of the
reported pose from a third.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from boresight.config.camera import build_camera
from boresight.config.estimator import build_tracker
from boresight.config.planner import build_planner
from boresight.config.plant import build_plant
from boresight.config.scenario import Scenario
from boresight.config.sensor import build_sensor
from boresight.config.target import build_target
from boresight.config.wind import build_wind
from boresight.estimation.wind import WindEstimator
from boresight.sim.closed_loop import Setup

__all__ = ["build_setup"]


def build_setup(sc: Scenario, on_build: Callable[[str], None] | None = None) -> Setup:
    """All run objects for ``sc``. ``on_build(message)`` is told when the MPC's solver is
    compiled (once per machine) or could not be."""
    flown = build_plant(sc.plant, sc.aircraft, sc.initial, sc.wind.steady_ned())
    params, env, cam = flown.params, flown.envelope, build_camera(sc.camera)
    plant, inner_loop = flown.plant, flown.inner_loop
    target = build_target(sc.target, sc.duration_s, np.random.default_rng(sc.seed))
    sensing_rng = np.random.default_rng([sc.seed, 1])
    tracker = build_tracker(sc.estimator, sc.sensor, cam, target.state(0.0), sensing_rng)
    lift = plant.lift_curve() if hasattr(plant, "lift_curve") else None
    planner = build_planner(sc.planner, sc.objective, params, env, cam, sc.initial.altitude_m,
                            on_build, lift)
    if sc.planner.kind == "mpc" and sc.planner.mpc.target_path == "oracle":
        planner.oracle = target.state    # the true future: a diagnostic of the prediction
    wind_rng = np.random.default_rng([sc.seed, 2])
    wind = build_wind(sc.wind, sc.initial.airspeed_mps, sc.sim.dt_s, wind_rng)
    return Setup(name=sc.name, params=params, envelope=env, camera=cam, target=target,
                 planner=planner, x0=flown.x0, duration=sc.duration_s,
                 dt=sc.sim.dt_s, replan_period=sc.planner.replan_period_s,
                 objective_method=sc.objective.method,
                 sensor=build_sensor(sc.sensor, sc.occlusions, cam, sc.seed), tracker=tracker,
                 sensor_rng=sensing_rng, description=sc.description, plant=plant,
                 inner_loop=inner_loop, wind=wind,
                 wind_estimator=(WindEstimator(tau_s=sc.planner.wind_tau_s)
                                 if wind is not None else None),
                 planner_wind=sc.planner.wind, planner_belief=sc.planner.belief,
                 wind_rng=wind_rng,
                 wind_info=sc.wind.model_dump(mode="json") if wind is not None else {})
