"""Study files: a sweep or Monte Carlo over scenarios, as validated YAML.

A study names a ``base`` scenario (built-in name or YAML path), a ``grid`` of dotted scenario
paths with the values to try, named ``variants`` (sets of overrides), the ``seeds`` and, for
Monte Carlo, ``random_initial`` ranges sampled per seed. Every failure is a :class:`StudyError`
with one line naming the field, like :class:`~boresight.config.ScenarioError`.

Example (the built-in ``placement`` study, paper §IV / Fig. 3)::

    name: placement
    base: sine
    grid:
      camera.elevation_deg: [30, 60, 90, 120, 150]   # or {start: 30, stop: 150, step: 30}
    seeds: 1                                          # or a list: [0, 4, 7]
    overrides: ["objective.method=1"]
    figures: [placement]
"""

from __future__ import annotations

import math
import types
import typing
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from boresight.config import Scenario, ScenarioError, builtin_names
from boresight.config._base import OutputName
from boresight.config.loader import format_validation_error, parse_override

__all__ = ["Study", "StudyError", "Uniform", "load_study", "builtin_study_names",
           "scenario_has_path", "check_paths", "FigureKind"]

FigureKind = Literal["placement", "horizons", "distributions"]
_MAX_CASES = 100_000


class StudyError(ValueError):
    """A study could not be read or is invalid; the message is one line naming the field."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Uniform(_Model):
    """A value drawn uniformly from ``[low, high]`` for each seed."""

    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        if not (math.isfinite(self.low) and math.isfinite(self.high)) or self.low > self.high:
            raise ValueError("need finite low <= high")
        return self


def _range_values(spec: dict[str, Any]) -> list[float | int]:
    """``{start, stop, step}`` -> values from start to stop **inclusive** in steps of step."""
    unknown = set(spec) - {"start", "stop", "step"}
    if unknown:
        raise ValueError(f"unknown range key(s) {sorted(unknown)}; a range is {{start, stop, "
                         f"step}}")
    missing = {"start", "stop", "step"} - set(spec)
    if missing:
        raise ValueError(f"range needs {sorted(missing)}")
    start, stop, step = spec["start"], spec["stop"], spec["step"]
    if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
               for v in (start, stop, step)):
        raise ValueError("range start, stop and step must be finite numbers")
    if step == 0 or (stop - start) * step < 0:
        raise ValueError("range step must be non-zero and point from start to stop")
    count = int(math.floor((stop - start) / step + 1e-9)) + 1
    if count > _MAX_CASES:
        raise ValueError(f"range has {count} values (at most {_MAX_CASES})")
    integral = all(isinstance(v, int) for v in (start, step))
    return [start + i * step if integral else round(start + i * step, 12)
            for i in range(count)]


def _axis_values(values: Any) -> Any:
    """A grid axis: a non-empty list, or ``{start, stop, step}`` expanded (stop inclusive)."""
    if isinstance(values, dict):
        values = _range_values(values)
    elif not isinstance(values, list):
        raise ValueError("expected a list of values or {start, stop, step}")
    if not values:
        raise ValueError("needs at least one value")
    return values


GridAxis = Annotated[list[Any], BeforeValidator(_axis_values)]


class Study(_Model):
    """A validated study definition (see the module docstring)."""

    name: OutputName
    description: str = ""
    base: str = Field(..., min_length=1, description="Scenario built-in name or YAML path; a "
                      "relative path is taken from the study file's folder.")
    grid: dict[str, GridAxis] = Field(default_factory=dict, description="Dotted scenario "
                                       "path -> values (or {start, stop, step}, inclusive).")
    variants: dict[str, list[str]] = Field(default_factory=dict, description="Label -> fixed "
                                           "overrides; crossed with the grid.")
    seeds: list[int] = Field(default_factory=lambda: [0], description="N (seeds 0..N-1) or a "
                             "list of seeds.")
    random_initial: dict[str, Uniform] = Field(default_factory=dict, description="Dotted "
                                               "path -> {low, high}, drawn per seed.")
    overrides: list[str] = Field(default_factory=list, description="Fixed overrides of every "
                                 "case, key.path=value.")
    figures: list[FigureKind] = Field(default_factory=list)
    trajectory_dt_s: float = Field(0.2, gt=0, le=10, description="Sample period of the stored "
                                   "trajectories.")

    @field_validator("seeds", mode="before")
    @classmethod
    def _seed_count(cls, v: Any) -> Any:
        if isinstance(v, int) and not isinstance(v, bool):
            if not 1 <= v <= _MAX_CASES:
                raise ValueError(f"a seed count must be 1..{_MAX_CASES}")
            return list(range(v))
        if isinstance(v, list):
            if not v:
                raise ValueError("needs at least one seed")
            if any(not isinstance(s, int) or isinstance(s, bool) or not 0 <= s <= 2**32 - 1
                   for s in v):
                raise ValueError("must be integers in 0..2**32-1")
            if len(set(v)) != len(v):
                raise ValueError("must not repeat")
        return v

    @field_validator("figures")
    @classmethod
    def _unique_figures(cls, v: list[str]) -> list[str]:
        return list(dict.fromkeys(v))

    def n_cases(self) -> int:
        return (math.prod(len(v) for v in self.grid.values()) * max(1, len(self.variants))
                * len(self.seeds))

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)


# --- schema paths ----------------------------------------------------------------------------
def _models_in(annotation: Any) -> list[type[BaseModel]]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType, typing.Annotated):
        return [m for a in typing.get_args(annotation) for m in _models_in(a)]
    return []


def scenario_has_path(path: str) -> bool:
    """Whether ``a.b.c`` names a setting of :class:`Scenario` (any target kind counts)."""
    models: list[type[BaseModel]] = [Scenario]
    parts = path.split(".")
    for i, part in enumerate(parts):
        fields = [m.model_fields[part] for m in models if part in m.model_fields]
        if not fields:
            return False
        if i == len(parts) - 1:
            return True
        models = [m for f in fields for m in _models_in(f.annotation)]
    return False


def _contains(outer: str, inner: str) -> bool:
    """Whether setting ``outer`` holds ``inner`` (dotted components: ``camera`` holds
    ``camera.fov_deg`` but not ``camera_x``)."""
    return inner.startswith(outer + ".")


def check_paths(study: Study, extra: list[str] | None = None) -> None:
    """Structure errors are study errors, not cases: unknown paths, the seed, one path set by
    two groups, and a section set by one group while another sets a setting inside it.

    A group is one grid axis, one random_initial path, the variants (one group: two variants
    never apply to the same case) or the fixed overrides with ``extra`` (``--set``, appended to
    them). Within a group the overrides apply in order, so ``camera={...}`` followed by
    ``camera.fov_deg=40`` in one list is fine. Across groups the order (overrides, variants,
    grid, seed, random draws) is not visible in the study file, and a section value replaces
    the whole section, so a grid over ``camera`` would silently drop an override of
    ``camera.fov_deg``. Such pairs are refused in either order rather than resolved by a rule:
    set the whole section in one place, or only its fields.
    """
    owner: dict[str, str] = {}
    claims: list[tuple[str, str, str]] = []  # (path, where, group), first claim of each

    def claim(path: str, where: str, group: str) -> None:
        if path == "seed":
            raise StudyError(f"{where}: the scenario seed is set by 'seeds', not here")
        if not scenario_has_path(path):
            raise StudyError(f"{where}: {path!r} is not a scenario setting")
        if path in owner and owner[path] != group:
            raise StudyError(f"{where}: {path!r} is also set by {owner[path]}")
        for other, other_where, other_group in claims:
            if other_group == group:
                continue
            if _contains(path, other) or _contains(other, path):
                (outer, outer_where), (inner, inner_where) = sorted(
                    [(path, where), (other, other_where)], key=lambda c: len(c[0]))
                raise StudyError(f"{outer_where}: {outer!r} contains {inner!r} set by "
                                 f"{inner_where}; set the whole section in one place or only "
                                 f"its fields")
        if path not in owner:
            owner[path] = group
            claims.append((path, where, group))

    def override_path(text: str, where: str) -> str:
        try:
            parts, _ = parse_override(text)
        except ScenarioError as exc:
            raise StudyError(f"{where}: {str(exc).removeprefix('--set ')}") from None
        return ".".join(parts)

    for key in study.grid:
        claim(key, f"grid.{key}", f"grid.{key}")
    for key in study.random_initial:
        claim(key, f"random_initial.{key}", f"random_initial.{key}")
    for label, ovs in study.variants.items():
        for i, text in enumerate(ovs):
            where = f"variants.{label}[{i}]"
            claim(override_path(text, where), where, "variants")
    for i, text in enumerate([*study.overrides, *(extra or [])]):
        where = f"overrides[{i}]" if i < len(study.overrides) else f"--set {text!r}"
        claim(override_path(text, where), where, "overrides")
    if study.n_cases() > _MAX_CASES:
        raise StudyError(f"the study has {study.n_cases()} cases (at most {_MAX_CASES})")


# --- loading ---------------------------------------------------------------------------------
def builtin_study_names() -> list[str]:
    """Names of the studies shipped with boresight."""
    root = resources.files("boresight.studies") / "builtin"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def _read(source: str) -> tuple[dict[str, Any], str, Path | None]:
    from boresight.config.loader import read_settings_source

    def text(name: str) -> str:
        return (resources.files("boresight.studies") / "builtin" / f"{name}.yaml").read_text()

    return read_settings_source(source, "study", builtin_study_names(), text, StudyError)


def load_study(source: str, overrides: list[str] | None = None,
               seeds: int | list[int] | None = None) -> Study:
    """Read and validate a study (YAML path or built-in name).

    ``overrides`` are extra fixed scenario overrides appended to the study's (CLI ``--set``);
    ``seeds`` replaces the study's seeds (CLI ``--seeds``). A relative ``base`` path is made
    absolute against the study file's folder. Raises :class:`StudyError`.
    """
    data, label, folder = _read(source)
    data.setdefault("name", Path(label).stem if folder else label)
    if seeds is not None:
        data["seeds"] = seeds
    try:
        study = Study.model_validate(data)
    except ValidationError as exc:
        raise StudyError(f"study {label!r}: {format_validation_error(exc, Study)}") from None
    base = study.base
    if base not in builtin_names():
        path = Path(base)
        if not path.is_absolute() and folder is not None:
            path = folder / path
        if not path.is_file():
            raise StudyError(f"study {label!r}: base: {base!r} is neither a built-in scenario "
                             f"({', '.join(builtin_names())}) nor a file")
        study = study.model_copy(update={"base": str(path.resolve())})
    try:
        check_paths(study, list(overrides or []))
    except StudyError as exc:
        raise StudyError(f"study {label!r}: {exc}") from None
    if overrides:
        study = study.model_copy(update={"overrides": [*study.overrides, *overrides]})
    return study
