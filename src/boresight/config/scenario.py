"""The scenario: every block's settings composed into one validated run definition, and the
loading of built-in names, YAML files and ``--set`` overrides.

A YAML file, a built-in name and ``--set key.path=value`` overrides all end as one validated
:class:`Scenario`; every failure becomes a :class:`ScenarioError` with one line naming the field.
Units are in the field names (degrees only here, at the edge; the builders convert to SI).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError, model_validator

from boresight.config._base import OutputName, ScenarioError, Spec, output_name
from boresight.config.aircraft import AircraftSpec, InitialState
from boresight.config.camera import CameraSpec
from boresight.config.estimator import EstimatorSpec
from boresight.config.loader import (
    apply_overrides,
    fields_at,
    format_validation_error,
    parse_override,
    read_settings_source,
)
from boresight.config.objective import ObjectiveSpec
from boresight.config.planner import PlannerSpec
from boresight.config.plant import PlantSpec, check_envelope, check_jsbsim
from boresight.config.sensor import OcclusionSpec, SensorSpec
from boresight.config.target import (
    RecordedTarget,
    StraightTarget,
    TargetSpec,
    needs_extra,
    resolve_track,
)
from boresight.config.wind import WindSpec

__all__ = ["Scenario", "ScenarioError", "SimSpec", "load_scenario", "builtin_names",
           "builtin_summaries", "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = "paper-sine"

#: settings that moved to another block: old path -> new path
MOVED = {f"estimator.{k}": f"sensor.{v}" for k, v in [
    ("camera_rate_hz", "frame_rate_hz"), ("sigma_px", "sigma_px"), ("p_miss", "p_miss"),
    ("p_clutter", "p_clutter"), ("sigma_pose_pos_m", "sigma_pose_pos_m"),
    ("sigma_pose_att_deg", "sigma_pose_att_deg")]}


class SimSpec(Spec):
    dt_s: float = Field(0.02, gt=0, le=0.5, description="Plant integration step.")


def _whole_steps(period: float, dt: float) -> bool:
    k = round(period / dt)
    return k >= 1 and abs(k * dt - period) <= 1e-9 * max(1.0, period)


class Scenario(Spec):
    """A complete, validated run definition."""

    name: OutputName
    description: str = ""
    duration_s: float = Field(100.0, gt=0, le=36000, description="A whole number of plant "
                              "steps.")
    seed: int = Field(0, ge=0, le=2**32 - 1)
    sim: SimSpec = SimSpec()
    aircraft: AircraftSpec = AircraftSpec()
    plant: PlantSpec = PlantSpec()
    wind: WindSpec = WindSpec()
    initial: InitialState = InitialState()
    camera: CameraSpec = CameraSpec()
    target: TargetSpec = Field(default_factory=lambda: StraightTarget(kind="straight"))
    planner: PlannerSpec = PlannerSpec()
    objective: ObjectiveSpec = ObjectiveSpec()
    sensor: SensorSpec = SensorSpec()
    estimator: EstimatorSpec = EstimatorSpec()
    occlusions: list[OcclusionSpec] = Field(default_factory=list, max_length=100)

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        dt = self.sim.dt_s
        if self.planner.replan_period_s < dt:
            raise ValueError("planner.replan_period_s must be at least sim.dt_s")
        for what, period in (("duration_s", self.duration_s),
                             ("planner.replan_period_s", self.planner.replan_period_s),
                             ("sensor.frame_rate_hz", 1.0 / self.sensor.frame_rate_hz)):
            if not _whole_steps(period, dt):
                got = (f"{self.sensor.frame_rate_hz:g} Hz is a frame period of {period:g} s"
                       if what.endswith("_hz") else f"{period:g} s")
                raise ValueError(f"{what}: {got}, not a whole number of plant steps of "
                                 f"sim.dt_s = {dt:g} s")
        why = check_jsbsim(self.plant, self.aircraft.mass_kg)
        if why is not None:
            raise ValueError(why)
        if (self.planner.kind == "mpc" and self.planner.mpc.target_path == "oracle"
                and self.estimator.kind != "truth"):
            raise ValueError("planner.mpc.target_path: oracle plans on the target's true "
                             "future (a diagnostic of the prediction): it needs "
                             "estimator.kind: truth")
        if self.planner.mpc.lift_cap and self.plant.kind == "rigid-body":
            raise ValueError("planner.mpc.lift_cap caps the planned normal force at a wing's "
                             "lift: it needs plant.kind aerosonde or jsbsim (the rigid body "
                             "has no lift curve)")
        if self.plant.kind == "jsbsim":   # its own envelope is known when it is built
            return self
        env = self.aircraft.envelope
        if not env.altitude_min_m <= self.initial.altitude_m <= env.altitude_max_m:
            raise ValueError(f"initial.altitude_m ({self.initial.altitude_m:g}) must lie within "
                             f"the envelope's altitude limits, {env.altitude_min_m:g}-"
                             f"{env.altitude_max_m:g} m (aircraft.envelope)")
        if not env.airspeed_min_mps <= self.initial.airspeed_mps <= env.airspeed_max_mps:
            raise ValueError(f"initial.airspeed_mps ({self.initial.airspeed_mps:g}) must lie "
                             f"within the envelope's airspeed limits, {env.airspeed_min_mps:g}-"
                             f"{env.airspeed_max_mps:g} m/s (aircraft.envelope)")
        mass = self.aircraft.mass_kg or 13.5
        why = check_envelope(self.plant, mass, env.airspeed_min_mps,
                             math.radians(env.alpha_max_deg))
        if why is not None:
            raise ValueError(why)
        return self

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)

    @property
    def unlimited_range(self) -> bool:
        return not math.isfinite(self.camera.max_range_m)


# --- loading ---------------------------------------------------------------------------------
def builtin_names() -> list[str]:
    """Names of the scenarios shipped with boresight."""
    root = resources.files("boresight") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def _builtin_text(name: str) -> str:
    return (resources.files("boresight") / "scenarios" / f"{name}.yaml").read_text()


def _read_raw(source: str) -> tuple[dict[str, Any], str, Path | None]:
    return read_settings_source(source, "scenario", builtin_names(), _builtin_text,
                                ScenarioError)


def _check_moved(data: dict[str, Any], label: str) -> None:
    for old, new in MOVED.items():
        section, key = old.split(".")
        if isinstance(data.get(section), dict) and key in data[section]:
            raise ScenarioError(f"scenario {label!r}: {old}: this setting moved to {new}")


def _validate(data: dict[str, Any], label: str) -> Scenario:
    _check_moved(data, label)
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(f"scenario {label!r}: "
                            f"{format_validation_error(exc, Scenario)}") from None


def _check_kind_change(data: dict[str, Any], overrides: list[str], label: str) -> None:
    """``--set target.kind=K`` on a base whose target is of another kind: where the base's
    other target settings are not settings of kind K, say to give the whole section."""
    base = data.get("target")
    if not isinstance(base, dict):
        return
    parsed = [(text, *parse_override(text)) for text in overrides]
    given = {tuple(parts[:2]) for _, parts, _ in parsed}    # target settings the user gives
    for text, parts, value in parsed:
        if parts == ["target", "kind"] and isinstance(value, str) \
                and value != base.get("kind", "straight"):
            allowed = fields_at(Scenario, ("target", value)) or []
            rest = [k for k in base if k not in allowed and ("target", k) not in given]
            if allowed and rest:
                raise ScenarioError(
                    f"scenario {label!r}: --set {text!r}: the target's other settings "
                    f"({', '.join(rest)}) are those of kind {base.get('kind', 'straight')!r}; "
                    f"give the whole section instead, e.g. --set 'target={{kind: {value}, "
                    "...}'")


def load_scenario(source: str | None = None, overrides: list[str] | None = None) -> Scenario:
    """Read a scenario from a YAML path or built-in name (None: the default), apply ``--set``
    overrides and validate. Relative recorded-track paths are made absolute here and the track
    is checked to load and to last the run."""
    data, label, base = _read_raw(source or DEFAULT_SCENARIO)
    _check_kind_change(data, list(overrides or []), label)
    data = apply_overrides(data, list(overrides or []))
    if "name" not in data and base is not None:
        data["name"] = stem = Path(label).stem
        try:
            output_name(stem)
        except ValueError:
            raise ScenarioError(f"scenario {label!r}: the file has no name: and its file name "
                                f"{stem!r} cannot name the run (a letter or digit first, then "
                                "letters, digits, '_', '.', '-'): give name: in the file") from None
    data.setdefault("name", label)
    sc = _validate(data, label)
    if isinstance(sc.target, RecordedTarget):
        sc = sc.model_copy(update={"target": resolve_track(sc.target, base, label,
                                                           sc.duration_s)})
    return sc


def builtin_summaries() -> list[tuple[str, str, str | None]]:
    """``(name, description, extra needed or None)`` of every built-in, without loading any
    track (a listing never needs an optional extra)."""
    out = []
    for name in builtin_names():
        data, label, _ = _read_raw(name)
        data.setdefault("name", name)
        sc = _validate(data, label)
        out.append((name, sc.description, needs_extra(sc.target)))
    return out
