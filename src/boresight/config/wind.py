"""The wind block: a steady wind, Dryden turbulence (MIL-F-8785C) and discrete 1 - cos gusts,
blowing on every plant."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from boresight.config._base import Spec

__all__ = ["GustSpec", "WindSpec", "build_wind"]


class GustSpec(Spec):
    """A discrete gust of the 1 - cos shape (MIL-F-8785C 3.7)."""

    start_s: float = Field(..., ge=0, le=36000)
    duration_s: float = Field(..., gt=0, le=600)
    amplitude_ned_mps: tuple[float, float, float] = Field(..., description="Peak gust "
                                                          "velocity north, east, down.")
    shape: Literal["pulse", "ramp"] = Field("pulse", description="pulse: up and back down; "
                                            "ramp: up and stays.")


class WindSpec(Spec):
    speed_mps: float = Field(0.0, ge=0, le=40, description="Steady wind speed.")
    from_deg: float = Field(0.0, ge=-360, le=360, description="Direction the steady wind "
                            "blows from (meteorological: 0 from the north, 90 from the east).")
    turbulence: Literal["none", "light", "moderate", "severe"] = Field(
        "none", description="Dryden turbulence (MIL-F-8785C low altitude): W20 = 0, 15, 30, "
        "45 kt.")
    gusts: list[GustSpec] = Field(default_factory=list, max_length=100)

    @property
    def calm(self) -> bool:
        return self.speed_mps == 0.0 and self.turbulence == "none" and not self.gusts

    def steady_ned(self) -> np.ndarray | None:
        """The steady wind in NED [m/s], the air mass a run starts in (None: no steady
        wind)."""
        if self.speed_mps == 0.0:
            return None
        from boresight.plant.wind import steady_wind_ned

        return steady_wind_ned(self.speed_mps, self.from_deg)


def build_wind(spec: WindSpec, nominal_airspeed_mps: float, dt_s: float,
               rng: np.random.Generator):
    """The wind of a run (None in calm air, so a calm run is the paper's)."""
    if spec.calm:
        return None
    from boresight.plant.wind import Gust, Wind, WindSettings

    gusts = tuple(Gust(g.start_s, g.duration_s, g.amplitude_ned_mps, g.shape)
                  for g in spec.gusts)
    settings = WindSettings(spec.speed_mps, spec.from_deg, spec.turbulence, gusts,
                            nominal_airspeed_mps)
    return Wind(settings, rng, dt_s)
