"""``boresight fly`` and ``boresight vehicle``: the two ends of a MAVLink link.

``fly`` is the on-board side (a companion computer): it connects to an autopilot, plans and
streams attitude setpoints. ``vehicle`` is a simulated vehicle speaking MAVLink as an autopilot
does. Both take a scenario exactly as ``boresight run`` does. Registered in
:mod:`boresight.cli`; heavy packages are imported inside the commands.

Exit status: 0 flown (a flight log / run folder written); 1 the flight could not be flown or
was cut short (no autopilot or companion answered, the link was lost: the log says how far it
got); 2 bad input (a scenario, an option, a connection string, an output folder, pymavlink
missing); 130 interrupted (``vehicle``: nothing written).
"""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path
from typing import Annotated

import typer

__all__ = ["fly", "vehicle"]

MAVLINK_HELP = ("pymavlink connection string, e.g. udpout:127.0.0.1:14560, udpin:0.0.0.0:14540, "
                "tcp:127.0.0.1:5760, /dev/ttyACM0,921600.")


def _fail(msg: str, code: int = 2) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


def _say(who: str):
    return lambda text: typer.echo(f"{who}: {text}", err=True)


def _terminate_as_interrupt() -> None:
    def handler(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, handler)


def _load(scenario: str | None, set_: list[str] | None):
    """The scenario as ``boresight run`` loads it, checked for the link; pymavlink present."""
    from boresight.link.wire import LinkUnavailable, mavlink

    try:
        mavlink()
    except LinkUnavailable as exc:
        _fail(str(exc))
    from boresight.config import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario, set_ or [])
    except ScenarioError as exc:
        _fail(str(exc))
    if sc.estimator.kind == "truth":
        _fail(f"scenario '{sc.name}': estimator.kind truth cannot be flown over a link (it "
              "carries the camera's detections, not the target's true state); use ekf or ukf")
    if sc.planner.belief != "estimate":
        _fail(f"scenario '{sc.name}': planner.belief truth cannot be flown over a link (the "
              "planner flies on the filter's estimate there); use planner.belief estimate")
    return sc


def _setup(sc):
    from boresight.sim.build import build_setup

    try:
        return build_setup(sc)
    except ImportError as exc:  # an optional plant (jsbsim) without its extra
        _fail(f"scenario '{sc.name}': {exc}")


def _prepare(scenario: str | None, set_: list[str] | None, out: Path | None, suffix: str,
             kind: str):
    """The scenario (:func:`_load`), the output folder it will write (default
    ``runs/<name>-<suffix>``, checked before anything flies) and its setup."""
    from boresight.io import OutputFolderError, check_output_dir

    sc = _load(scenario, set_)
    out_dir = out or Path("runs") / f"{sc.name}-{suffix}"
    try:
        check_output_dir(out_dir, kind)
    except OutputFolderError as exc:
        _fail(str(exc))
    return sc, out_dir, _setup(sc)


def _connect(url: str, component: int):
    from boresight.link.wire import LinkUnavailable, connect

    try:
        return connect(url, 1, component)
    except (ValueError, LinkUnavailable) as exc:
        _fail(str(exc))


