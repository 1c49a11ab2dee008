"""Study figures, drawn from the stored case results (never from memory), so they can be
redrawn for any finished sweep folder.

placement     paper Fig. 3: 3-D and top views of every trajectory with the target track, one
              colour per value of the first grid axis; and a complexity table per value.
horizons      paper Fig. 7: the same overlay, one colour per variant (or first grid value).
distributions box plots of the metrics over the seeds, one box per grid point.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from boresight.studies.cases import Case
from boresight.studies.spec import Study
from boresight.studies.store import flatten, read_result, read_trajectory, write_text_atomic

__all__ = ["study_figures", "complexity_rows", "group_key", "COMPLEXITY_COLUMNS",
           "DISTRIBUTION_METRICS"]

COMPLEXITY_COLUMNS = {
    "path_length_m": "complexity.path_length_m",
    "total_turning_deg": "complexity.total_turning_deg",
    "roll_rms_deg": "complexity.roll_rms_deg",
    "roll_variation_deg": "complexity.roll_variation_deg",
    "fraction_in_view": "fraction_in_view",
}
DISTRIBUTION_METRICS = ["fraction_in_view", "ground_distance_m.mean", "first_acquisition_s",
                        "complexity.path_length_m", "complexity.total_turning_deg",
                        "complexity.roll_rms_deg"]
TARGET = "tab:red"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def group_key(study: Study) -> str | None:
    """What the colours and boxes are grouped by: the variant, else the first grid axis."""
    if study.variants:
        return "variant"
    return next(iter(study.grid), None)


def _label(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _entries(cases: list[Case], out: Path) -> list[tuple[Case, dict[str, Any]]]:
    res = [(c, read_result(out, c.case_id)) for c in cases]
    return [(c, r) for c, r in res if r is not None and r["status"] == "ok"]


def _groups(entries: list[tuple[Case, dict]], key: str | None) -> dict[str, list]:
    groups: dict[str, list] = {}
    for c, r in entries:
        groups.setdefault(_label(c.params.get(key, "all")) if key else "all", []).append((c, r))
    return groups


def complexity_rows(study: Study, cases: list[Case], out: Path) -> list[dict[str, Any]]:
    """Per value of the grouping axis: cases, and the mean of each complexity measure."""
    key = group_key(study)
    rows = []
    for label, members in _groups(_entries(cases, out), key).items():
        flat = [flatten(r["metrics"]) for _, r in members]
        row: dict[str, Any] = {key or "group": label, "cases": len(members)}
        for col, name in COMPLEXITY_COLUMNS.items():
            vals = [f[name] for f in flat if isinstance(f.get(name), int | float)]
            row[col] = float(np.mean(vals)) if vals else None
        rows.append(row)
    return rows


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> Path:
    cols = list(dict.fromkeys(k for r in rows for k in r))
    lines = [",".join(cols)]
    for r in rows:
        lines.append(",".join("" if r.get(c) is None else
                              (f"{r[c]:.6g}" if isinstance(r[c], float) else str(r[c]))
                              for c in cols))
    write_text_atomic(path, "\n".join(lines) + "\n")
    return path


def _overlay(study: Study, cases: list[Case], out: Path, path: Path, title: str) -> Path:
    plt = _plt()
    key = group_key(study)
    groups = _groups(_entries(cases, out), key)
    if len(groups) <= 9:  # tab10 without its red, which is the target's
        colours = [c for i, c in enumerate(plt.get_cmap("tab10").colors) if i != 3]
    else:
        colours = [plt.get_cmap("viridis")(i / (len(groups) - 1)) for i in range(len(groups))]
    fig = plt.figure(figsize=(13, 5.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    targets: dict[bytes, dict[str, np.ndarray]] = {}
    for colour, (label, members) in zip(colours, groups.items(), strict=False):
        for mi, (c, _) in enumerate(members):
            tr = read_trajectory(out, c.case_id)
            if tr is None:
                continue
            name = f"{key} = {label}" if key and mi == 0 else None
            alpha = 1.0 if len(members) == 1 else 0.6
            ax3.plot(tr["pe_m"], tr["pn_m"], tr["alt_m"], color=colour, lw=1.1, alpha=alpha,
                     label=name)
            ax2.plot(tr["pe_m"], tr["pn_m"], color=colour, lw=1.1, alpha=alpha, label=name)
            ax2.plot(tr["pe_m"][0], tr["pn_m"][0], "o", color=colour, ms=3)
            track = np.column_stack([tr["target_e_m"], tr["target_n_m"]])
            targets.setdefault(np.round(track, 3).tobytes(), tr)
    for i, tr in enumerate(targets.values()):  # each distinct target track once
        name = "target" if i == 0 else None
        ax3.plot(tr["target_e_m"], tr["target_n_m"], np.zeros_like(tr["t_s"]), color=TARGET,
                 lw=1.6, label=name)
        ax2.plot(tr["target_e_m"], tr["target_n_m"], color=TARGET, lw=1.6, label=name)
    spans = [np.ptp(ax3.get_xlim3d()), np.ptp(ax3.get_ylim3d()), np.ptp(ax3.get_zlim3d())]
    big = max(max(spans), 1.0)
    ax3.set_box_aspect([max(s_, 0.15 * big) for s_ in spans])
    for ax in (ax3, ax2):
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
    ax3.set_zlabel("altitude [m]")
    ax3.set_title("(a) 3-D view")
    ax2.set_title("(b) top view")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    from boresight.plots import save_png

    save_png(fig, path, 110)
    plt.close(fig)
    return path


def _distributions(study: Study, cases: list[Case], out: Path, path: Path) -> list[Path]:
    plt = _plt()
    key = group_key(study)
    groups = _groups(_entries(cases, out), key)
    flat = {label: [flatten(r["metrics"]) for _, r in members]
            for label, members in groups.items()}
    ncol = 3
    nrow = math.ceil(len(DISTRIBUTION_METRICS) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.4 * nrow), squeeze=False)
    stats = []
    rng = np.random.default_rng(0)  # jitter of the dots only
    for ax, name in zip(axes.flat, DISTRIBUTION_METRICS, strict=False):
        data, labels = [], []
        for label, rows in flat.items():
            vals = np.array([r[name] for r in rows if isinstance(r.get(name), int | float)],
                            dtype=float)
            data.append(vals)
            labels.append(label)
            if vals.size:
                stats.append({key or "group": label, "metric": name, "n": int(vals.size),
                              "mean": float(vals.mean()), "std": float(vals.std(ddof=0)),
                              "median": float(np.median(vals)),
                              "p05": float(np.percentile(vals, 5)),
                              "p95": float(np.percentile(vals, 95))})
        shown = [d if d.size else np.array([np.nan]) for d in data]
        ax.boxplot(shown, showfliers=False)
        ax.set_xticks(range(1, len(labels) + 1), labels)
        for i, d in enumerate(data, start=1):
            ax.plot(i + rng.uniform(-0.12, 0.12, d.size), d, ".", color="k", alpha=0.5, ms=4)
        ax.set_title(name, fontsize=9)
        if key:
            ax.set_xlabel(key, fontsize=8)
    for ax in list(axes.flat)[len(DISTRIBUTION_METRICS):]:
        ax.set_visible(False)
    n = sum(len(v) for v in flat.values())
    fig.suptitle(f"{study.name}: metric distributions over {n} cases")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    from boresight.plots import save_png

    save_png(fig, path, 110)
    plt.close(fig)
    return [path, _write_csv(path.with_suffix(".csv"), stats)]


def study_figures(study: Study, cases: list[Case], out: Path) -> list[Path]:
    """Draw ``study.figures`` into ``<out>/figures`` from the stored results; return the files."""
    fig_dir = Path(out) / "figures"
    written: list[Path] = []
    for kind in study.figures:
        if kind == "placement":
            written.append(_overlay(study, cases, out, fig_dir / "placement.png",
                                    f"{study.name}: UAV paths by camera placement (Fig. 3)"))
            written.append(_write_csv(fig_dir / "placement_complexity.csv",
                                      complexity_rows(study, cases, out)))
        elif kind == "horizons":
            written.append(_overlay(study, cases, out, fig_dir / "horizons.png",
                                    f"{study.name}: UAV paths by look-ahead horizon (Fig. 7)"))
            written.append(_write_csv(fig_dir / "horizons_complexity.csv",
                                      complexity_rows(study, cases, out)))
        elif kind == "distributions":
            written += _distributions(study, cases, out, fig_dir / "distributions.png")
    return written
