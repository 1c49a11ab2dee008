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
        "--animate", help="Also write animation.gif (top view with the camera footprint, "
                          "beside what the camera sees).")] = False,
    to_mcap: Annotated[bool, typer.Option(
        "--mcap", help="Also write run.mcap for Foxglove (needs the mcap extra).")] = False,
) -> None:
    """Run one closed-loop scenario and write a run folder."""
    if to_mcap:  # before anything runs: one line, exit 2, nothing written
        import importlib

        try:
            importlib.import_module("mcap.writer")
        except ImportError:
            _fail("--mcap needs the mcap package: pip install 'boresight[mcap]'")
    from boresight.config import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario, set_ or [])
    except ScenarioError as exc:
        _fail(str(exc))
    from boresight.io import OutputFolderError, check_output_dir

    out_dir = out or Path("runs") / sc.name
    try:
        check_output_dir(out_dir, "run")  # before the run, not after it
    except OutputFolderError as exc:
        _fail(str(exc))
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from boresight.io import write_run
    from boresight.pipeline import run_scenario
    from boresight.plots import run_figures

    err = Console(stderr=True)
    try:
        with Progress(TextColumn(f"[bold]{sc.name}[/]"), BarColumn(),
                      TextColumn("{task.completed:.0f}/{task.total:.0f} s"), TimeElapsedColumn(),
                      console=err, transient=as_json, disable=as_json) as prog:
            task = prog.add_task("run", total=sc.duration_s)
            res = run_scenario(sc, on_build=lambda msg: prog.console.print(
                f"[yellow]{msg}[/]" if msg.startswith("warning") else f"[dim]{msg}[/]"),
                progress=lambda t: prog.update(task, completed=t))
        result, metrics = res.run, res.metrics

        def draw(r, folder):
            paths = run_figures(r, folder) if figures else []
            if animate:
                from boresight.animation import animate_run

                paths.append(animate_run(r, folder / "animation.gif"))
            if to_mcap:
                from boresight.mcap import write_mcap

                paths.append(write_mcap(r, folder / "run.mcap"))
            return paths

        write_run(out_dir, result, metrics, sc.to_yaml(), draw)
    except OutputFolderError as exc:  # the folder changed while the run was flown
        _fail(str(exc))
    except (OSError, ValueError, FloatingPointError) as exc:
        _fail(f"run '{sc.name}' failed, nothing written: {exc}", code=1)
    if as_json:
        sys.stdout.write(json.dumps(metrics, indent=2) + "\n")
        return
    _summary(err, metrics, out_dir)