def fly(
    scenario: Annotated[str | None, typer.Argument(
        help="A scenario YAML file or a built-in name, as for `boresight run`.")] = None,
    url: Annotated[str, typer.Option("--mavlink", help=MAVLINK_HELP)] = "udpout:127.0.0.1:14560",
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="Flight log folder (default: runs/<scenario name>-flight).")] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", "-s", help="Override a setting (repeatable), as for `boresight run`.")] = None,
    autopilot: Annotated[str, typer.Option(
        help="Offboard mode semantics: auto (from the autopilot's HEARTBEAT), px4 (OFFBOARD) "
             "or ardupilot (GUIDED).")] = "auto",
    clock: Annotated[str, typer.Option(
        help="The run's clock: vehicle (the autopilot's boot time, as `boresight vehicle` "
             "keeps it) or start (0 at the first state received).")] = "vehicle",
    min_rate: Annotated[float, typer.Option(
        "--min-rate-hz", min=2.0, max=500.0, help="Setpoints are sent at least this often, "
        "new state or not (and with every state the autopilot reports).")] = 20.0,
    connect_timeout: Annotated[float, typer.Option(
        "--connect-timeout", min=0.1, help="Seconds to wait for the autopilot's heartbeat.")
    ] = 30.0,
    link_timeout: Annotated[float, typer.Option(
        "--link-timeout", min=0.5, help="Seconds of silence from the autopilot that end the "
                                        "flight.")] = 15.0,
    reengage: Annotated[str, typer.Option(
        help="When the autopilot leaves the offboard mode, ask for it again: auto (only after "
             "the link was interrupted, i.e. the autopilot's failsafe took it out; a pilot's "
             "switch on a working link stands), always, or never.")] = "auto",
) -> None:
    """The on-board side: plan on an autopilot's state, stream SET_ATTITUDE_TARGET.

    Connects to the autopilot, plans on its state and the camera's detections and writes a
    flight log."""
    if autopilot not in ("auto", "px4", "ardupilot"):
        _fail(f"--autopilot must be auto, px4 or ardupilot, got {autopilot!r}")
    if reengage not in ("auto", "always", "never"):
        _fail(f"--reengage must be auto, always or never, got {reengage!r}")
    if clock not in ("vehicle", "start"):
        _fail(f"--clock must be vehicle or start, got {clock!r}")
    sc, out_dir, setup = _prepare(scenario, set_, out, "flight", "flight")
    from boresight.link.companion import Companion, CompanionError, FlyOptions
    from boresight.link.flightlog import write_flight_log

    conn = _connect(url, 191)
    say = _say("fly")
    _terminate_as_interrupt()
    opts = FlyOptions(autopilot=autopilot, clock=clock, min_rate_hz=min_rate,
                      connect_timeout_s=connect_timeout, link_timeout_s=link_timeout,
                      reengage=reengage)
    comp = Companion(sc, setup, conn, opts, say)
    try:
        reason = comp.run()
    except CompanionError as exc:
        _fail(f"{exc}; nothing written", code=1)
    except KeyboardInterrupt:
        reason = "interrupted"
    stats = comp.stats()
    try:
        write_flight_log(out_dir, sc.to_yaml(), comp.plans, comp.setpoints, comp.estimates,
                         stats)
    except (OSError, ValueError) as exc:
        _fail(f"the flight log could not be written: {exc}", code=1)
    s = stats["setpoints"]
    rate = "-" if s["rate_hz"] is None else f"{s['rate_hz']:.1f}"
    say(f"{reason}: {s['sent']} setpoints ({rate} Hz), {stats['replans']['count']} replans; "
        f"flight log in {out_dir}")
    if reason == "link lost":
        _fail(f"no message from the autopilot for {link_timeout:g} s; flight log written to "
              f"{out_dir}", code=1)


