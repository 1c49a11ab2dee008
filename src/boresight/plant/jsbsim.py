"""An aircraft of the JSBSim flight-dynamics engine (the ``jsbsim`` extra) as a plant: JSBSim
flies it -- its own aerodynamic tables, engine and propeller, flight controls, mass and
integration -- and boresight reads it through the 12-state convention of
:mod:`boresight.aircraft`.

* **Stepping.** JSBSim runs at its own rate (``rate_hz``, 120 Hz by default) a whole number of
  times per plant step: ``ceil(dt * rate_hz)`` steps of ``dt / n`` (3 x 6.67 ms for 0.02 s).
  The surface and throttle commands and the wind are held over the plant step.
* **Commands.** The inner loop's surfaces [rad] become JSBSim's normalised commands
  (``fcs/elevator-cmd-norm`` = elevator / its deflection at +1, ...); the throttle is
  ``fcs/throttle-cmd-norm``. The signs agree with Beard & McLain's (positive elevator pitches
  the nose down, positive aileron rolls right wing down, positive rudder yaws the nose left).
  ``delta`` is what the flight controls made of them (``fcs/elevator-pos-rad``, ...).
* **Wind** is ``atmosphere/wind-{north,east,down}-fps``: the velocity of the air, the same
  convention as :func:`boresight.aircraft.air_relative`.
* **State.** NED position relative to an origin on the ellipsoid (``origin_deg``, the ground
  at 0 m): north and east along the meridian and the parallel (WGS-84 radii of curvature at
  the origin), down = -(height above the ellipsoid). Body velocity relative to the ground,
  Euler angles (yaw unwrapped to stay continuous), body rates relative to the earth.
* **Start.** Straight and level at the requested airspeed, heading, position and altitude,
  trimmed by JSBSim (``do_trim(1)``: throttle, elevator, ailerons, rudder, pitch), the engine
  running; the fuel is frozen so the mass stays the planner's. :meth:`reset` loads the
  aircraft afresh and trims again, so a run is the same each time it is flown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from boresight.aircraft import gravity_body, ground_relative, rigid_body_derivative
from boresight.plant.jsbsim_airframe import (
    FT,
    FT_LBF,
    KG_M3_PER_SLUG_FT3,
    LBF,
    aircraft_file,
    mass_properties,
)

__all__ = ["JSBSimPlant", "JSBSimTrim", "Surfaces"]

_A, _E2 = 6378137.0, 6.69437999014e-3          # WGS-84 semi-major axis [m], eccentricity^2
_CMD = ("fcs/elevator-cmd-norm", "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
        "fcs/throttle-cmd-norm")
_POS = ("fcs/elevator-pos-rad", "fcs/left-aileron-pos-rad", "fcs/rudder-pos-rad",
        "fcs/throttle-pos-norm")
_TRIM = ("fcs/pitch-trim-cmd-norm", "fcs/roll-trim-cmd-norm", "fcs/yaw-trim-cmd-norm")
_WIND = ("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")
_FORCES = ("forces/fbx-total-lbs", "forces/fby-total-lbs", "forces/fbz-total-lbs")
_MOMENTS = ("moments/l-total-lbsft", "moments/m-total-lbsft", "moments/n-total-lbsft")
_LOGGER = None


def _quiet_jsbsim():
    """JSBSim's messages (start-up banner, trim reports) kept off stdout."""
    global _LOGGER
    import jsbsim

    if _LOGGER is None:
        class Quiet(jsbsim.FGLogger):
            """Drops every record (JSBSim calls these in turn for each one)."""

            def set_level(self, level):
                return None

            def file_location(self, filename, line):
                return None

            def message(self, message):
                return None

            def format(self, format):
                return None

            def flush(self):
                return None

        _LOGGER = Quiet()
        jsbsim.set_logger(_LOGGER)
    return jsbsim


@dataclass(frozen=True)
class Surfaces:
    """The flight controls' deflection at full command [rad]: elevator, aileron, rudder."""

    max_deflection: tuple[float, float, float]