def _summary(console, m: dict, out_dir: Path) -> None:
    from rich.table import Table

    from boresight.metrics import failures_text

    t = Table(title=f"boresight run: {m['scenario']}", show_header=False)
    t.add_row("planner", str(m["planner"]))
    t.add_row("in view", f"{100 * m['fraction_in_view']:.1f} % of {m['duration_s']:.0f} s")
    gd = m["ground_distance_m"]
    if gd["median"] is not None:
        t.add_row("ground-point distance", f"mean {gd['mean']:.1f} m, median {gd['median']:.1f} m")
    r = m["replan"]
    t.add_row("replans", f"{r['count']} (median {r['median_ms']:.2f} ms, p95 "
                         f"{r['p95_ms']:.2f} ms, failures {failures_text(r)})")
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
    filters: Annotated[str, typer.Option(
        "--filters", "-f", help="Comma-separated: ekf, ukf, imm, truth (the planner on the "
                                "true target, the reference for time in view).")
    ] = "ekf,ukf,imm",
) -> None:
    """Compare the filters over N seeds (paper Table 1), with per-step NEES consistency.

    Every filter runs on the same scenario, sensing and noise draws."""
    from boresight.config import ScenarioError, load_scenario
    from boresight.studies.estimators import FILTER_KINDS

    kinds = tuple(dict.fromkeys(k.strip().lower() for k in filters.split(",") if k.strip()))
    bad = [k for k in kinds if k not in FILTER_KINDS]
    if bad or not kinds:
        _fail(f"--filters: unknown filter {bad[0]!r}; choose from {', '.join(FILTER_KINDS)}"
              if bad else f"--filters: name at least one of {', '.join(FILTER_KINDS)}")
    try:
        sc = load_scenario(scenario, set_ or [])
    except ScenarioError as exc:
        _fail(str(exc))
    from boresight.estimation.evaluate import average_nees_bounds
    from boresight.io import OutputFolderError, atomic_dir, check_output_dir
    from boresight.studies.estimators import (
        TABLE_COLUMNS,
        EstimatorRunError,
        compare_estimators,
        fig5,
        table_rows,
    )

    out_dir = out or Path("runs") / f"estimators-{sc.name}"
    try:
        check_output_dir(out_dir, "estimators")  # before the runs, not after them
    except ValueError as exc:
        _fail(str(exc))
    import csv
    import io

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn
    from rich.table import Table

    console = Console(stderr=True)
    try:
        # a failure leaves only its one error line on stderr: the bar is transient, and off
        # when stderr is not a terminal (rich would print it, and a blank line, at the end)
        with Progress(BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                      console=console, transient=True,
                      disable=not console.is_interactive) as prog:
            task = prog.add_task("runs", total=len(kinds) * seeds)
            runs = compare_estimators(scenario, set_ or [], seeds, kinds, workers=workers,
                                      progress=lambda: prog.advance(task))
        rows = table_rows(runs)
        with atomic_dir(out_dir, "estimators") as tmp:
            (tmp / "table.json").write_text(json.dumps(
                {"scenario": sc.name, "overrides": set_ or [], "seeds": seeds,
                 "sensor": sc.sensor.model_dump(mode="json"), "rows": rows},
                indent=2) + "\n")
            buf = io.StringIO()
            flat = [{k: (json.dumps(v) if isinstance(v, list | dict) else v) for k, v in r.items()}
                    for r in rows]
            w = csv.DictWriter(buf, fieldnames=list(dict.fromkeys(k for r in flat for k in r)))
            w.writeheader()
            w.writerows(flat)
            (tmp / "table.csv").write_text(buf.getvalue())
            fig5(runs, tmp / "fig5.png")
    except KeyboardInterrupt:
        _fail("interrupted, nothing written", code=130)
    except OutputFolderError as exc:  # the folder changed while the runs were flown
        _fail(str(exc))
    except EstimatorRunError as exc:
        _fail(f"estimators on '{sc.name}': {exc}; nothing written", code=1)
    except (OSError, ValueError, FloatingPointError) as exc:
        _fail(f"estimators on '{sc.name}' failed, nothing written: {exc}", code=1)
    t = Table(title=f"Target estimation errors, {sc.name}, {seeds} seeds (cf. paper Table 1)")
    t.add_column("")
    for _, a, s in TABLE_COLUMNS:
        t.add_column(a.replace(" ", "\n", 1))
        t.add_column(s.replace(" ", "\n", 1))
    t.add_column("NEES\nmean")
    t.add_column("NEES steps\nin 95 %")
    t.add_column("in view")

    def num(v, fmt=".2f"):
        return "-" if v is None else format(v, fmt)  # None: not finite (see table.json)

    for r in rows:
        t.add_row(r["filter"], *[num(r.get(c)) for _, a, s in TABLE_COLUMNS for c in (a, s)],
                  num(r.get("nees_mean")), num(r.get("nees_time_fraction_in_bounds"), ".2f"),
                  num(r["fraction_in_view_mean"], ".3f"))
    Console(width=max(Console().width, 160)).print(t)
    lo, hi = average_nees_bounds(seeds)
    console.print(f"avg-NEES 95 % bounds over {seeds} seeds: [{lo:.2f}, {hi:.2f}]; written to "
                  f"{out_dir}")


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from boresight.config import builtin_summaries

    t = Table("name", "description", "needs")
    for name, description, extra in builtin_summaries():
        t.add_row(name, escape(description),
                  escape(f"pip install 'boresight[{extra}]'") if extra else "")
    Console().print(t)


@app.command()
def vessels(
    path: Annotated[str, typer.Argument(help="An AIS CSV file (US Marine Cadastre layout) or "
                                        "builtin:ais-nyharbor.")] = "builtin:ais-nyharbor",
    window_s: Annotated[float | None, typer.Option(
        "--window", min=1.0, help="Distance and speeds over the first this many seconds of "
        "each vessel's track (default: all of it).")] = None,
    min_distance_m: Annotated[float, typer.Option(
        "--min-distance", min=0.0, help="List only vessels that travel at least this many "
        "metres (over the window).")] = 0.0,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")
                       ] = False,
) -> None:
    """List the vessels of an AIS file, to choose a target.mmsi.

    Reports, duration, report interval, distance and speeds as the recorded target would fly
    them."""
    from boresight.target.ais import builtin_ais_path, vessel_summaries
    from boresight.target.recorded import TrackFileError

    try:
        source = builtin_ais_path(path.removeprefix("builtin:")) \
            if path.startswith("builtin:") else Path(path)
        rows = [r for r in vessel_summaries(source, window_s)
                if r["distance_m"] >= min_distance_m]
    except TrackFileError as exc:
        _fail(str(exc))
    if as_json:
        typer.echo(json.dumps(rows, indent=1))
        return
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    over = f" in {window_s:g} s" if window_s is not None else ""
    t = Table("mmsi", "name", "reports", "duration s", "interval s (median / max)",
              f"distance m{over}", f"speed m/s{over} (mean / max)")
    for r in rows:
        t.add_row(str(r["mmsi"]), escape(r["name"]), str(r["reports"]), f"{r['duration_s']:.0f}",
                  f"{r['interval_median_s']:.0f} / {r['interval_max_s']:.0f}",
                  f"{r['distance_m']:.0f}",
                  f"{r['speed_mean_mps']:.1f} / {r['speed_max_mps']:.1f}")
    Console().print(t)
    typer.echo(f"{len(rows)} vessels")


@app.command()
def version() -> None:
    """Print the boresight version."""
    from boresight import __version__

    typer.echo(__version__)


from boresight.cli_sweep import sweep  # noqa: E402  (imports only typer at module level)

app.command("sweep")(sweep)

from boresight.cli_link import fly, vehicle  # noqa: E402  (imports only typer at module level)

app.command("fly")(fly)
app.command("vehicle")(vehicle)


if __name__ == "__main__":  # pragma: no cover
    app()
