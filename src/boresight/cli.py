"""The ``boresight`` command. Heavy packages are imported inside the commands so that
``boresight --help`` is instant."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Plan the flight of a fixed-wing UAV with a non-gimbaled camera so that "
                       "a moving target stays in view.")


def _fail(msg: str, code: int = 2) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


@app.command()
def run(
    scenario: Annotated[str | None, typer.Argument(
        help="A scenario YAML file or a built-in name (see `boresight scenarios`); "
             "default: the built-in default scenario.")] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="Run folder to write (default: runs/<scenario name>).")] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", "-s", help="Override a setting, e.g. --set camera.elevation_deg=60 "
                            "(repeatable).")] = None,
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print only the metrics object (JSON) on stdout.")] = False,
    figures: Annotated[bool, typer.Option(
        "--figures/--no-figures", help="Write PNG figures into the run folder.")] = True,
) -> None:
    """Run one closed-loop scenario and write a run folder."""
    from boresight.sim.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario, set_ or [])
    except ScenarioError as exc:
        _fail(str(exc))
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from boresight.io import write_run
    from boresight.metrics import compute_metrics
    from boresight.plots import run_figures
    from boresight.sim.build import build_setup
    from boresight.sim.closed_loop import simulate

    err = Console(stderr=True)
    out_dir = out or Path("runs") / sc.name
    try:
        setup = build_setup(sc)
        with Progress(TextColumn(f"[bold]{sc.name}[/]"), BarColumn(),
                      TextColumn("{task.completed:.0f}/{task.total:.0f} s"), TimeElapsedColumn(),
                      console=err, transient=as_json, disable=as_json) as prog:
            task = prog.add_task("run", total=sc.duration_s)
            result = simulate(setup, progress=lambda t: prog.update(task, completed=t))
        metrics = compute_metrics(result)
        write_run(out_dir, result, metrics, sc.to_yaml(), run_figures if figures else None)
    except (OSError, ValueError, FloatingPointError) as exc:
        _fail(f"run '{sc.name}' failed, nothing written: {exc}", code=1)
    if as_json:
        sys.stdout.write(json.dumps(metrics, indent=2) + "\n")
        return
    _summary(err, metrics, out_dir)


def _summary(console, m: dict, out_dir: Path) -> None:
    from rich.table import Table

    t = Table(title=f"boresight run: {m['scenario']}", show_header=False)
    t.add_row("planner", str(m["planner"]))
    t.add_row("in view", f"{100 * m['fraction_in_view']:.1f} % of {m['duration_s']:.0f} s")
    gd = m["ground_distance_m"]
    if gd["median"] is not None:
        t.add_row("ground-point distance", f"mean {gd['mean']:.1f} m, median {gd['median']:.1f} m")
    r = m["replan"]
    t.add_row("replans", f"{r['count']} (median {r['median_ms']:.2f} ms, p95 "
                         f"{r['p95_ms']:.2f} ms, failures {r['failures']})")
    bad = {k: v for k, v in m["envelope_violations"].items() if v > 1e-9}
    t.add_row("envelope", "within limits" if not bad else
              ", ".join(f"{k} +{v:.3g}" for k, v in bad.items()))
    t.add_row("written to", str(out_dir))
    console.print(t)


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    from rich.console import Console
    from rich.table import Table

    from boresight.sim.scenario import builtin_names, load_scenario

    t = Table("name", "description")
    for name in builtin_names():
        t.add_row(name, load_scenario(name).description)
    Console().print(t)


@app.command()
def version() -> None:
    """Print the boresight version."""
    from boresight import __version__

    typer.echo(__version__)


from boresight.cli_sweep import sweep  # noqa: E402  (imports only typer at module level)

app.command("sweep")(sweep)


if __name__ == "__main__":  # pragma: no cover
    app()
