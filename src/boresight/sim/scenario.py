"""Scenario schema: the single source of truth for every setting of a run.

A scenario is YAML validated by the pydantic v2 models below. Units are in the field names
(degrees only here, at the edge; everything is converted to SI radians when building the run).
A YAML file, a built-in name and ``--set key.path=value`` overrides all end as one validated
:class:`Scenario`; every failure becomes a :class:`ScenarioError` with one line naming the field.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

__all__ = [
    "Scenario", "ScenarioError", "load_scenario", "builtin_names", "apply_overrides",
    "parse_override",
]

DEFAULT_SCENARIO = "paper-sine"


class ScenarioError(ValueError):
    """A scenario could not be read or is invalid; the message is one line naming the field."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


# --- aircraft --------------------------------------------------------------------------------
class EnvelopeSpec(_Model):
    """Flight envelope. Forces are non-gravitational body forces (fz < 0 is lift)."""

    airspeed_min_mps: float = Field(15.0, gt=0, le=200, description="Minimum airspeed.")
    airspeed_max_mps: float = Field(32.0, gt=0, le=300, description="Maximum airspeed.")
    roll_max_deg: float = Field(45.0, gt=0, le=80, description="Largest |roll|.")
    pitch_max_deg: float = Field(30.0, gt=0, le=75, description="Largest |pitch| (Euler "
                                 "singularity at 90).")
    alpha_min_deg: float = Field(-5.0, ge=-30, le=0, description="Smallest angle of attack.")
    alpha_max_deg: float = Field(12.0, ge=0, le=30, description="Largest angle of attack.")
    beta_max_deg: float = Field(5.0, gt=0, le=30, description="Largest |sideslip|.")
    p_max_dps: float = Field(120.0, gt=0, le=720, description="Largest |roll rate|.")
    q_max_dps: float = Field(60.0, gt=0, le=720, description="Largest |pitch rate|.")
    r_max_dps: float = Field(60.0, gt=0, le=720, description="Largest |yaw rate|.")
    altitude_min_m: float = Field(40.0, ge=0, description="Lowest altitude above ground.")
    altitude_max_m: float = Field(300.0, gt=0, le=10000, description="Highest altitude.")
    fx_min_N: float = Field(-40.0, le=0, description="Most negative axial force (drag/brake).")
    fx_max_N: float = Field(60.0, ge=0, description="Largest axial force (thrust).")
    fy_max_N: float = Field(25.0, ge=0, description="Largest |side force|.")
    fz_min_N: float = Field(-400.0, le=0, description="Most negative body-z force (max lift).")
    fz_max_N: float = Field(60.0, ge=0, description="Largest body-z force (push-over).")
    l_max_Nm: float = Field(6.0, gt=0, description="Largest |roll moment|.")
    m_max_Nm: float = Field(6.0, gt=0, description="Largest |pitch moment|.")
    n_max_Nm: float = Field(4.0, gt=0, description="Largest |yaw moment|.")

    @model_validator(mode="after")
    def _ordered(self) -> EnvelopeSpec:
        if self.airspeed_min_mps >= self.airspeed_max_mps:
            raise ValueError("airspeed_min_mps must be below airspeed_max_mps")
        if self.altitude_min_m >= self.altitude_max_m:
            raise ValueError("altitude_min_m must be below altitude_max_m")
        return self


class AircraftSpec(_Model):
    preset: Literal["aerosonde"] = Field("aerosonde", description="Mass/inertia preset.")
    mass_kg: float | None = Field(None, gt=0, le=1000, description="Override the preset mass.")
    envelope: EnvelopeSpec = EnvelopeSpec()


class InitialState(_Model):
    """Aircraft start: level, wings level, flying along ``heading_deg`` at ``airspeed_mps``."""

    north_m: float = Field(-150.0, ge=-1e5, le=1e5)
    east_m: float = Field(-60.0, ge=-1e5, le=1e5)
    altitude_m: float = Field(120.0, gt=0, le=10000)
    airspeed_mps: float = Field(22.0, gt=0, le=300)
    heading_deg: float = Field(0.0, ge=-360, le=360)
    roll_deg: float = Field(0.0, ge=-80, le=80)
    pitch_deg: float = Field(0.0, ge=-75, le=75)


