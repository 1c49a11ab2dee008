"""The ``boresight`` command. Heavy packages are imported inside the commands so that
``boresight --help`` is instant."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Annotated

# The planner's solves are small: threaded BLAS inside the sparse solver only adds contention
# (measured: replan median 33 ms single-threaded against 65-90 ms with OpenBLAS threads on 2
# cores). The user's own settings win.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import typer  # noqa: E402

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
    animate: Annotated[bool, typer.Option(
        "--animate", help="Also write animation.gif (top view with the camera footprint).")
    ] = False,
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
        setup = build_setup(sc, on_build=lambda msg: err.print(f"[dim]{msg}[/]"))
        with Progress(TextColumn(f"[bold]{sc.name}[/]"), BarColumn(),
                      TextColumn("{task.completed:.0f}/{task.total:.0f} s"), TimeElapsedColumn(),
                      console=err, transient=as_json, disable=as_json) as prog:
            task = prog.add_task("run", total=sc.duration_s)
            result = simulate(setup, progress=lambda t: prog.update(task, completed=t))
        metrics = compute_metrics(result)
        def draw(r, folder):
            paths = run_figures(r, folder) if figures else []
            if animate:
                from boresight.animation import animate_run

                paths.append(animate_run(r, folder / "animation.gif"))
            return paths

        write_run(out_dir, result, metrics, sc.to_yaml(), draw)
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
def estimators(
    scenario: Annotated[str | None, typer.Argument(
        help="Scenario YAML or built-in name (default: the default scenario).")] = None,
    seeds: Annotated[int, typer.Option("--seeds", "-n", min=1, max=10000,
                                       help="Seeds 0..N-1 per filter.")] = 20,
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="Folder for table.csv, table.json, fig5.png "
                            "(default: runs/estimators-<scenario>).")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", "-s", help="Override a setting "
                                                   "(repeatable).")] = None,
    workers: Annotated[int, typer.Option("--workers", "-j", min=1, help="Processes.")] = 2,
) -> None:
    """EKF against UKF on the same scenario and noise draws over N seeds (paper Table 1)."""
    from boresight.sim.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario, set_ or [])
    except ScenarioError as exc:
        _fail(str(exc))
    import csv
    import io

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn
    from rich.table import Table

    from boresight.estimation.compare import TABLE_COLUMNS, compare_estimators, fig5, table_rows
    from boresight.io import atomic_dir

    console = Console(stderr=True)
    out_dir = out or Path("runs") / f"estimators-{sc.name}"
    with Progress(BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  console=console) as prog:
        task = prog.add_task("runs", total=2 * seeds)
        runs = compare_estimators(scenario, set_ or [], seeds, workers=workers,
                                  progress=lambda: prog.advance(task))
    rows = table_rows(runs)
    with atomic_dir(out_dir) as tmp:
        (tmp / "table.json").write_text(json.dumps(
            {"scenario": sc.name, "overrides": set_ or [], "seeds": seeds, "rows": rows},
            indent=2) + "\n")
        buf = io.StringIO()
        flat = [{k: (json.dumps(v) if isinstance(v, list) else v) for k, v in r.items()}
                for r in rows]
        w = csv.DictWriter(buf, fieldnames=list(flat[0]))
        w.writeheader()
        w.writerows(flat)
        (tmp / "table.csv").write_text(buf.getvalue())
        fig5(runs, tmp / "fig5.png")
    t = Table(title=f"Target estimation errors, {sc.name}, {seeds} seeds (cf. paper Table 1)")
    t.add_column("")
    for _, a, s in TABLE_COLUMNS:
        t.add_column(a.replace(" ", "\n", 1))
        t.add_column(s.replace(" ", "\n", 1))
    t.add_column("NEES\nmean")
    t.add_column("in view")
    for r in rows:
        t.add_row(r["filter"], *[f"{r[c]:.2f}" for _, a, s in TABLE_COLUMNS for c in (a, s)],
                  f"{r['nees_mean']:.2f}", f"{r['fraction_in_view_mean']:.3f}")
    Console(width=max(Console().width, 150)).print(t)
    lo, hi = rows[0]["nees_bounds_95"]
    console.print(f"avg-NEES 95 % bounds over {seeds} seeds: [{lo:.2f}, {hi:.2f}]; written to "
                  f"{out_dir}")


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