def vehicle(
    scenario: Annotated[str | None, typer.Argument(
        help="A scenario YAML file or a built-in name, as for `boresight run`.")] = None,
    url: Annotated[str, typer.Option("--mavlink", help=MAVLINK_HELP)] = "udpin:127.0.0.1:14560",
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="Run folder to write (default: runs/<scenario name>-vehicle).")
    ] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", "-s", help="Override a setting (repeatable), as for `boresight run`.")] = None,
    rate: Annotated[float, typer.Option(
        min=0.05, max=50.0, help="Vehicle seconds per wall-clock second (1: real time). Faster "
        "runs see the link's own delays, and the companion's, that many times longer.")] = 1.0,
    loss: Annotated[float, typer.Option(
        min=0.0, max=0.99, help="Drop each message (both ways) with this probability.")] = 0.0,
    latency_ms: Annotated[float, typer.Option(
        "--latency-ms", min=0.0, max=10000.0, help="Deliver each message (both ways) this "
        "much later, in the vehicle's clock.")] = 0.0,
    link_down: Annotated[list[str] | None, typer.Option(
        "--link-down", help="T0:T1: no message either way from T0 to T1 s of run time "
                            "(repeatable).")] = None,
    fault_seed: Annotated[int, typer.Option("--fault-seed", min=0, help="Seed of the message "
                                            "loss.")] = 0,
    autopilot: Annotated[str, typer.Option(
        help="Speak as px4 (OFFBOARD; leaves it on setpoint loss) or ardupilot (GUIDED; takes "
             "setpoints again when they return).")] = "px4",
    quaternion: Annotated[bool, typer.Option(
        "--quaternion", help="Stream ATTITUDE_QUATERNION instead of ATTITUDE.")] = False,
    global_position: Annotated[bool, typer.Option(
        "--global-position", help="Stream GLOBAL_POSITION_INT (with HOME_POSITION) instead of "
                                  "LOCAL_POSITION_NED.")] = False,
    wait: Annotated[float, typer.Option(
        "--wait", min=0.1, help="Wall seconds to wait for a companion to take over.")] = 120.0,
    loiter_radius: Annotated[float, typer.Option(
        "--loiter-radius", min=20.0, max=2000.0, help="Radius of the failsafe loiter [m].")
    ] = 80.0,
    figures: Annotated[bool, typer.Option(
        "--figures/--no-figures", help="Write PNG figures into the run folder.")] = True,
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print only the metrics object (JSON) on stdout.")] = False,
) -> None:
    """A simulated vehicle behind a MAVLink link: the scenario's world in real time.

    It runs at real time (or --rate times it), flies the setpoints it is sent and writes the
    run folder at the end."""
    if autopilot not in ("px4", "ardupilot"):
        _fail(f"--autopilot must be px4 or ardupilot, got {autopilot!r}")
    from boresight.link.faults import LinkFaults, parse_window

    try:
        faults = LinkFaults(loss=loss, latency_s=latency_ms * 1e-3,
                            down=tuple(parse_window(w) for w in link_down or []),
                            seed=fault_seed)
    except ValueError as exc:
        _fail(str(exc))
    sc, out_dir, setup = _prepare(scenario, set_, out, "vehicle", "run")
    from boresight.io import OutputFolderError, write_run
    from boresight.link.flightlog import write_link_json
    from boresight.link.vehicle import VehicleError, VehicleOptions, fly_vehicle
    from boresight.metrics import compute_metrics

    conn = _connect(url, 1)
    _terminate_as_interrupt()
    opts = VehicleOptions(rate=rate, faults=faults, autopilot=autopilot, quaternion=quaternion,
                          global_position=global_position, wait_s=wait,
                          loiter_radius_m=loiter_radius)
    try:
        run, stats = fly_vehicle(sc, setup, conn, opts, _say("vehicle"))
        metrics = compute_metrics(run)

        def extra(r, folder):
            write_link_json(folder / "link.json", stats)
            if not figures:
                return []
            from boresight.plots import run_figures

            return run_figures(r, folder)

        write_run(out_dir, run, metrics, sc.to_yaml(), extra)
    except KeyboardInterrupt:
        _fail("interrupted, nothing written", code=130)
    except VehicleError as exc:
        _fail(f"{exc}; nothing written", code=1)
    except OutputFolderError as exc:
        _fail(str(exc))
    except (OSError, ValueError, FloatingPointError) as exc:
        _fail(f"vehicle run '{sc.name}' failed, nothing written: {exc}", code=1)
    if as_json:
        sys.stdout.write(json.dumps(metrics, indent=2) + "\n")
        return
    fs = stats["failsafe"]
    typer.echo(f"vehicle: in view {100 * metrics['fraction_in_view']:.1f} % of "
               f"{metrics['duration_s']:.0f} s, on setpoints "
               f"{100 * stats['offboard_fraction']:.1f} %, {len(fs)} failsafe(s); "
               f"written to {out_dir}", err=True)