@dataclass(frozen=True)
class JSBSimTrim:
    """A trim point: airspeed [m/s], angle of attack [rad], elevator [rad], throttle [0, 1],
    lift and thrust [N], the 12-state and the surfaces ``delta`` (elevator, aileron, rudder,
    throttle)."""

    airspeed: float
    alpha: float
    elevator: float
    throttle: float
    lift: float
    thrust: float
    state: np.ndarray = field(repr=False)
    delta: np.ndarray = field(repr=False)


class JSBSimPlant:
    """A JSBSim aircraft flown by surfaces (see the module doc); ``params`` are its mass and
    inertia from its XML (:func:`~boresight.plant.jsbsim_airframe.mass_properties`).

    The flight's state lives in JSBSim: :meth:`step` takes the previous 12-state only to keep
    the yaw continuous. Trims and :meth:`evaluate` use a second FDM, so designing never
    disturbs a flight."""

    commands = "surfaces"

    def __init__(self, aircraft: str = "J3Cub", origin_deg: tuple[float, float] = (47.0, 8.0),
                 rate_hz: float = 120.0) -> None:
        self.jsbsim = _quiet_jsbsim()
        self.root = self.jsbsim.get_default_root_dir()
        path = aircraft_file(aircraft, Path(self.root))
        if path is None:
            raise KeyError(aircraft)
        self.aircraft, self.name, self.rate_hz = aircraft, f"jsbsim-{aircraft}", rate_hz
        self.params = mass_properties(path)
        self.lat0, self.lon0 = (math.radians(a) for a in origin_deg)
        s = math.sin(self.lat0) ** 2
        self._m0 = _A * (1.0 - _E2) / (1.0 - _E2 * s) ** 1.5        # meridian radius
        self._n0 = _A / math.sqrt(1.0 - _E2 * s) * math.cos(self.lat0)  # parallel radius
        self._start = np.array([0.0, 0.0, -100.0, 25.0, 0, 0, 0, 0, 0.0, 0, 0, 0])
        self._wind0: np.ndarray | None = None
        self._design = self._load()
        self.wing_area = self._design["metrics/Sw-sqft"] * FT * FT
        self.actuators = Surfaces(tuple(self._full_deflection(i) for i in range(3)))
        self.lift: tuple[float, float] | None = None
        self._fdm, self._dt, self._n = None, None, 1
        self.delta = np.zeros(4)

    # --- the FDM -------------------------------------------------------------------------
    def _load(self):
        fdm = self.jsbsim.FGFDMExec(self.root)
        fdm.set_debug_level(0)
        if not fdm.load_model(self.aircraft):
            raise KeyError(self.aircraft)
        fdm["propulsion/fuel_freeze"] = 1
        fdm["ic/terrain-elevation-ft"] = 0.0
        return fdm

    def _full_deflection(self, i: int) -> float:
        fdm = self._design
        self._set_ic(fdm, self._start)
        out = []
        for sign in (1.0, -1.0):
            fdm[_CMD[i]] = sign
            fdm.run_ic()
            out.append(abs(fdm[_POS[i]]))
        fdm[_CMD[i]] = 0.0
        return float(min(out))

    def _set_ic(self, fdm, x: np.ndarray) -> None:
        fdm["ic/lat-geod-rad"] = self.lat0 + x[0] / self._m0
        fdm["ic/long-gc-rad"] = self.lon0 + x[1] / self._n0
        fdm["ic/h-sl-ft"] = -x[2] / FT
        for name, value in zip(("phi-rad", "theta-rad", "psi-true-rad"), x[6:9], strict=True):
            fdm[f"ic/{name}"] = float(value)
        for name, value in zip("uvw", x[3:6], strict=True):
            fdm[f"ic/{name}-fps"] = float(value) / FT
        for name, value in zip("pqr", x[9:12], strict=True):
            fdm[f"ic/{name}-rad_sec"] = float(value)

    def _set_commands(self, fdm, delta: np.ndarray) -> None:
        lim = self.actuators.max_deflection
        for i in range(3):
            fdm[_CMD[i]] = float(np.clip(delta[i] / lim[i], -1.0, 1.0))
        fdm[_CMD[3]] = float(np.clip(delta[3], 0.0, 1.0))

    def _read_state(self, fdm, psi_ref: float | None = None) -> np.ndarray:
        psi = fdm["attitude/psi-rad"]
        if psi_ref is not None:      # unwrapped: continuous with the previous yaw
            psi = psi_ref + (psi - psi_ref + math.pi) % (2.0 * math.pi) - math.pi
        return np.array([
            (fdm["position/lat-geod-rad"] - self.lat0) * self._m0,
            (fdm["position/long-gc-rad"] - self.lon0) * self._n0,
            -fdm["position/h-sl-ft"] * FT,
            fdm["velocities/u-fps"] * FT, fdm["velocities/v-fps"] * FT,
            fdm["velocities/w-fps"] * FT,
            fdm["attitude/phi-rad"], fdm["attitude/theta-rad"], psi,
            fdm["velocities/p-rad_sec"], fdm["velocities/q-rad_sec"],
            fdm["velocities/r-rad_sec"]])

    @staticmethod
    def _read_delta(fdm) -> np.ndarray:
        return np.array([fdm[p] for p in _POS])

    @staticmethod
    def _read_forces(fdm) -> np.ndarray:
        return np.r_[[fdm[p] * LBF for p in _FORCES], [fdm[p] * FT_LBF for p in _MOMENTS]]

    def _trim(self, fdm, x: np.ndarray, gamma: float, wind_ned: np.ndarray | None = None) -> bool:
        """Trim ``fdm`` straight and level (or climbing at ``gamma``) at the airspeed, heading,
        position and altitude of ``x``; the trim is folded into the commands. In a steady
        horizontal ``wind_ned`` [m/s] (level only) the airspeed is relative to that air mass:
        JSBSim's initial wind is set first, then the inertial body velocity that flies the
        airspeed along the nose in it (setting the angles instead would turn the heading)."""
        level = np.r_[x[0:3], float(np.linalg.norm(x[3:6])), 0, 0, 0, 0, x[8], 0, 0, 0]
        if wind_ned is None or not np.any(wind_ned[:2]):
            self._set_ic(fdm, level)
            fdm["ic/alpha-rad"], fdm["ic/beta-rad"], fdm["ic/gamma-rad"] = 0.0, 0.0, gamma
            for name in _WIND:
                fdm[name] = 0.0
        else:
            wn, we = float(wind_ned[0]), float(wind_ned[1])
            fdm["ic/vw-mag-fps"] = math.hypot(wn, we) / FT
            fdm["ic/vw-dir-deg"] = math.degrees(math.atan2(we, wn))   # the way it blows
            self._set_ic(fdm, ground_relative(level, np.array([wn, we, 0.0])))
        fdm.run_ic()
        fdm["propulsion/set-running"] = -1
        fdm["fcs/mixture-cmd-norm"] = 1.0
        fdm["propulsion/magneto_cmd"] = 3
        fdm[_CMD[3]] = 0.5
        try:
            fdm.do_trim(1)
        except self.jsbsim.TrimFailureError:
            return False
        for trim_cmd, cmd in zip(_TRIM, _CMD[:3], strict=True):   # one command per surface
            fdm[cmd] = float(np.clip(fdm[cmd] + fdm[trim_cmd], -1.0, 1.0))
            fdm[trim_cmd] = 0.0
        return True

    # --- trims and the airframe's response (design time, on a separate FDM) --------------
    def trim(self, airspeed: float, altitude: float, gamma: float = 0.0) -> JSBSimTrim | None:
        """The wings-level trim at ``airspeed`` [m/s] and ``altitude`` [m] on a climb angle
        ``gamma`` [rad] in still air (None: JSBSim cannot trim there)."""
        fdm = self._design
        if not self._trim(fdm, np.r_[0, 0, -altitude, airspeed, 0, 0, 0, 0, 0, 0, 0, 0], gamma):
            return None
        d = self._read_delta(fdm)
        return JSBSimTrim(airspeed=airspeed, alpha=fdm["aero/alpha-rad"], elevator=d[0],
                          throttle=d[3], lift=fdm["forces/fwz-aero-lbs"] * LBF,
                          thrust=fdm["forces/fbx-prop-lbs"] * LBF,
                          state=self._read_state(fdm), delta=d)

    def evaluate(self, x: np.ndarray, delta: np.ndarray) -> dict[str, float | np.ndarray]:
        """JSBSim's forces at the state ``x`` with the surfaces ``delta``, in still air and at
        the engine speed of the last trim: the non-gravitational body forces and moments
        ``f`` [N, N m], ``lift`` [N], dynamic pressure ``qbar`` [Pa] and density ``rho``. The
        angle-of-attack rate is made consistent with the state's own derivative."""
        fdm = self._design
        self._set_ic(fdm, x)
        self._set_commands(fdm, delta)
        for _ in range(4):          # alpha-dot from the accelerations it helps to set
            fdm.run_ic()
        return {"f": self._read_forces(fdm), "lift": fdm["forces/fwz-aero-lbs"] * LBF,
                "qbar": fdm["aero/qbar-psf"] * LBF / FT**2,
                "rho": fdm["atmosphere/rho-slugs_ft3"] * KG_M3_PER_SLUG_FT3}

    def derivative(self, x: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """Eqs. 1-4 with JSBSim's forces and moments (:meth:`evaluate`) and gravity."""
        f = self.evaluate(x, delta)["f"]
        g = gravity_body(x[6], x[7], self.params.mass, self.params.gravity)
        return rigid_body_derivative(x, f[:3] + g, f[3:], self.params)

    def lift_curve(self) -> tuple[float, float]:
        """``(k0, k1)`` of lift = ``(k0 + k1 alpha) Va^2``, fitted to the design trims."""
        if self.lift is None:
            raise RuntimeError("the lift curve is fitted when the inner loop is designed")
        return self.lift

    # --- flying --------------------------------------------------------------------------
    def start(self, x0: np.ndarray, wind_ned: np.ndarray | None = None) -> np.ndarray:
        """Fly from the position, altitude, airspeed and heading of ``x0`` (trimmed level in
        the steady ``wind_ned`` [m/s], None: still air); the trimmed 12-state."""
        self._start = np.array(x0, dtype=float)
        self._wind0 = None if wind_ned is None else np.array(wind_ned, dtype=float)
        self.reset()
        return self._read_state(self._fdm, psi_ref=float(self._start[8]))

    def reset(self) -> None:
        self._fdm, self._dt = self._load(), None
        if not self._trim(self._fdm, self._start, 0.0, self._wind0):
            raise ValueError(f"JSBSim cannot trim the {self.aircraft} level at "
                             f"{np.linalg.norm(self._start[3:6]):.1f} m/s")
        self.delta = self._read_delta(self._fdm)

    def step(self, x: np.ndarray, command: np.ndarray, wind_ned: np.ndarray,
             dt: float) -> np.ndarray:
        fdm = self._fdm
        if dt != self._dt:
            self._n = max(1, math.ceil(dt * self.rate_hz - 1e-9))
            self._dt = dt
            fdm.set_dt(dt / self._n)
        self._set_commands(fdm, np.asarray(command, dtype=float))
        for name, value in zip(_WIND, wind_ned, strict=True):
            fdm[name] = float(value) / FT
        for _ in range(self._n):
            fdm.run()
        self.delta = self._read_delta(fdm)
        return self._read_state(fdm, psi_ref=float(x[8]))

    def forces(self, x: np.ndarray, wind_ned: np.ndarray) -> np.ndarray:
        """The non-gravitational body forces and moments of JSBSim's last step (the run
        record; ``x`` and the wind are JSBSim's own)."""
        return self._read_forces(self._fdm)
