"""``boresight sweep``: run a study (grid / Monte Carlo) on a process pool or a Dask cluster.

Registered in :mod:`boresight.cli` with ``app.command("sweep")(sweep)``; also runnable on its
own as ``python -m boresight.cli_sweep``. Heavy packages are imported inside the command.

Exit status: 0 every case ok; 1 some case failed, did not validate or was lost; 2 the study or
an option is invalid, or ``--out`` is not a sweep folder (an existing folder must be empty or a
sweep folder: a sweep never fills a user's folder); 130 interrupted (rerun the same command to
resume).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Annotated

import typer

__all__ = ["sweep", "main"]


def _fail(msg: str, code: int = 2) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


def sweep(
    study: Annotated[str, typer.Argument(
        help="A study YAML file or a built-in name (placement, horizons, monte-carlo, "
             "recapture, harbor-fleet, ops-wind, ops-monte-carlo).")],
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="Sweep folder (default: sweeps/<study name>); rerunning into the "
                            "same folder resumes, finished cases are not run again.")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", "-j", min=0, help="Local worker processes (default: CPU count; 0: run "
                                       "in this process).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="Run the cases on a Dask distributed scheduler, e.g. "
                            "tcp://127.0.0.1:8786 (needs the dask extra).")] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", "-s", help="Extra fixed scenario override for every case, e.g. --set "
                            "duration_s=20 (repeatable; not on a swept setting).")] = None,
    seeds: Annotated[int | None, typer.Option(
        "--seeds", min=1, help="Replace the study's seeds by 0..N-1.")] = None,
    figures: Annotated[bool, typer.Option(
        "--figures/--no-figures", help="Draw the study's figures when every case is done.")
    ] = True,
    retry_failed: Annotated[bool, typer.Option(
        "--retry-failed", help="Run again the cases recorded as failed or invalid.")] = False,
    dry_run: Annotated[bool, typer.Option(
        "--dry-run", help="List the cases (and any stored status) without running them.")
    ] = False,
) -> None:
    """Run a study: every case of its grid x seeds, then the summary and figures.

    Cases are recorded one by one; the summary is summary.csv (and summary.parquet with
    pyarrow)."""
    from boresight.studies.cases import expand_cases
    from boresight.studies.spec import StudyError, load_study

    try:
        st = load_study(study, set_ or [], seeds)
        cases = expand_cases(st)
    except StudyError as exc:
        _fail(str(exc))
    if cases and not any(c.valid for c in cases):   # the base or a --set: nothing could run
        _fail(f"study {st.name!r}: no case validates, nothing written: {cases[0].error}")
    if scheduler and workers is not None:
        _fail("--workers is for the local pool; the Dask cluster's workers are its own")
    out_dir = out or Path("sweeps") / st.name

    from rich.console import Console

    err = Console(stderr=True)
    if dry_run:
        _print_cases(err, st, cases, out_dir)
        return

    from boresight.io import OutputFolderError
    from boresight.studies.runner import SweepError, run_sweep

    try:
        report = _run_with_progress(err, st, cases, out_dir, workers, scheduler, figures,
                                    retry_failed, run_sweep)
    except (SweepError, OutputFolderError) as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(f"sweep {st.name!r}: cannot write {str(out_dir)!r}: {exc}", code=1)
    _print_report(err, st, report)
    if report.interrupted:
        err.print(f"[yellow]interrupted[/]: rerun the same command to resume "
                  f"({report.counts.get('pending', 0)} cases left)")
        raise typer.Exit(130)
    if report.counts.get("ok", 0) != report.total:
        raise typer.Exit(1)


def _run_with_progress(err, st, cases, out_dir, workers, scheduler, figures, retry_failed,
                       run_sweep):
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    prog = Progress(TextColumn(f"[bold]{st.name}[/]"), BarColumn(), MofNCompleteColumn(),
                    TextColumn("cases, [red]{task.fields[failed]}[/] failed"),
                    TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), console=err)
    task = prog.add_task("cases", total=len(cases), failed=0)
    failed = 0
    started = False

    def on(event: str, info: dict) -> None:
        nonlocal failed, started
        if event == "start":  # the folder is locked and the executor is up
            prog.console.print(f"{info['total']} cases, {info['skipped']} already done, "
                               f"running on {info['executor']} -> {out_dir}")
            prog.update(task, completed=info["skipped"])
            prog.start()
            started = True
        elif event in ("case", "lost"):
            if event == "lost" or info["status"] != "ok":
                failed += 1
            prog.update(task, advance=1, failed=failed)

    try:
        return run_sweep(st, out_dir, workers=workers, scheduler=scheduler, figures=figures,
                         retry_failed=retry_failed, cases=cases, progress=on)
    finally:
        if started:  # rich prints a blank line on stop when stderr is not a terminal
            prog.stop()


def _print_cases(console, st, cases, out_dir: Path) -> None:
    from rich.table import Table

    from boresight.studies.store import read_result

    t = Table("#", "case_id", *st.grid, *(["variant"] if st.variants else []), "seed",
              *st.random_initial, "stored", title=f"study {st.name}: {len(cases)} cases")
    for c in cases:
        res = read_result(out_dir, c.case_id)
        t.add_row(str(c.index), c.case_id, *(str(c.params[k]) for k in st.grid),
                  *([str(c.params["variant"])] if st.variants else []), str(c.seed),
                  *(f"{c.sampled[k]:g}" for k in st.random_initial),
                  res["status"] if res else ("invalid" if not c.valid else "-"))
    console.print(t)
    bad = [c for c in cases if not c.valid]
    for c in bad[:5]:
        console.print(f"[red]invalid[/] {c.case_id}: {c.error}")
    if len(bad) > 5:
        console.print(f"... and {len(bad) - 5} more invalid cases")


def _print_report(console, st, report) -> None:
    from rich.table import Table

    from boresight.studies.store import read_result

    c = report.counts
    t = Table(title=f"boresight sweep: {st.name}", show_header=False)
    t.add_row("cases", f"{report.total} ({report.skipped} reused, {report.ran} run now"
                       + (f", {report.lost} lost" if report.lost else "") + ")")
    t.add_row("status", ", ".join(f"{k} {v}" for k, v in c.items() if v or k == "ok"))
    t.add_row("wall time", f"{report.wall_time_s:.1f} s")
    t.add_row("written to", str(report.out))
    console.print(t)
    for path in report.written:
        if path.name.endswith("_complexity.csv"):
            _print_csv(console, path)
    bad = [r for r in (read_result(report.out, cid) for cid in _ids(report)) if r
           and r["status"] != "ok"]
    for r in bad[:5]:
        console.print(f"[red]{r['status']}[/] {r['case_id']} {r['params']} seed {r['seed']}: "
                      f"{r['error']}")
    if len(bad) > 5:
        console.print(f"... and {len(bad) - 5} more (see summary.csv)")
    for msg in report.lost_errors[:3]:
        console.print(f"[red]lost[/] (executor error, will rerun): {msg}")


def _ids(report) -> list[str]:
    path = report.out / "summary.csv"
    with open(path, newline="") as fh:
        return [row["case_id"] for row in csv.DictReader(fh)]


def _print_csv(console, path: Path) -> None:
    from rich.table import Table

    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        return
    t = Table(*rows[0], title=path.stem.replace("_", " "))
    for r in rows[1:]:
        t.add_row(*r)
    console.print(t)


def main() -> None:  # pragma: no cover - ``python -m boresight.cli_sweep``
    app = typer.Typer(add_completion=False)
    app.command()(sweep)
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