# --- camera ----------------------------------------------------------------------------------
class CameraSpec(_Model):
    """Fixed camera mount and sensor. elevation 90 looks straight down, 30 forward-down,
    150 backward-down; azimuth 90 turns the camera to the right wing."""

    elevation_deg: float = Field(90.0, ge=0, le=180)
    azimuth_deg: float = Field(0.0, ge=-180, le=180)
    fov_deg: float = Field(60.0, gt=0, lt=180, description="Full cone angle mu of eq. 11.")
    max_range_m: float = Field(600.0, gt=0, description="Largest slant range of detection.")
    width_px: int = Field(1280, ge=16, le=20000)
    height_px: int = Field(960, ge=16, le=20000)


# --- targets ---------------------------------------------------------------------------------
class _TargetBase(_Model):
    north_m: float = Field(0.0, ge=-1e5, le=1e5, description="Start north.")
    east_m: float = Field(0.0, ge=-1e5, le=1e5, description="Start east.")
    speed_mps: float = Field(5.0, ge=0, le=60, description="(Along-track) speed.")
    heading_deg: float = Field(0.0, ge=-360, le=360, description="From north toward east.")


class StraightTarget(_TargetBase):
    kind: Literal["straight"]


class SinusoidTarget(_TargetBase):
    kind: Literal["sinusoid"]
    amplitude_m: float = Field(50.0, ge=0, le=5000, description="Cross-track amplitude.")
    period_s: float = Field(40.0, gt=0, le=1e5, description="Period of the weave.")


class TurnTarget(_TargetBase):
    kind: Literal["turn"]
    turn_rate_dps: float = Field(3.0, ge=-90, le=90, description="Constant heading rate.")


class AgileTarget(_TargetBase):
    kind: Literal["agile"]
    max_accel_mps2: float = Field(1.0, ge=0, le=20)
    max_turn_rate_dps: float = Field(15.0, ge=0, le=180)
    speed_min_mps: float = Field(0.0, ge=0, le=60)
    speed_max_mps: float = Field(15.0, gt=0, le=60)
    change_min_s: float = Field(2.0, gt=0, le=1000, description="Shortest input hold time.")
    change_max_s: float = Field(8.0, gt=0, le=1000, description="Longest input hold time.")

    @model_validator(mode="after")
    def _ordered(self) -> AgileTarget:
        if self.speed_min_mps > self.speed_max_mps:
            raise ValueError("speed_min_mps must not exceed speed_max_mps")
        if self.change_min_s > self.change_max_s:
            raise ValueError("change_min_s must not exceed change_max_s")
        return self


class StopAndGoTarget(_TargetBase):
    kind: Literal["stop-and-go"]
    go_s: float = Field(15.0, gt=0, le=1e4)
    stop_s: float = Field(8.0, ge=0, le=1e4)
    accel_mps2: float = Field(1.5, gt=0, le=20)


class RecordedTarget(_Model):
    kind: Literal["recorded"]
    path: str = Field(..., min_length=1, description="CSV with columns t, north, east[, down] "
                      "(format csv) or AIS reports (format ais); relative paths are resolved "
                      "against the scenario file; 'builtin:sample_track' is a car track "
                      "shipped with boresight, 'builtin:ais-nyharbor' real New York Harbor "
                      "ship traffic (needs the 'ais' extra).")
    format: Literal["csv", "ais"] = Field("csv", description="csv: t, north, east[, down]; "
                                          "ais: BaseDateTime, LAT, LON, MMSI, ... reports.")
    mmsi: int | None = Field(None, ge=0, description="AIS vessel; None: the one that travels "
                             "farthest.")
    start_s: float = Field(0.0, ge=0, description="Skip this much of the recorded track.")


