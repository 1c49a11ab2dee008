"""The house rules, checked on the source: a lower floor never imports a higher one, the
simulated world and the on-board estimator never import each other, modules stay small."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "boresight"

#: floors from the bottom; a module may import its own floor and the ones below
FLOORS = [
    ["boresight", "boresight._backend", "boresight._native"],
    ["boresight.frames", "boresight.target.model", "boresight.target.state"],
    ["boresight.aircraft", "boresight.camera", "boresight.camera_native", "boresight.target"],
    ["boresight.objectives", "boresight.estimation", "boresight.sensor", "boresight.plant"],
    ["boresight.planning"],
    ["boresight.sim.record", "boresight.sim.closed_loop"],
    ["boresight.config"],
    ["boresight.sim.build", "boresight.metrics", "boresight.report", "boresight.report_data",
     "boresight.view"],
    ["boresight.pipeline", "boresight.io", "boresight.plots", "boresight.animation",
     "boresight.mcap", "boresight.link"],
    ["boresight.studies"],
    ["boresight.cli", "boresight.cli_sweep", "boresight.cli_link"],
]
#: pairs that must not import each other at all (the world's camera vs what flies on board)
APART = [("boresight.sensor", "boresight.estimation"), ("boresight.sensor", "boresight.planning"),
         ("boresight.plant", "boresight.estimation"), ("boresight.plant", "boresight.planning")]


def _module(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _floor(module: str) -> int:
    best, floor = -1, None
    for i, names in enumerate(FLOORS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and len(name) > best:
                best, floor = len(name), i
    assert floor is not None, f"{module} is on no floor: add it to FLOORS"
    return floor


def _imports(path: Path) -> set[str]:
    """Every boresight module imported anywhere in the file (function-local imports too)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("boresight")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 \
                and node.module.startswith("boresight"):
            out.add(node.module)
    return out


MODULES = sorted(p for p in SRC.rglob("*.py") if p.name != "__init__.py" or p.parent != SRC)


@pytest.mark.parametrize("path", MODULES, ids=[_module(p) for p in MODULES])
def test_no_import_from_a_higher_floor(path):
    me = _module(path)
    mine = _floor(me)
    for imp in _imports(path):
        assert _floor(imp) <= mine, f"{me} (floor {mine}) imports {imp} (floor {_floor(imp)})"


@pytest.mark.parametrize("path", MODULES, ids=[_module(p) for p in MODULES])
def test_world_and_on_board_stay_apart(path):
    me = _module(path)
    for a, b in APART:
        for x, y in ((a, b), (b, a)):
            if me == x or me.startswith(x + "."):
                bad = [i for i in _imports(path) if i == y or i.startswith(y + ".")]
                assert not bad, f"{me} imports {bad}"


def test_floors_are_checked_on_something():
    # the rule above must not pass vacuously: the import scan finds the known edges
    assert "boresight.camera" in _imports(SRC / "objectives.py")
    assert _floor("boresight.planning.mpc.planner") > _floor("boresight.objectives")
    assert len(MODULES) > 50


@pytest.mark.parametrize("path", MODULES, ids=[_module(p) for p in MODULES])
def test_modules_stay_small(path):
    assert len(path.read_text().splitlines()) <= 400


def test_mpc_coordinator_is_small():
    tree = ast.parse((SRC / "planning" / "mpc" / "planner.py").read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "MPCPlanner")
    assert cls.end_lineno - cls.lineno + 1 <= 200
