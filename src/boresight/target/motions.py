"""Target motions: analytic trajectories of the paper §VI target model.

All motions live in the NED frame with headings from north toward east; velocities are
``speed * (cos(heading), sin(heading))``. The target moves in a horizontal plane at a
constant ``down`` (default ``0.0``, the ground plane). Every motion is defined for all real
times, including ``t < 0``, by the same formulas.

:class:`RandomAgile` and :class:`RecordedTrack` live in their own modules and are
re-exported here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from boresight.target.agile import RandomAgile
from boresight.target.model import wrap_angle
from boresight.target.recorded import RecordedTrack, TrackFileError
from boresight.target.state import (
    FloatArray,
    TargetMotion,
    TargetState,
    TargetTrack,
    as_times,
    check_finite,
)

__all__ = [
    "ConstantTurn",
    "RandomAgile",
    "RecordedTrack",
    "Sinusoid",
    "StopAndGo",
    "Straight",
    "TargetMotion",
    "TargetState",
    "TargetTrack",
    "TrackFileError",
]


def _check_speed(speed: float) -> None:
    if speed < 0.0:
        raise ValueError(f"speed must be >= 0, got {speed!r}")


class Straight(TargetMotion):
    """Constant-velocity straight line (``u1 = u2 = 0``).

    Parameters
    ----------
    north0, east0 : float
        Position at ``t = 0`` [m].
    speed : float
        Speed [m/s], ``>= 0``.
    heading : float
        Heading [rad] from north toward east.
    down : float, optional
        Constant down coordinate [m]; ``0.0`` is the ground plane.
    """

    def __init__(
        self, north0: float, east0: float, speed: float, heading: float, down: float = 0.0
    ) -> None:
        check_finite(north0=north0, east0=east0, speed=speed, heading=heading, down=down)
        _check_speed(speed)
        self.north0 = float(north0)
        self.east0 = float(east0)
        self.speed = float(speed)
        self.heading = float(wrap_angle(heading))
        self.down = float(down)

    def states(self, t: ArrayLike) -> TargetTrack:
        """Target states at the times ``t`` (see :meth:`TargetMotion.states`)."""
        t = as_times(t)
        return TargetTrack(
            t=t,
            north=self.north0 + self.speed * np.cos(self.heading) * t,
            east=self.east0 + self.speed * np.sin(self.heading) * t,
            down=np.full_like(t, self.down),
            speed=np.full_like(t, self.speed),
            heading=np.full_like(t, self.heading),
        )


class Sinusoid(TargetMotion):
    """Weaving motion: constant along-track rate plus a sinusoidal cross-track offset.

    The position is ``p0 + speed*t*f + amplitude*sin(2*pi*t/period)*r`` with
    ``f = (cos heading, sin heading)`` and ``r = (-sin heading, cos heading)`` the unit vector
    to the right of ``heading``. The reported speed and heading are the magnitude and
    direction of the true instantaneous velocity, so they vary along the path.

    Parameters
    ----------
    north0, east0 : float
        Position at ``t = 0`` [m] (the cross-track offset is zero there).
    speed : float
        Along-track rate [m/s], ``>= 0`` (the true speed is at least this).
    heading : float
        Mean direction of travel [rad].
    amplitude : float
        Cross-track amplitude [m]; positive starts the weave to the right.
    period : float
        Weave period [s], ``> 0``.
    down : float, optional
        Constant down coordinate [m].
    """

    def __init__(
        self,
        north0: float,
        east0: float,
        speed: float,
        heading: float,
        amplitude: float,
        period: float,
        down: float = 0.0,
    ) -> None:
        check_finite(
            north0=north0, east0=east0, speed=speed, heading=heading,
            amplitude=amplitude, period=period, down=down,
        )
        _check_speed(speed)
        if period <= 0.0:
            raise ValueError(f"period must be > 0, got {period!r}")
        self.north0 = float(north0)
        self.east0 = float(east0)
        self.speed = float(speed)
        self.heading = float(wrap_angle(heading))
        self.amplitude = float(amplitude)
        self.period = float(period)
        self.down = float(down)

    def cross_track(self, t: ArrayLike) -> FloatArray:
        """Signed cross-track offset [m] (positive to the right of ``heading``) at ``t``."""
        t = as_times(t)
        return self.amplitude * np.sin(2.0 * np.pi * t / self.period)

    def states(self, t: ArrayLike) -> TargetTrack:
        """Target states at the times ``t`` (see :meth:`TargetMotion.states`)."""
        t = as_times(t)
        w = 2.0 * np.pi / self.period
        along = self.speed * t
        cross = self.amplitude * np.sin(w * t)
        cross_rate = self.amplitude * w * np.cos(w * t)
        c, s = np.cos(self.heading), np.sin(self.heading)
        return TargetTrack(
            t=t,
            north=self.north0 + along * c - cross * s,
            east=self.east0 + along * s + cross * c,
            down=np.full_like(t, self.down),
            speed=np.hypot(self.speed, cross_rate),
            heading=wrap_angle(self.heading + np.arctan2(cross_rate, self.speed)),
        )


class ConstantTurn(TargetMotion):
    """Circular arc at constant speed and turn rate (``u1 = 0``, ``u2 = turn_rate``).

    Uses the exact arc ``p(t) = p0 + speed*t*sinc(w*t/2)*(cos, sin)(heading + w*t/2)``,
    which is numerically exact for any ``turn_rate`` and reduces to :class:`Straight` as
    ``turn_rate -> 0``. The turn radius is ``speed / |turn_rate|``; positive ``turn_rate``
    turns right (clockwise seen from above).

    Parameters
    ----------
    north0, east0 : float
        Position at ``t = 0`` [m].
    speed : float
        Speed [m/s], ``>= 0``.
    heading : float
        Heading at ``t = 0`` [rad].
    turn_rate : float
        Heading rate [rad/s].
    down : float, optional
        Constant down coordinate [m].
    """

    def __init__(
        self,
        north0: float,
        east0: float,
        speed: float,
        heading: float,
        turn_rate: float,
        down: float = 0.0,
    ) -> None:
        check_finite(
            north0=north0, east0=east0, speed=speed, heading=heading,
            turn_rate=turn_rate, down=down,
        )
        _check_speed(speed)
        self.north0 = float(north0)
        self.east0 = float(east0)
        self.speed = float(speed)
        self.heading = float(wrap_angle(heading))
        self.turn_rate = float(turn_rate)
        self.down = float(down)

    @property
    def radius(self) -> float:
        """Turn radius ``speed / |turn_rate|`` [m] (``inf`` for a straight line)."""
        return self.speed / abs(self.turn_rate) if self.turn_rate != 0.0 else float("inf")

    def states(self, t: ArrayLike) -> TargetTrack:
        """Target states at the times ``t`` (see :meth:`TargetMotion.states`)."""
        t = as_times(t)
        half = 0.5 * self.turn_rate * t
        chord = self.speed * t * np.sinc(half / np.pi)  # np.sinc(x) = sin(pi x)/(pi x)
        mid = self.heading + half
        return TargetTrack(
            t=t,
            north=self.north0 + chord * np.cos(mid),
            east=self.east0 + chord * np.sin(mid),
            down=np.full_like(t, self.down),
            speed=np.full_like(t, self.speed),
            heading=wrap_angle(self.heading + self.turn_rate * t),
        )


class StopAndGo(TargetMotion):
    """Periodic stop-and-go driving along a fixed heading with a trapezoidal speed profile.

    One cycle, starting at ``t = 0`` at full speed, is:

    1. cruise at ``speed`` for ``go_s`` seconds;
    2. brake at ``accel`` to a standstill (``speed / accel`` seconds);
    3. stand still for ``stop_s`` seconds (speed exactly 0, position constant);
    4. accelerate at ``accel`` back to ``speed`` (``speed / accel`` seconds).

    The ramps are therefore in addition to ``go_s`` and ``stop_s``, and the cycle period is
    ``go_s + stop_s + 2 * speed / accel``. The distance travelled is the exact integral of the
    speed profile; the profile repeats for all times, also ``t < 0``.

    Parameters
    ----------
    north0, east0 : float
        Position at ``t = 0`` [m].
    speed : float
        Cruise speed [m/s], ``>= 0``.
    heading : float
        Constant heading [rad].
    go_s : float
        Cruise time per cycle [s], ``>= 0``.
    stop_s : float
        Standstill time per cycle [s], ``>= 0``.
    accel : float, optional
        Magnitude of the acceleration and deceleration [m/s^2], ``> 0``.
    down : float, optional
        Constant down coordinate [m].
    """

    def __init__(
        self,
        north0: float,
        east0: float,
        speed: float,
        heading: float,
        go_s: float,
        stop_s: float,
        accel: float = 1.0,
        down: float = 0.0,
    ) -> None:
        check_finite(
            north0=north0, east0=east0, speed=speed, heading=heading,
            go_s=go_s, stop_s=stop_s, accel=accel, down=down,
        )
        _check_speed(speed)
        if go_s < 0.0 or stop_s < 0.0:
            raise ValueError(f"go_s and stop_s must be >= 0, got {go_s!r} and {stop_s!r}")
        if accel <= 0.0:
            raise ValueError(f"accel must be > 0, got {accel!r}")
        self.north0 = float(north0)
        self.east0 = float(east0)
        self.speed = float(speed)
        self.heading = float(wrap_angle(heading))
        self.go_s = float(go_s)
        self.stop_s = float(stop_s)
        self.accel = float(accel)
        self.down = float(down)
        if self.period <= 0.0:
            raise ValueError("the cycle period go_s + stop_s + 2*speed/accel must be > 0")

    @property
    def ramp_s(self) -> float:
        """Duration of one braking or accelerating ramp, ``speed / accel`` [s]."""
        return self.speed / self.accel

    @property
    def period(self) -> float:
        """Cycle period ``go_s + stop_s + 2 * speed / accel`` [s]."""
        return self.go_s + self.stop_s + 2.0 * self.ramp_s

    @property
    def stop_window(self) -> tuple[float, float]:
        """Start and end [s] of the standstill within the first cycle ``[0, period)``."""
        start = self.go_s + self.ramp_s
        return start, start + self.stop_s

    def _profile(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Distance travelled since ``t = 0`` and speed, both at the times ``t``."""
        v, a, ramp = self.speed, self.accel, self.ramp_s
        t1 = self.go_s  # braking starts
        t2 = t1 + ramp  # standstill starts
        t3 = t2 + self.stop_s  # accelerating starts
        cycles = np.floor(t / self.period)
        tau = t - cycles * self.period
        brake = np.clip(tau - t1, 0.0, ramp)
        launch = np.clip(tau - t3, 0.0, ramp)
        cruise = np.minimum(tau, t1)
        dist = v * cruise + (v * brake - 0.5 * a * brake**2) + 0.5 * a * launch**2
        speed = np.where(
            tau < t1, v, np.where(tau < t2, v - a * brake, np.where(tau < t3, 0.0, a * launch))
        )
        cycle_dist = v * self.go_s + v * ramp  # = v*go_s + v^2/a
        return cycles * cycle_dist + dist, np.clip(speed, 0.0, v)

    def states(self, t: ArrayLike) -> TargetTrack:
        """Target states at the times ``t`` (see :meth:`TargetMotion.states`)."""
        t = as_times(t)
        dist, speed = self._profile(t)
        return TargetTrack(
            t=t,
            north=self.north0 + dist * np.cos(self.heading),
            east=self.east0 + dist * np.sin(self.heading),
            down=np.full_like(t, self.down),
            speed=speed,
            heading=np.full_like(t, self.heading),
        )

