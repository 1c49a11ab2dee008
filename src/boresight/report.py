"""The run's ``report.html``: what was flown, how it went, and an interactive view of the run.

The page is self-contained and works offline: its script and style (``boresight/web/``, plain
canvas drawing written for boresight, no library, no network) and the run's data
(:mod:`boresight.report_data`) are inlined. One time slider drives every view: the top view
(aircraft, target track, camera footprint, planned path, estimate), the camera's image plane
(cone edge, ground grid, target, detections, past pixels), a 3-D view and the time series. The
PNG figures of the run folder, when written, are shown below it.
"""

from __future__ import annotations

import html
import json
from importlib import resources
from pathlib import Path
from typing import Any

from boresight.metrics import failures_text
from boresight.sim.record import Run

__all__ = ["write_report", "page", "summary_rows", "asset"]

_FIGURES = [
    ("overview.png", "Overview"),
    ("trajectory_3d.png", "(a) 3-D view"),
    ("top_view.png", "(b) Top view: target track and optical-axis ground points"),
    ("xi.png", "Off-axis angle xi(t) against half the field of view"),
    ("ground_distance.png", "(c) Distance from the target to the optical-axis ground point"),
    ("roll.png", "(d) Roll angle"),
    ("animation.gif", "Animation: top view with the camera footprint, and the camera view"),
]

_CONTROLS = """<div id="controls"><button id="play" type="button">&#9654; play</button>
<input id="slider" type="range" min="0" max="0" step="1" value="0" aria-label="time">
<span id="clock"></span><label>speed <select id="speed"><option value="1">1&times;</option>
<option value="2">2&times;</option><option value="5" selected>5&times;</option>
<option value="10">10&times;</option></select></label>
<label><input id="follow" type="checkbox"> follow the aircraft</label></div>
<div id="status"></div><div class="legend" id="legend"></div>"""


def asset(name: str) -> str:
    """The text of one of the page's files in ``boresight/web``."""
    return resources.files("boresight").joinpath("web", name).read_text(encoding="utf-8")


def _json_script(data: Any) -> str:
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("</", "<\\/")   # no "</script>" inside the script element


def page(title: str, body: str, data: Any | None = None, script: str = "report.js") -> str:
    """A whole self-contained page: ``body`` (HTML), the data as JSON, the inlined script."""
    tail = ""
    if data is not None:
        tail = (f'<script id="run-data" type="application/json">{_json_script(data)}</script>'
                f"\n<script>{asset(script)}</script>")
    elif script:
        tail = f"<script>{asset(script)}</script>"
    return (f'<!doctype html><html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width,initial-scale=1">'
            f"<title>{html.escape(title)}</title><style>{asset('report.css')}</style></head>"
            f"<body>{body}\n{tail}</body></html>")


def _row(k: str, v: Any) -> str:
    return f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>"


def _camera_item(key: str, value: Any) -> str:
    if key == "max_range_m" and value is None:
        return "no range limit (the paper's eq. 11)"
    if isinstance(value, bool):
        return f"{key} {'yes' if value else 'no'}"
    return f"{key} {value:g}"


def summary_rows(m: dict[str, Any]) -> list[tuple[str, str]]:
    """The headline results of a ``metrics.json`` object, as (label, text) rows."""
    r, gd = m["replan"], m["ground_distance_m"]
    rows = [
        ("planner", m["planner"]),
        ("objective", f"Method {m['objective_method']}"),
        ("time in view", f"{100 * m['fraction_in_view']:.1f} % of {m['duration_s']:.0f} s"),
        ("first acquisition", "never" if m["first_acquisition_s"] is None
         else f"{m['first_acquisition_s']:.1f} s"),
        ("ground-point distance", "-" if gd["median"] is None else
         f"mean {gd['mean']:.1f} m, median {gd['median']:.1f} m"),
        ("replanning", f"{r['count']} calls, median {r['median_ms']:.1f} ms, p95 "
         f"{r['p95_ms']:.1f} ms, max {r['max_ms']:.1f} ms, failures {failures_text(r)}"),
        ("camera", ", ".join(_camera_item(k, v) for k, v in m["camera"].items())),
    ]
    est = m.get("estimation")
    if est and "north_error_m" in est:
        rows.append((f"estimation ({est['kind']})", ", ".join(
            f"{k} {est[k]['mean']:.2f}±{est[k]['std']:.2f}" for k in
            ("north_error_m", "east_error_m", "speed_error_mps", "heading_error_deg"))))
    rea = m.get("reacquisition")
    if rea:
        med = "-" if rea["median_s"] is None else f"{rea['median_s']:.1f} s"
        rows.append(("losses of the target", f"{rea['count']} (median time to reacquire {med})"))
    return rows


