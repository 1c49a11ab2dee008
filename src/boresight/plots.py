"""Figures in the style of the paper's Figs. 6 and 8: 3-D view, top view with the target track
and the optical axis' ground points, xi(t) against mu/2, roll(t), ground-point distance(t)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from boresight.sim.record import Run

__all__ = ["run_figures", "save_png"]

UAV, TARGET, GROUND = "tab:blue", "tab:red", "k"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig, path: Path, dpi: int) -> None:
    """``fig.savefig`` as PNG with zlib level 3 instead of 6: the same pixels, ~2 % larger
    files, a third less time encoding (measured on a run's six figures: 1.5-2.1 s -> 1.3-1.4 s
    for all of them)."""
    fig.savefig(path, dpi=dpi, pil_kwargs={"compress_level": 3})


def _shade_in_view(ax, run: Run) -> None:
    vis = run.visible.astype(int)
    edges = np.flatnonzero(np.diff(np.r_[0, vis, 0]))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(run.t[a], run.t[min(b, len(run.t) - 1)], color="tab:green", alpha=0.12, lw=0)


def _ax_3d(ax, run: Run) -> None:
    x, tg = run.x, run.target
    ax.plot(x[:, 1], x[:, 0], -x[:, 2], color=UAV, lw=1.2, label="UAV")
    ax.plot(tg[:, 1], tg[:, 0], -tg[:, 2], color=TARGET, lw=1.5, label="target")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_zlabel("altitude [m]")
    span = [np.ptp(np.r_[x[:, 1], tg[:, 1]]), np.ptp(np.r_[x[:, 0], tg[:, 0]]),
            np.ptp(np.r_[-x[:, 2], 0.0])]
    big = max(max(span), 1.0)
    ax.set_box_aspect([max(s_, 0.15 * big) for s_ in span])
    ax.set_title("(a) 3-D view")
    ax.legend(loc="upper left", fontsize=8)


def _ax_top(ax, run: Run) -> None:
    x, tg, gp = run.x, run.target, run.ground
    step = max(1, int(round(0.5 / run.info.dt)))
    reach = np.hypot(gp[::step, 0] - x[::step, 0], gp[::step, 1] - x[::step, 1])
    ok = np.isfinite(gp[::step, 0]) & (reach < run.info.camera.max_range)
    ax.plot(gp[::step, 1][ok], gp[::step, 0][ok], "x", color=GROUND, ms=3, alpha=0.6,
            label="optical-axis ground point")
    ax.plot(x[:, 1], x[:, 0], color=UAV, lw=1.2, label="UAV")
    ax.plot(tg[:, 1], tg[:, 0], color=TARGET, lw=1.8, label="target")
    ax.plot(x[0, 1], x[0, 0], "o", color=UAV, ms=5)
    ax.plot(tg[0, 1], tg[0, 0], "o", color=TARGET, ms=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title("(b) top view")
    ax.legend(loc="best", fontsize=8)


def _ax_distance(ax, run: Run) -> None:
    ax.plot(run.t, run.ground_distance, color=GROUND, lw=1.0)
    _shade_in_view(ax, run)
    finite = run.ground_distance[np.isfinite(run.ground_distance)]
    if finite.size:
        ax.set_ylim(0, min(float(finite.max()), 2 * run.info.camera.max_range) * 1.05)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|p_t - p_l| [m]")
    ax.set_title("(c) target to ground-point distance (green: in view)")


def _ax_xi(ax, run: Run) -> None:
    half = np.rad2deg(run.info.camera.fov / 2.0)
    ax.plot(run.t, np.rad2deg(run.xi), color=UAV, lw=1.0, label="xi")
    ax.axhline(half, color=TARGET, lw=1.2, label="mu/2")
    _shade_in_view(ax, run)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("xi [deg]")
    ax.set_title(f"xi(t): in view {100 * run.visible.mean():.1f} % of {run.t[-1]:.0f} s")
    ax.legend(loc="upper right", fontsize=8)


def _ax_roll(ax, run: Run) -> None:
    lim = np.rad2deg(run.info.envelope.roll_max)
    ax.plot(run.t, np.rad2deg(run.x[:, 6]), color=UAV, lw=1.0)
    ax.axhline(lim, color="0.5", ls="--", lw=0.8)
    ax.axhline(-lim, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("roll [deg]")
    ax.set_title("(d) roll angle")


def _ax_altitude(ax, run: Run) -> None:
    ax.plot(run.t, -run.x[:, 2], color=UAV, lw=1.0, label="altitude [m]")
    ax.plot(run.t, np.linalg.norm(run.x[:, 3:6], axis=1) * 5, color="tab:orange", lw=1.0,
            label="airspeed x5 [m/s]")
    ax.set_xlabel("time [s]")
    ax.set_title("altitude and airspeed")
    ax.legend(loc="best", fontsize=8)


_PANELS = {
    "trajectory_3d": (_ax_3d, "3d"),
    "top_view": (_ax_top, None),
    "ground_distance": (_ax_distance, None),
    "xi": (_ax_xi, None),
    "roll": (_ax_roll, None),
}


def run_figures(run: Run, folder: Path) -> list[Path]:
    """Write one PNG per panel plus ``overview.png`` into ``folder``; return the paths."""
    plt = _plt()
    folder = Path(folder)
    paths = []
    for name, (draw, proj) in _PANELS.items():
        fig = plt.figure(figsize=(6.4, 4.8))
        ax = fig.add_subplot(111, projection=proj)
        draw(ax, run)
        fig.tight_layout()
        p = folder / f"{name}.png"
        save_png(fig, p, 110)
        plt.close(fig)
        paths.append(p)
    fig = plt.figure(figsize=(15, 8.5))
    layout = [("trajectory_3d", 1), ("top_view", 2), ("xi", 3), ("ground_distance", 4),
              ("roll", 5)]
    for name, i in layout:
        draw, proj = _PANELS[name]
        draw(fig.add_subplot(2, 3, i, projection=proj), run)
    _ax_altitude(fig.add_subplot(2, 3, 6), run)
    fig.suptitle(f"boresight run '{run.info.name}' — planner {run.info.planner}, "
                 f"camera el {np.rad2deg(run.info.camera.mount.elevation):.0f}° "
                 f"az {np.rad2deg(run.info.camera.mount.azimuth):.0f}°, in view "
                 f"{100 * run.visible.mean():.1f} %")
    fig.tight_layout()
    p = folder / "overview.png"
    save_png(fig, p, 90)
    plt.close(fig)
    paths.append(p)
    return paths
