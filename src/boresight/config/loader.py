"""Reading settings: a built-in name or a YAML file, ``--set key.path=value`` overrides, and
pydantic errors turned into one line naming the field. Shared by scenarios and studies."""

from __future__ import annotations

import difflib
from collections.abc import Callable
from pathlib import Path
from typing import Any, get_args

import yaml
from pydantic import BaseModel, ValidationError

from boresight.config._base import ScenarioError

__all__ = ["parse_override", "apply_overrides", "format_validation_error", "fields_at",
           "read_settings_source", "TARGET_KINDS"]

#: union discriminator tags pydantic puts into error locations (dropped from messages)
TARGET_KINDS = {"straight", "sinusoid", "turn", "agile", "stop-and-go", "grid", "recorded",
                "waypoints"}


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping (plain YAML keeps the
    last one silently)."""

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag.endswith(":merge"):
                continue    # a merge key (<<) may be overridden by the mapping's own keys
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} is given twice", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def parse_override(text: str) -> tuple[list[str], Any]:
    """``'a.b.c=value'`` -> (['a', 'b', 'c'], value), the value parsed as YAML."""
    if "=" not in text:
        raise ScenarioError(f"--set {text!r}: expected key.path=value")
    key, _, raw = text.partition("=")
    parts = [p.strip() for p in key.strip().split(".")]
    if not all(parts):
        raise ScenarioError(f"--set {text!r}: empty key in the path")
    try:
        value = yaml.load(raw, Loader=_UniqueKeyLoader) if raw.strip() else None  # noqa: S506
    except yaml.YAMLError as exc:
        raise ScenarioError(f"--set {text!r}: value is not valid YAML ({exc.problem})") from None
    return parts, value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``key.path=value`` overrides to raw scenario data (before validation)."""
    for text in overrides:
        parts, value = parse_override(text)
        index = next((i for i, p in enumerate(parts) if p.lstrip("-").isdigit()), None)
        if index is not None:
            raise ScenarioError(f"--set {text!r}: a list's items cannot be set one by one; set "
                                f"the whole list: --set '{'.'.join(parts[:index])}=[...]'")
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
    if len(parts) >= 2 and parts[0] == "target" and parts[1] in TARGET_KINDS:
        parts.pop(1)
    return ".".join(parts) or "(scenario)"


def fields_at(model: Any, loc: tuple[Any, ...]) -> list[str] | None:
    """The setting names allowed in the section ``loc`` of ``model`` (a pydantic model class;
    a target kind's tag in ``loc`` picks its variant), or None where that is not a section."""
    node: Any = model
    for part in loc:
        if isinstance(node, list):              # a union of sections: the tag picks one
            node = next((m for m in node if part in _tags(m)), None)
            if node is not None:
                continue
            return None
        fields = getattr(node, "model_fields", None)
        if fields is None or part not in fields:
            return None
        node = _sections(fields[part].annotation)
        if node is None:
            return None
    if isinstance(node, list):
        return None
    fields = getattr(node, "model_fields", None)
    return sorted(fields) if fields is not None else None


def _sections(annotation: Any) -> Any:
    """The model class (or list of union variants) a field's annotation holds, else None."""
    args = [a for a in get_args(annotation) if a is not type(None)]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    models = [m for a in args for m in ([a] if isinstance(a, type) else [_sections(a)])
              if isinstance(m, type) and issubclass(m, BaseModel)]
    if len(models) == 1:
        return models[0]
    return models or None


def _tags(model: Any) -> set[str]:
    kind = getattr(model, "model_fields", {}).get("kind")
    return set(get_args(kind.annotation)) if kind is not None else set()


def _unknown(err: dict[str, Any], model: Any) -> str:
    """``unknown setting`` with the closest allowed names (or all of them)."""
    name = str(err["loc"][-1])
    allowed = fields_at(model, tuple(err["loc"][:-1])) if model is not None else None
    if not allowed:
        return "unknown setting"
    close = difflib.get_close_matches(name, allowed, n=3, cutoff=0.6)
    if close:
        return f"unknown setting; did you mean {' or '.join(close)}?"
    return "unknown setting; allowed: " + ", ".join(allowed)


def format_validation_error(exc: ValidationError, model: Any = None) -> str:
    """All problems of a pydantic error on one line: ``field: what is wrong (got X)``; an
    unknown setting gets the closest names ``model`` (the validated class) allows there."""
    items = []
    for err in exc.errors():
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = _unknown(err, model)
        elif err["type"] == "model_type":
            msg = "expected a section of settings (key: value)"
        elif err["type"] == "union_tag_invalid":
            tag = err["ctx"].get("tag", err["input"])
            msg = f"unknown kind {tag!r}; allowed: " + err["ctx"]["expected_tags"]
        got = err.get("input")
        show = err["type"] not in {"missing", "union_tag_invalid",
                                   "union_tag_not_found"} and not isinstance(got, dict)
        where = _loc(err)
        items.append((f"{msg}" if where == "(scenario)" else f"{where}: {msg}")
                     + (f" (got {got!r})" if show else ""))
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
        if path.is_dir():
            raise error(f"{what} {source!r} is a folder, not a YAML file")
        if not path.is_file():
            raise error(f"{what} {source!r}: no such file and no built-in of that "
                        f"name (built-ins: {', '.join(builtins)})")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise error(f"{what} {source!r}: cannot read ({exc})") from None
        label, base = str(path), path.resolve().parent
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)   # noqa: S506 - a SafeLoader
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise error(f"{what} {label!r}: not valid YAML{where}: "
                    f"{getattr(exc, 'problem', exc)}") from None
    if data is None:
        raise error(f"{what} {label!r} is empty: expected a mapping of settings (key: value; "
                    f"the built-ins: {', '.join(builtins)})")
    if not isinstance(data, dict):
        raise error(f"{what} {label!r}: expected a mapping of settings at the top level, "
                    f"got {type(data).__name__}")
    return data, label, base