class WaypointsTarget(_Model):
    """A polyline driven at constant speed (linear interpolation between the points)."""

    kind: Literal["waypoints"]
    points: list[tuple[float, float]] = Field(..., min_length=2, description="[north_m, "
                                              "east_m] pairs, in driving order.")
    speed_mps: float = Field(5.0, gt=0, le=60)

    @model_validator(mode="after")
    def _distinct(self) -> WaypointsTarget:
        for i, (a, b) in enumerate(zip(self.points, self.points[1:], strict=False)):
            if a == b:
                raise ValueError(f"points {i} and {i + 1} coincide")
        return self


TargetSpec = Annotated[
    StraightTarget | SinusoidTarget | TurnTarget | AgileTarget | StopAndGoTarget | RecordedTarget
    | WaypointsTarget,
    Field(discriminator="kind"),
]


class OcclusionSpec(_Model):
    """Ground cover: a target inside this disc cannot be detected, although in view."""

    north_m: float = Field(..., ge=-1e5, le=1e5)
    east_m: float = Field(..., ge=-1e5, le=1e5)
    radius_m: float = Field(..., gt=0, le=1e4)


class UKFSpec(_Model):
    alpha: float = Field(1.0, gt=0, le=10, description="Sigma-point spread.")
    beta: float = Field(2.0, ge=0, le=10, description="Prior knowledge of the distribution "
                        "(2 is optimal for Gaussians).")
    kappa: float = Field(0.0, ge=-3, le=10, description="Secondary scaling.")


class EstimatorSpec(_Model):
    """Target estimation from the camera (paper §VI)."""

    kind: Literal["truth", "ekf", "ukf"] = Field(
        "ukf", description="truth: the planner sees the true target state.")
    camera_rate_hz: float = Field(10.0, gt=0, le=100, description="Frames per second.")
    sigma_px: float = Field(2.0, ge=0, le=100, description="Pixel noise (1 sigma, per axis).")
    p_miss: float = Field(0.0, ge=0, le=1, description="Probability of no detection in view.")
    p_clutter: float = Field(0.0, ge=0, le=1, description="Probability that a report is a "
                             "random pixel (outlier).")
    sigma_pose_pos_m: float = Field(0.0, ge=0, le=100, description="Own-position noise.")
    sigma_pose_att_deg: float = Field(0.0, ge=0, le=20, description="Own-attitude noise.")
    q_accel: float = Field(0.5, gt=0, le=100, description="Process-noise intensity of the "
                           "target acceleration u1 [m^2/s^3].")
    q_turn: float = Field(0.01, gt=0, le=10, description="Process-noise intensity of the "
                          "target turn rate u2 [rad^2/s^3].")
    gate_probability: float | None = Field(0.997, gt=0.5, lt=1, description="NIS gate; "
                                           "null disables gating.")
    init_sigma_pos_m: float = Field(15.0, gt=0, le=1e4, description="Initial position "
                                    "uncertainty (the cue the filter starts from).")
    init_sigma_speed_mps: float = Field(2.0, gt=0, le=100)
    init_sigma_heading_deg: float = Field(20.0, gt=0, le=180)
    ukf: UKFSpec = UKFSpec()


# --- planner ---------------------------------------------------------------------------------
class BaselineSpec(_Model):
    """Orbit / stand-off and pursuit guidance with an attitude and airspeed autopilot."""

    mode: Literal["auto", "orbit", "pursuit"] = Field(
        "auto", description="auto: orbit for a side-looking camera (|azimuth| >= 45 deg), "
        "pursuit (fly over the target and turn back) otherwise.")
    radius_m: float | None = Field(None, gt=0, le=5000, description="Orbit radius; None picks "
                                   "the radius at which the camera axis meets the target.")
    direction: Literal["auto", "left", "right"] = Field("auto", description="Orbit direction; "
                                                        "auto turns toward the camera side.")
    airspeed_mps: float = Field(20.0, gt=0, le=300)
    altitude_m: float | None = Field(None, gt=0, le=10000, description="None: hold the start "
                                     "altitude.")


