"""The plant block: what flies -- the paper's rigid body driven by the plan's forces, the
Aerosonde with aerodynamics, or an aircraft of the JSBSim engine -- and, for an airframe with
surfaces, the inner loop designed on its own linear response."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import Field

from boresight.aircraft import AircraftParams, Envelope, ground_relative
from boresight.config._base import ScenarioError, Spec
from boresight.config.aircraft import (
    AircraftSpec,
    InitialState,
    build_envelope,
    build_initial_state,
    build_params,
)
from boresight.planning.inner_loop import (
    AirframeResponse,
    InnerLoop,
    InnerLoopGains,
    design_gains,
    linearize,
)

__all__ = ["PlantSpec", "BuiltPlant", "build_plant", "aerosonde_min_airspeed", "check_envelope",
           "check_jsbsim"]

#: the bandwidth of the Aerosonde's speed loop [rad/s] (see :func:`build_plant`)
AEROSONDE_SPEED_BANDWIDTH = 3.0


class PlantSpec(Spec):
    kind: Literal["rigid-body", "aerosonde", "jsbsim"] = Field(
        "rigid-body", description="rigid-body: the paper's, driven by the plan's body forces "
        "and moments; aerosonde: the Aerosonde with aerodynamics and surfaces (Beard & "
        "McLain); jsbsim: an aircraft of the JSBSim engine (the 'jsbsim' extra).")
    jsbsim_aircraft: str = Field("J3Cub", pattern=r"^[A-Za-z0-9_\-]+$",
                                 description="JSBSim aircraft (kind: jsbsim).")
    design_airspeed_mps: float | None = Field(None, gt=0, le=300, description="Airspeed of "
                                              "the trim the inner loop is designed at (None: "
                                              "the middle of the envelope's speed range).")


@functools.lru_cache(maxsize=8)
def aerosonde_min_airspeed(mass: float, alpha_max: float) -> float:
    """The slowest straight-and-level flight of the Aerosonde at the angle-of-attack limit
    [m/s] (the trim angle of attack rises as the speed falls)."""
    from boresight.plant.aerosonde import AerodynamicPlant, trim_level

    plant = AerodynamicPlant(dataclasses.replace(AircraftParams.aerosonde(), mass=mass))
    lo, hi = 8.0, 60.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if trim_level(plant, mid).alpha > alpha_max else (lo, mid)
    return hi


@dataclass(frozen=True)
class BuiltPlant:
    """What flies, the inner loop that flies it (None: the plan's forces directly), the mass,
    inertia and envelope the planner is given, and the start state."""

    plant: Any
    inner_loop: InnerLoop | None
    params: AircraftParams
    envelope: Envelope
    x0: np.ndarray


def build_plant(spec: PlantSpec, aircraft: AircraftSpec, initial: InitialState,
                wind_ned: np.ndarray | None = None) -> BuiltPlant:
    """The plant of ``spec``. The rigid body and the Aerosonde fly the ``aircraft`` block's
    mass, inertia and envelope; a JSBSim aircraft its own (:func:`_build_jsbsim`).

    The start is flown in the air mass of the steady wind ``wind_ned`` [m/s NED] (None: still
    air): ``initial.airspeed_mps`` and the attitude are relative to the air, as an aircraft that
    has been flying in that wind holds them, and the ground velocity is that plus the wind --
    not a still-air start struck by the whole wind at once."""
    if spec.kind == "jsbsim":
        return _build_jsbsim(spec, aircraft, initial, wind_ned)
    params, envelope = build_params(aircraft), build_envelope(aircraft.envelope)
    x0 = build_initial_state(initial)
    if wind_ned is not None:
        x0 = ground_relative(x0, wind_ned)
    if spec.kind == "rigid-body":
        from boresight.plant.rigid_body import RigidBodyPlant

        return BuiltPlant(RigidBodyPlant(params), None, params, envelope, x0)
    from boresight.plant.aerosonde import AerodynamicPlant, trim_level

    plant = AerodynamicPlant(params)
    trims = [trim_level(plant, v) for v in
             np.linspace(envelope.airspeed_min, envelope.airspeed_max, 12)]
    t0 = trim_level(plant, _design_airspeed(spec, envelope))
    zero = np.zeros(3)
    response = linearize(lambda x, d: plant.derivative(x, d, zero), t0.state(), t0.delta,
                         [(t.airspeed, t.elevator, t.throttle) for t in trims],
                         plant.actuators.max_deflection)
    # the Aerosonde's engine has thrust to spare (full throttle accelerates it at ~40 m/s^2,
    # B&M's propeller), so its speed loop is closed at 3 rad/s instead of the design's 1: a
    # plan's pull-up at the slowest speed it flies then stays above the envelope's slowest
    # (at 1 rad/s the airspeed dipped up to 1 m/s below it; README, "Turn-back planning")
    gains = design_gains(response, speed_bandwidth=AEROSONDE_SPEED_BANDWIDTH)
    return BuiltPlant(plant, _inner_loop(response, params, envelope, plant.lift_curve(), gains),
                      params, envelope, x0)


def _design_airspeed(spec: PlantSpec, envelope: Envelope) -> float:
    return spec.design_airspeed_mps or 0.5 * (envelope.airspeed_min + envelope.airspeed_max)


def _inner_loop(response: AirframeResponse, params: AircraftParams, envelope: Envelope,
                lift: tuple[float, float], gains: InnerLoopGains | None = None,
                airspeed_min: float = 0.0) -> InnerLoop:
    """The inner loop of an airframe whose lift is ``(k0 + k1 alpha) Va^2`` [N]."""
    k0, k1 = lift
    weight = params.mass * params.gravity
    return InnerLoop(response, gravity=params.gravity, gains=gains,
                     roll_rate_max=0.5 * envelope.p_max, roll_max=0.92 * envelope.roll_max,
                     p_max=0.92 * envelope.p_max,
                     pitch_max=0.92 * envelope.pitch_max, alpha_max=envelope.alpha_max,
                     alpha_min=envelope.alpha_min, airspeed_min=airspeed_min,
                     load_factor_per_va2=(k0 + k1 * envelope.alpha_max) / weight,
                     load_factor_min_per_va2=(k0 + k1 * envelope.alpha_min) / weight)


def _build_jsbsim(spec: PlantSpec, aircraft: AircraftSpec, initial: InitialState,
                  wind_ned: np.ndarray | None = None) -> BuiltPlant:
    """A JSBSim aircraft: its mass and inertia from its files, its envelope from its flight
    model (the scenario's changed envelope settings win), trims over that envelope at the start
    altitude, the lift curve fitted to them and the inner loop designed on its response
    identified through JSBSim (central differences of its forces; the throttle's steady
    effect from climbing and descending trims, the engine having settled)."""
    from boresight.plant import jsbsim_airframe as af
    from boresight.plant.jsbsim import JSBSimPlant

    if af.jsbsim_root() is None:
        raise ScenarioError("plant.kind: jsbsim needs the jsbsim package: pip install "
                            "'boresight[jsbsim]'")
    why = check_jsbsim(spec, aircraft.mass_kg)
    if why is not None:
        raise ScenarioError(why)
    name, alt = spec.jsbsim_aircraft, initial.altitude_m
    plant = JSBSimPlant(name)
    try:
        own = af.derive_envelope(plant, alt)
    except ValueError as exc:
        raise ScenarioError(f"plant.jsbsim_aircraft: {exc}") from None
    envelope = build_envelope(aircraft.envelope, own)
    why = _outside(envelope, initial, name)
    if why is not None:
        raise ScenarioError(why)
    try:
        trims = [af.trimmed(plant, v, alt) for v in
                 np.linspace(envelope.airspeed_min, envelope.airspeed_max, 8)]
        t0 = af.trimmed(plant, _design_airspeed(spec, envelope), alt)
        a_v2 = af.steady_thrust_per_throttle(plant, t0, alt)
    except ValueError as exc:
        raise ScenarioError(f"aircraft.envelope: {exc}") from None
    plant.lift = af.fit_lift(trims)
    response = linearize(plant.derivative, t0.state, t0.delta,
                         [(t.airspeed, t.elevator, t.throttle) for t in trims],
                         plant.actuators.max_deflection, h=1e-4)
    response = dataclasses.replace(response, a_V2=a_v2)
    # a weak weathercock (the Cub's C_n_beta is a quarter of the Aerosonde's) needs a stiffer
    # sideslip loop, full rudder at twice the sideslip limit; a strong roll-yaw coupling (the
    # overbanking of a slow turn) a stiffer roll loop, full aileron at 15 deg of roll error
    gains = design_gains(response, beta_error_max=2.0 * envelope.beta_max,
                         roll_error_max=math.radians(15.0))
    # a weak engine loses speed in a pull-up faster than the throttle restores it: speed
    # protection at the envelope's slowest speed (the next plan must start inside it)
    x0 = plant.start(build_initial_state(initial), wind_ned)
    loop = _inner_loop(response, plant.params, envelope, plant.lift_curve(), gains,
                       envelope.airspeed_min)
    return BuiltPlant(plant, loop, plant.params, envelope, x0)


def _outside(envelope: Envelope, initial: InitialState, name: str) -> str | None:
    """Why the start lies outside the aircraft's envelope (None: it does not)."""
    e = envelope
    if not e.airspeed_min < e.airspeed_max or not e.altitude_min < e.altitude_max:
        return (f"aircraft.envelope: the {name}'s envelope with the scenario's settings is "
                f"empty (airspeed {e.airspeed_min:.1f}-{e.airspeed_max:.1f} m/s, altitude "
                f"{e.altitude_min:g}-{e.altitude_max:g} m)")
    if not e.airspeed_min <= initial.airspeed_mps <= e.airspeed_max:
        return (f"initial.airspeed_mps: {initial.airspeed_mps:g} is outside the {name}'s "
                f"airspeeds {e.airspeed_min:.1f}-{e.airspeed_max:.1f} m/s")
    if not e.altitude_min <= initial.altitude_m <= e.altitude_max:
        return (f"initial.altitude_m: {initial.altitude_m:g} is outside the {name}'s "
                f"altitudes {e.altitude_min:g}-{e.altitude_max:g} m")
    return None


def check_jsbsim(spec: PlantSpec, mass_kg: float | None) -> str | None:
    """Why a JSBSim plant cannot be built (None: it can, or it is not one); the aircraft is
    looked up only when JSBSim is installed (the build says when it is not)."""
    if spec.kind != "jsbsim":
        return None
    if mass_kg is not None:
        return ("aircraft.mass_kg: a JSBSim aircraft flies its own mass (from its files); "
                "drop the override")
    from boresight.plant.jsbsim_airframe import aircraft_file, aircraft_names, jsbsim_root

    root = jsbsim_root()
    if root is not None and aircraft_file(spec.jsbsim_aircraft, root) is None:
        return (f"plant.jsbsim_aircraft: JSBSim has no aircraft {spec.jsbsim_aircraft!r} "
                f"(it ships with {', '.join(aircraft_names(root))})")
    return None


def check_envelope(spec: PlantSpec, mass: float, env_min_airspeed: float,
                   alpha_max_rad: float) -> str | None:
    """Why the envelope cannot be flown by the plant (None: it can)."""
    if spec.kind != "aerosonde":
        return None
    v = aerosonde_min_airspeed(mass, alpha_max_rad)
    if env_min_airspeed < v:
        return (f"aircraft.envelope.airspeed_min_mps: the aerosonde plant cannot fly level "
                f"below {math.ceil(v * 10) / 10:g} m/s within alpha_max (got "
                f"{env_min_airspeed:g}); raise airspeed_min_mps or alpha_max_deg")
    return None
