"""What every settings block shares: the strict pydantic base model, the one-line error type
and the mapping between a spec's edge units and the SI dataclass it builds.

A spec field is named after the field of the dataclass it sets, with its unit as a suffix
(``roll_max_deg`` sets ``Envelope.roll_max`` in radians, ``airspeed_min_mps`` sets
``airspeed_min``); :func:`build_dataclass` converts by that suffix and refuses a field that
lands nowhere, and :func:`default` reads a spec default from the dataclass, so each default is
written once, beside the code that uses it.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

__all__ = ["Spec", "ScenarioError", "OutputName", "output_name", "default", "build_dataclass",
           "spec_to_si"]


class ScenarioError(ValueError):
    """A scenario could not be read or is invalid; the message is one line naming the field."""


def output_name(name: str) -> str:
    # the name becomes a folder (runs/<name>, sweeps/<name>): '.', '..' or '.x' would be the
    # parent folder itself, its parent or a hidden folder
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.\-]*", name):
        raise ValueError("must start with a letter or digit and hold only letters, digits, "
                         "'_', '.' and '-' (it names the output folder)")
    return name


#: A scenario or study name: it names the output folder, so it must start with a letter or
#: digit (refusing '.', '..' and hidden names) and hold only letters, digits, '_', '.', '-'.
OutputName = Annotated[str, Field(min_length=1, max_length=80), AfterValidator(output_name)]


class Spec(BaseModel):
    """Strict settings: unknown keys, NaN and infinities are refused (a field that means
    something by infinity says so itself)."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True,
                              allow_inf_nan=False)


#: unit suffix -> conversion from the spec's unit to SI (None: already SI)
_SUFFIXES: tuple[tuple[str, Any], ...] = (
    ("_mps2", None), ("_Nm", None), ("_mps", None), ("_dps", math.radians),
    ("_deg", math.radians), ("_m2", None), ("_hz", None), ("_m", None), ("_N", None),
    ("_s", None),
)


def _target_name(cls: type, spec_name: str) -> tuple[str, Any]:
    names = {f.name for f in dataclasses.fields(cls)}
    if spec_name in names:
        return spec_name, None
    for suffix, conv in _SUFFIXES:
        if spec_name.endswith(suffix) and spec_name[:-len(suffix)] in names:
            return spec_name[:-len(suffix)], conv
    raise KeyError(f"{cls.__name__} has no field for the setting {spec_name!r}")


def default(cls: type, spec_name: str) -> Any:
    """The default of the ``cls`` field that ``spec_name`` sets, in the spec's unit."""
    name, conv = _target_name(cls, spec_name)
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    value = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    if conv is math.radians and value is not None:
        return round(math.degrees(value), 9)
    return value


def spec_to_si(cls: type, spec: BaseModel, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """The spec's fields as ``cls`` keyword arguments in SI units (every field must land)."""
    out = {}
    for spec_name in type(spec).model_fields:
        if spec_name in skip:
            continue
        name, conv = _target_name(cls, spec_name)
        value = getattr(spec, spec_name)
        out[name] = conv(value) if conv is not None and value is not None else value
    return out


def build_dataclass(cls: type, spec: BaseModel, skip: tuple[str, ...] = (), **fixed: Any) -> Any:
    """``cls(**spec_to_si(...), **fixed)``: a settings dataclass from its spec."""
    return cls(**spec_to_si(cls, spec, skip), **fixed)