class HorizonSpec(_Model):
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


class MPCSpec(_Model):
    """Receding-horizon planner over body forces and moments (paper §III, §V)."""

    nodes: int = Field(20, ge=4, le=200, description="Shooting nodes N (node length = "
                       "T_hor / N).")
    substeps: int = Field(3, ge=1, le=20, description="RK4 sub-steps per node; the envelope "
                          "is constrained at each.")
    tau: float = Field(0.02, gt=0, le=1, description="Sharpness of the smooth visibility "
                       "0.5 (1 + tanh((cos xi - cos(mu/2)) / tau)) at the start of the "
                       "horizon.")
    tau_uncertainty: float = Field(1.5, ge=0, le=100, description="With a filter's estimate, "
                                   "tau also grows along the horizon with the estimate's "
                                   "predicted spread (speed and heading uncertainty), times "
                                   "this factor; 0 plans on the mean alone.")
    tau_rate_per_s: float = Field(0.001, ge=0, le=1, description="Growth of tau along the "
                                  "horizon: tau(t) = tau + tau_rate_per_s * t.")
    max_iter: int = Field(60, ge=1, le=3000, description="IPOPT iteration cap of one solve "
                          "per replan (repeatable, unlike a wall-time cap).")
    max_solve_time_s: float = Field(0.5, gt=0, le=10, description="Wall-time safety cap of "
                                    "one solve (the iteration cap binds first on an idle "
                                    "machine).")
    recapture: bool = Field(True, description="While the target is lost, maximise the "
                            "expected visibility over the sigma points of the predicted "
                            "target distribution (paper §VI) instead of the mean's.")
    jit: bool = Field(True, description="Compile the solver's functions with the C compiler "
                      "(once per machine, cached; several times faster solves).")


class PlannerSpec(_Model):
    kind: Literal["baseline", "mpc"] = Field("baseline", description="baseline: guidance + "
                                             "autopilot; mpc: the receding-horizon planner.")
    replan_period_s: float = Field(1.0, gt=0, le=60, description="Planner call period T_s.")
    baseline: BaselineSpec = Field(BaselineSpec(), description="Baseline guidance (also the "
                                   "MPC's last-resort fallback).")
    mpc: MPCSpec = MPCSpec()
    horizon: HorizonSpec = HorizonSpec()


class WeightsSpec(_Model):
    """Weights of the planner's smooth reward (per second of horizon unless terminal)."""

    visibility: float = Field(1.0, ge=0, le=1000, description="Smooth 'target in view' "
                              "(eq. 6 with Phi = 1), gated by the detection range.")
    centring: float = Field(0.1, ge=0, le=1000, description="The method term: Method 1 "
                            "(eq. 20) or Method 2 (d0^2 / (Phi2 + d0^2), eq. 26).")
    cos_xi: float = Field(0.05, ge=0, le=1000, description="Shaping: cos xi everywhere, so "
                          "the reward has a gradient when the target is out of view.")
    range: float = Field(1.0, ge=0, le=1000, description="Penalty on slant range beyond 0.8 "
                         "of the detection range.")
    terminal_cos_xi: float = Field(0.5, ge=0, le=1000, description="cos xi at the horizon "
                                   "end (terminal).")
    offset: float = Field(0.1, ge=0, le=1000, description="Penalty on the squared "
                          "horizontal distance from the target to the level aim point of the "
                          "camera, in footprint radii, per second.")
    terminal_offset: float = Field(1.0, ge=0, le=1000, description="The same at the horizon "
                                   "end (terminal): end where the target can stay in view.")
    terminal_range: float = Field(1.0, ge=0, le=1000, description="Range penalty at the "
                                  "horizon end (terminal).")