def envelope_line(m: dict[str, Any]) -> str:
    bad = {k: v for k, v in m["envelope_violations"].items() if v > 1e-9}
    if not bad:
        return '<p class="ok">Flight envelope respected on every plant step.</p>'
    return ('<p class="bad">Envelope exceeded: ' + html.escape(
        ", ".join(f"{k} by {v:.3g}" for k, v in bad.items())) + "</p>")


def views_html(camera: bool = True) -> str:
    """The slider and the views' boxes (the script fills them)."""
    cam = ""
    if camera:
        cam = ('<div class="view" id="camera-box"><h3>Camera image plane</h3>'
               '<canvas id="camera" class="plot" style="aspect-ratio:4/3"></canvas>'
               '<p class="note">Green circle: the edge of the visibility cone (&mu;/2 about '
               "the optical axis; grey while the target is out of view). Red square: the "
               "target's true projection, with its pixels of the last 5 s; crosses: the "
               "detector's reports of the last 2 s (black used by the filter, orange gated "
               "out, magenta clutter). A red arrow on the edge points to a target outside "
               "the image.</p></div>")
    return (f'{_CONTROLS}<div id="views">'
            '<div class="view"><h3>Top view (north up)</h3>'
            '<canvas id="top" class="plot square"></canvas><p class="note">Trails of the '
            "last 20 s; dashed orange: the planner's predicted path at the replan in force; "
            "x: the optical axis' ground point.</p></div>"
            f"{cam}"
            '<div class="view"><h3>3-D view</h3><canvas id="view3d" class="plot square">'
            "</canvas></div>"
            '<div class="view" id="series-box"><h3>Time series (click or drag to move in '
            'time)</h3><div id="series"></div></div></div>')


def write_report(folder: Path, metrics: dict[str, Any], scenario_yaml: str,
                 description: str = "", run: Run | None = None) -> Path:
    """Write ``report.html`` into ``folder`` (which already holds the figures). With ``run``
    the page carries the interactive views; without, only the tables and figures."""
    from boresight.report_data import run_data

    folder = Path(folder)
    m = metrics
    rows = "".join(_row(k, v) for k, v in summary_rows(m))
    figs = "".join(
        f"<h3>{html.escape(title)}</h3><img src='{name}' alt='{html.escape(title)}'>"
        for name, title in _FIGURES if (folder / name).exists())
    body = (f"<h1>boresight run: {html.escape(m['scenario'])}</h1>"
            f'<p class="lead">{html.escape(description)}</p>'
            f"<table>{rows}</table>{envelope_line(m)}"
            f"{views_html() if run is not None else ''}"
            f"{'<h2>Figures</h2>' + figs if figs else ''}"
            f"<h2>Scenario</h2><details><summary>scenario.yaml</summary>"
            f"<pre>{html.escape(scenario_yaml)}</pre></details>"
            f"<h2>Metrics</h2><details><summary>metrics.json</summary>"
            f"<pre>{html.escape(json.dumps(m, indent=2))}</pre></details>"
            f"<p>boresight {html.escape(m['boresight_version'])}</p>")
    data = run_data(run) if run is not None else None
    path = folder / "report.html"
    path.write_text(page(f"boresight run {m['scenario']}", body, data,
                         "report.js" if data is not None else ""), encoding="utf-8")
    return path
