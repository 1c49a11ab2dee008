"""The aircraft block: mass and inertia preset, flight envelope and start state."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from boresight.aircraft import AircraftParams, Envelope, level_state
from boresight.config._base import Spec, build_dataclass, default, spec_to_si

__all__ = ["EnvelopeSpec", "AircraftSpec", "InitialState", "build_params", "build_envelope",
           "build_initial_state"]


def _d(name: str):
    return default(Envelope, name)


class EnvelopeSpec(Spec):
    """Flight envelope. Forces are non-gravitational body forces (fz < 0 is lift)."""

    airspeed_min_mps: float = Field(_d("airspeed_min_mps"), gt=0, le=200,
                                    description="Minimum airspeed.")
    airspeed_max_mps: float = Field(_d("airspeed_max_mps"), gt=0, le=300,
                                    description="Maximum airspeed.")
    roll_max_deg: float = Field(_d("roll_max_deg"), gt=0, le=80, description="Largest |roll|.")
    pitch_max_deg: float = Field(_d("pitch_max_deg"), gt=0, le=75, description="Largest "
                                 "|pitch| (Euler singularity at 90).")
    alpha_min_deg: float = Field(_d("alpha_min_deg"), ge=-30, le=0,
                                 description="Smallest angle of attack.")
    alpha_max_deg: float = Field(_d("alpha_max_deg"), ge=0, le=30,
                                 description="Largest angle of attack.")
    beta_max_deg: float = Field(_d("beta_max_deg"), gt=0, le=30,
                                description="Largest |sideslip|.")
    p_max_dps: float = Field(_d("p_max_dps"), gt=0, le=720, description="Largest |roll rate|.")
    q_max_dps: float = Field(_d("q_max_dps"), gt=0, le=720, description="Largest |pitch rate|.")
    r_max_dps: float = Field(_d("r_max_dps"), gt=0, le=720, description="Largest |yaw rate|.")
    altitude_min_m: float = Field(_d("altitude_min_m"), ge=0, le=10000,
                                  description="Lowest altitude above ground.")
    altitude_max_m: float = Field(_d("altitude_max_m"), gt=0, le=10000,
                                  description="Highest altitude.")
    fx_min_N: float = Field(_d("fx_min_N"), ge=-1e5, le=0,
                            description="Most negative axial force (drag/brake).")
    fx_max_N: float = Field(_d("fx_max_N"), ge=0, le=1e5, description="Largest axial force "
                            "(thrust).")
    fy_max_N: float = Field(_d("fy_max_N"), ge=0, le=1e5, description="Largest |side force|.")
    fz_min_N: float = Field(_d("fz_min_N"), ge=-1e5, le=0,
                            description="Most negative body-z force (max lift).")
    fz_max_N: float = Field(_d("fz_max_N"), ge=0, le=1e5,
                            description="Largest body-z force (push-over).")
    l_max_Nm: float = Field(_d("l_max_Nm"), gt=0, le=1e4, description="Largest |roll moment|.")
    m_max_Nm: float = Field(_d("m_max_Nm"), gt=0, le=1e4, description="Largest |pitch moment|.")
    n_max_Nm: float = Field(_d("n_max_Nm"), gt=0, le=1e4, description="Largest |yaw moment|.")

    @model_validator(mode="after")
    def _ordered(self) -> EnvelopeSpec:
        if self.airspeed_min_mps >= self.airspeed_max_mps:
            raise ValueError(f"airspeed_min_mps ({self.airspeed_min_mps:g}) must be below "
                             f"airspeed_max_mps ({self.airspeed_max_mps:g})")
        if self.altitude_min_m >= self.altitude_max_m:
            raise ValueError(f"altitude_min_m ({self.altitude_min_m:g}) must be below "
                             f"altitude_max_m ({self.altitude_max_m:g})")
        return self


class AircraftSpec(Spec):
    preset: Literal["aerosonde"] = Field("aerosonde", description="Mass/inertia preset.")
    mass_kg: float | None = Field(None, gt=0, le=1000, description="Override the preset mass.")
    envelope: EnvelopeSpec = EnvelopeSpec()


class InitialState(Spec):
    """Aircraft start: level, wings level, flying along ``heading_deg`` at ``airspeed_mps``.

    In a steady wind the airspeed and the attitude are relative to the air mass (the aircraft
    has been flying in that wind, no sideslip); its ground velocity is that plus the wind."""

    north_m: float = Field(-150.0, ge=-1e5, le=1e5)
    east_m: float = Field(-60.0, ge=-1e5, le=1e5)
    altitude_m: float = Field(120.0, gt=0, le=10000)
    airspeed_mps: float = Field(22.0, gt=0, le=300)
    heading_deg: float = Field(0.0, ge=-360, le=360)
    roll_deg: float = Field(0.0, ge=-80, le=80)
    pitch_deg: float = Field(0.0, ge=-75, le=75)


def build_params(spec: AircraftSpec) -> AircraftParams:
    p = AircraftParams.aerosonde()
    if spec.mass_kg is not None:
        p = dataclasses.replace(p, mass=spec.mass_kg)
    return p


def build_envelope(spec: EnvelopeSpec, own: Envelope | None = None) -> Envelope:
    """The scenario's envelope. With ``own`` (an airframe's own envelope, e.g. a JSBSim
    aircraft's), the settings the scenario leaves at their defaults (the Aerosonde's) take the
    airframe's values; the ones it changes win."""
    if own is None:
        return build_dataclass(Envelope, spec)
    given, defaults = spec_to_si(Envelope, spec), spec_to_si(Envelope, EnvelopeSpec())
    return dataclasses.replace(own, **{k: v for k, v in given.items() if v != defaults[k]})


def build_initial_state(spec: InitialState) -> np.ndarray:
    """The 12-state start (:func:`boresight.aircraft.level_state`)."""
    rad = math.radians
    return level_state(spec.north_m, spec.east_m, spec.altitude_m, spec.airspeed_mps,
                       rad(spec.heading_deg), rad(spec.roll_deg), rad(spec.pitch_deg))