class ObjectiveSpec(_Model):
    method: Literal[1, 2] = Field(2, description="1: angle off the optical axis (eq. 20); "
                                  "2: ground-point distance (eq. 26).")
    d0_m: float = Field(100.0, gt=0, le=1000, description="Method-2 distance scale of the "
                        "planner's reward.")
    weights: WeightsSpec = WeightsSpec()


class SimSpec(_Model):
    dt_s: float = Field(0.02, gt=0, le=0.5, description="Plant integration step.")


class Scenario(_Model):
    """A complete, validated run definition."""

    name: str = Field(..., min_length=1, max_length=80, pattern=r"^[A-Za-z0-9_.\-]+$")
    description: str = ""
    duration_s: float = Field(100.0, gt=0, le=36000)
    seed: int = Field(0, ge=0, le=2**32 - 1)
    sim: SimSpec = SimSpec()
    aircraft: AircraftSpec = AircraftSpec()
    initial: InitialState = InitialState()
    camera: CameraSpec = CameraSpec()
    target: TargetSpec = Field(default_factory=lambda: StraightTarget(kind="straight"))
    planner: PlannerSpec = PlannerSpec()
    objective: ObjectiveSpec = ObjectiveSpec()
    estimator: EstimatorSpec = EstimatorSpec()
    occlusions: list[OcclusionSpec] = Field(default_factory=list, max_length=100)

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        if self.planner.replan_period_s < self.sim.dt_s:
            raise ValueError("planner.replan_period_s must be at least sim.dt_s")
        env = self.aircraft.envelope
        if not env.altitude_min_m <= self.initial.altitude_m <= env.altitude_max_m:
            raise ValueError("initial.altitude_m must lie within the envelope's altitude limits")
        if not env.airspeed_min_mps <= self.initial.airspeed_mps <= env.airspeed_max_mps:
            raise ValueError("initial.airspeed_mps must lie within the envelope's airspeed "
                             "limits")
        return self

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)


# --- loading ---------------------------------------------------------------------------------
def builtin_names() -> list[str]:
    """Names of the scenarios shipped with boresight."""
    root = resources.files("boresight") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def _builtin_text(name: str) -> str:
    return (resources.files("boresight") / "scenarios" / f"{name}.yaml").read_text()


def parse_override(text: str) -> tuple[list[str], Any]:
    """``'a.b.c=value'`` -> (['a', 'b', 'c'], value), the value parsed as YAML."""
    if "=" not in text:
        raise ScenarioError(f"--set {text!r}: expected key.path=value")
    key, _, raw = text.partition("=")
    parts = [p.strip() for p in key.strip().split(".")]
    if not all(parts):
        raise ScenarioError(f"--set {text!r}: empty key in the path")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"--set {text!r}: value is not valid YAML ({exc.problem})") from None
    return parts, value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``key.path=value`` overrides to raw scenario data (before validation)."""
    for text in overrides:
        parts, value = parse_override(text)
        node = data
        for i, p in enumerate(parts[:-1]):
            child = node.get(p)
            if child is None:
                child = node[p] = {}
            if not isinstance(child, dict):
                raise ScenarioError(f"--set {text!r}: {'.'.join(parts[:i + 1])} is not a "
                                    f"section (it holds {child!r})")
            node = child
        node[parts[-1]] = value
    return data


def _loc(err: dict[str, Any]) -> str:
    # drop union discriminator tags (e.g. 'straight') from the location
    parts = [str(p) for p in err["loc"]]
    if len(parts) >= 2 and parts[0] == "target" and parts[1] in {
            "straight", "sinusoid", "turn", "agile", "stop-and-go", "recorded", "waypoints"}:
        parts.pop(1)
    return ".".join(parts) or "(scenario)"


def format_validation_error(exc: ValidationError) -> str:
    """All problems of a pydantic error on one line: ``field: what is wrong (got X)``."""
    items = []
    for err in exc.errors():
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown setting"
        elif err["type"] == "union_tag_invalid":
            tag = err["ctx"].get("tag", err["input"])
            msg = f"unknown kind {tag!r}; allowed: " + err["ctx"]["expected_tags"]
        got = err.get("input")
        show = err["type"] not in {"missing", "union_tag_invalid", "model_type",
                                   "union_tag_not_found"} and not isinstance(got, dict)
        items.append(f"{_loc(err)}: {msg}" + (f" (got {got!r})" if show else ""))
    return "; ".join(items)


def read_settings_source(source: str, what: str, builtins: list[str],
                         builtin_text: Callable[[str], str],
                         error: type[ValueError]) -> tuple[dict[str, Any], str, Path | None]:
    """Raw settings mapping of a built-in name or a YAML file, with one-line errors.

    Returns ``(data, label, folder)``; ``folder`` (None for built-ins) anchors relative paths.
    Shared by scenarios and studies.
    """
    path = Path(source)
    if source in builtins and not path.is_file():
        text, label, base = builtin_text(source), source, None
    else:
        if not path.is_file():
            raise error(f"{what} {source!r}: no such file and no built-in of that "
                        f"name (built-ins: {', '.join(builtins)})")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise error(f"{what} {source!r}: cannot read ({exc})") from None
        label, base = str(path), path.resolve().parent
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise error(f"{what} {label!r}: not valid YAML{where}: "
                    f"{getattr(exc, 'problem', exc)}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise error(f"{what} {label!r}: expected a mapping of settings at the top level, "
                    f"got {type(data).__name__}")
    return data, label, base


def _read_raw(source: str) -> tuple[dict[str, Any], str, Path | None]:
    return read_settings_source(source, "scenario", builtin_names(), _builtin_text,
                                ScenarioError)


def load_scenario(source: str | None = None, overrides: list[str] | None = None) -> Scenario:
    """Read a scenario from a YAML path or built-in name (None: the default), apply ``--set``
    overrides and validate. Relative recorded-track paths are made absolute here."""
    data, label, base = _read_raw(source or DEFAULT_SCENARIO)
    data = apply_overrides(data, list(overrides or []))
    data.setdefault("name", Path(label).stem if base else label)
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(f"scenario {label!r}: {format_validation_error(exc)}") from None
    if isinstance(sc.target, RecordedTarget):
        sc = _resolve_track(sc, base, label)
    return sc


def builtin_track_path(name: str) -> Path:
    ref = resources.files("boresight") / "target" / "data" / f"{name}.csv"
    return Path(str(ref))


def recorded_track(spec: RecordedTarget):
    """Load a recorded target (a :class:`~boresight.target.RecordedTrack` starting at t = 0)."""
    from boresight.target import RecordedTrack
    from boresight.target.ais import ais_track, builtin_ais_path

    raw = spec.path
    if spec.format == "ais":
        path = builtin_ais_path(raw.removeprefix("builtin:")) if raw.startswith("builtin:") \
            else Path(raw)
        return ais_track(path, spec.mmsi, spec.start_s)
    path = builtin_track_path(raw.removeprefix("builtin:")) if raw.startswith("builtin:") \
        else Path(raw)
    track = RecordedTrack.from_csv(path)
    return track.trimmed(spec.start_s) if spec.start_s > 0 or track.t0 != 0.0 else track


def _resolve_track(sc: Scenario, base: Path | None, label: str) -> Scenario:
    from boresight.target import TrackFileError

    spec = sc.target
    if not spec.path.startswith("builtin:"):
        path = Path(spec.path)
        if not path.is_absolute() and base is not None:
            path = base / path
        spec = spec.model_copy(update={"path": str(path.resolve())})
    try:
        track = recorded_track(spec)
    except (TrackFileError, ValueError) as exc:
        raise ScenarioError(f"scenario {label!r}: target.path: {exc}") from None
    if track.duration < sc.duration_s:
        raise ScenarioError(f"scenario {label!r}: target.path: the track lasts "
                            f"{track.duration:.1f} s, shorter than duration_s = {sc.duration_s}")
    return sc.model_copy(update={"target": spec})
