"""MAVLink on the wire: loading pymavlink (MAVLink 2), the attitude quaternion, the
SET_ATTITUDE_TARGET setpoint and its type_mask, the camera's normalised image point, and the
local tangent plane about home.

Conventions (MAVLink common message set):

* ``q = (w, x, y, z)`` rotates body axes into NED (``R(q) = R_bv``, the 3-2-1 yaw-pitch-roll
  sequence of Sun & Pack eq. 7); angles in radians, body rates in rad/s about the body axes;
* SET_ATTITUDE_TARGET ``type_mask``: a *set* bit means "ignore this field": bit 0 body roll
  rate, bit 1 body pitch rate, bit 2 body yaw rate, bit 6 throttle, bit 7 attitude;
  ``thrust`` is normalised to 0 .. 1;
* CAMERA_TRACKING_IMAGE_STATUS ``point_x``, ``point_y``: the tracked point normalised by the
  image width and height (0 left / top, 1 right / bottom), NaN when nothing is tracked.
"""

from __future__ import annotations

import ipaddress
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["DIALECT", "LinkUnavailable", "mavlink", "connect", "IGNORE_ROLL_RATE",
           "IGNORE_PITCH_RATE", "IGNORE_YAW_RATE", "IGNORE_RATES", "IGNORE_THROTTLE",
           "IGNORE_ATTITUDE", "euler_to_quaternion", "quaternion_to_euler", "AttitudeTarget",
           "attitude_target_msg", "read_attitude_target", "detection_msg", "read_detection",
           "Home", "EARTH_RADIUS_M"]

#: the message set both ends speak (a superset of common; unknown messages are skipped)
DIALECT = "ardupilotmega"

IGNORE_ROLL_RATE = 1       #: ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
IGNORE_PITCH_RATE = 2      #: ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
IGNORE_YAW_RATE = 4        #: ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
IGNORE_RATES = IGNORE_ROLL_RATE | IGNORE_PITCH_RATE | IGNORE_YAW_RATE
IGNORE_THROTTLE = 64       #: ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE
IGNORE_ATTITUDE = 128      #: ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE

EARTH_RADIUS_M = 6378137.0  #: WGS-84 equatorial radius (the tangent plane's scale)


class LinkUnavailable(ImportError):
    """pymavlink is not installed (the ``mavlink`` extra)."""


def mavlink() -> tuple[Any, Any]:
    """``(mavutil, dialect module)`` of pymavlink speaking MAVLink 2 (message ids above 255,
    such as CAMERA_TRACKING_IMAGE_STATUS, need it)."""
    os.environ["MAVLINK20"] = "1"
    try:
        from pymavlink import mavutil
    except ImportError:
        raise LinkUnavailable("the MAVLink link needs pymavlink: "
                              "pip install 'boresight[mavlink]'") from None
    mavutil.set_dialect(DIALECT)
    return mavutil, mavutil.mavlink


_SCHEMES = ("udpin:", "udpout:", "udp:", "tcp:", "tcpin:")


def connect(url: str, source_system: int, source_component: int) -> Any:
    """A pymavlink connection for ``url`` (``udpin:HOST:PORT``, ``udpout:HOST:PORT``,
    ``tcp:HOST:PORT``, ``tcpin:HOST:PORT``, a serial device ``/dev/ttyX`` with ``,BAUD``).

    A UDP server (``udpin``) forgets a peer it has not heard from for 2 s, so a restarted peer
    on a new port takes over the link. Raises ValueError for a string pymavlink cannot use.
    """
    if not url.startswith(_SCHEMES) and not url.startswith(("/dev/", "COM")):
        raise ValueError(f"{url!r} is not a MAVLink connection string (udpin:HOST:PORT, "
                         "udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or a serial device "
                         "/dev/ttyX,BAUD)")
    if url.startswith(_SCHEMES):
        _check_address(url)
    mavutil, _ = mavlink()
    device, baud = url, 115200
    if "," in url and not url.startswith(_SCHEMES):
        device, b = url.rsplit(",", 1)
        try:
            baud = int(b)
        except ValueError:
            raise ValueError(f"{url!r}: the baud rate {b!r} is not a number") from None
    try:
        return mavutil.mavlink_connection(device, baud=baud, source_system=source_system,
                                          source_component=source_component, dialect=DIALECT,
                                          autoreconnect=True, udp_timeout=2)
    except ImportError as exc:     # a serial device needs pyserial (in the mavlink extra)
        raise LinkUnavailable(f"the serial link {device!r} needs {exc.name or 'pyserial'}: "
                              "pip install 'boresight[mavlink]'") from None
    except (OSError, ValueError, OverflowError) as exc:
        raise ValueError(f"cannot open the MAVLink connection {url!r}: {exc}") from None


def _check_address(url: str) -> None:
    """``SCHEME:HOST:PORT`` with a port 1-65535 and, when the host is written as numbers, a
    valid IPv4 address (names are left to the resolver). Raises ValueError naming the part."""
    scheme, _, rest = url.partition(":")
    host, sep, port = rest.rpartition(":")
    if not sep or not host:
        raise ValueError(f"{url!r}: expected {scheme}:HOST:PORT, e.g. {scheme}:127.0.0.1:14550")
    try:
        number = int(port)
    except ValueError:
        raise ValueError(f"{url!r}: the port {port!r} is not a number (1-65535)") from None
    if not 1 <= number <= 65535:
        raise ValueError(f"{url!r}: the port {number} is outside 1-65535")
    if all(part.isdigit() for part in host.split(".")):
        try:
            ipaddress.IPv4Address(host)
        except ValueError:
            raise ValueError(f"{url!r}: {host!r} is not an IPv4 address") from None


# --- attitude ---------------------------------------------------------------------------------
def euler_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float,
                                                                        float]:
    """``(w, x, y, z)`` of the 3-2-1 rotation (yaw, then pitch, then roll) body -> NED."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def quaternion_to_euler(q: Any) -> tuple[float, float, float]:
    """``(roll, pitch, yaw)`` [rad] of a quaternion ``(w, x, y, z)`` (normalised first)."""
    w, x, y, z = (float(v) for v in q)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not n > 0.0:
        raise ValueError("a zero quaternion has no attitude")
    w, x, y, z = w / n, x / n, y / n, z / n
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


@dataclass(frozen=True)
class AttitudeTarget:
    """A decoded SET_ATTITUDE_TARGET: what the fields mean once the type_mask is applied.

    ``rates`` is None when any body rate is ignored (the simulated vehicle then has no rate
    feed-forward), ``thrust`` None when the throttle is ignored, ``attitude`` False when the
    quaternion is (rate-only setpoints, which the simulated vehicle does not fly).
    """

    time_ms: int
    roll: float
    pitch: float
    yaw: float
    rates: tuple[float, float, float] | None
    thrust: float | None
    type_mask: int
    attitude: bool = True


def attitude_target_msg(mav: Any, target: tuple[int, int], time_ms: int, roll: float,
                        pitch: float, yaw: float, rates: tuple[float, float, float] | None,
                        thrust: float | None) -> Any:
    """SET_ATTITUDE_TARGET for an attitude (rad), optional body-rate feed-forward (rad/s) and
    an optional normalised thrust; the type_mask sets the ignore bit of each field left out."""
    mask = (IGNORE_RATES if rates is None else 0) | (IGNORE_THROTTLE if thrust is None else 0)
    p, q, r = rates if rates is not None else (0.0, 0.0, 0.0)
    return mav.set_attitude_target_encode(
        int(time_ms) & 0xFFFFFFFF, target[0], target[1], mask,
        list(euler_to_quaternion(roll, pitch, yaw)), float(p), float(q), float(r),
        0.0 if thrust is None else float(min(max(thrust, 0.0), 1.0)))


def read_attitude_target(msg: Any) -> AttitudeTarget:
    """The setpoint a SET_ATTITUDE_TARGET carries (see :class:`AttitudeTarget`)."""
    mask = int(msg.type_mask)
    has_att = not mask & IGNORE_ATTITUDE
    roll, pitch, yaw = quaternion_to_euler(msg.q) if has_att else (math.nan,) * 3
    rates = None if mask & IGNORE_RATES else (float(msg.body_roll_rate),
                                              float(msg.body_pitch_rate),
                                              float(msg.body_yaw_rate))
    thrust = None if mask & IGNORE_THROTTLE else float(msg.thrust)
    return AttitudeTarget(int(msg.time_boot_ms), roll, pitch, yaw, rates, thrust, mask, has_att)


# --- the camera's detections -------------------------------------------------------------------
def detection_msg(mav: Any, uv: np.ndarray | None, width_px: int, height_px: int) -> Any:
    """CAMERA_TRACKING_IMAGE_STATUS of one frame: the detected pixel as a normalised point
    (status active, point mode), or idle with NaN points when the detector reported nothing."""
    nan = math.nan
    if uv is None:
        return mav.camera_tracking_image_status_encode(0, 0, 0, nan, nan, nan, nan, nan, nan,
                                                       nan)
    u, v = float(uv[0]) / width_px, float(uv[1]) / height_px
    # status ACTIVE, mode POINT, the target's data IN_STATUS (this message)
    return mav.camera_tracking_image_status_encode(1, 1, 4, u, v, nan, nan, nan, nan, nan)


def read_detection(msg: Any, width_px: int, height_px: int) -> np.ndarray | None:
    """The detected pixel ``(u, v)`` of a CAMERA_TRACKING_IMAGE_STATUS (None: nothing)."""
    if int(msg.tracking_status) != 1 or int(msg.tracking_mode) != 1:
        return None
    u, v = float(msg.point_x), float(msg.point_y)
    if not (math.isfinite(u) and math.isfinite(v)):
        return None
    return np.array([u * width_px, v * height_px])


# --- the local tangent plane ---------------------------------------------------------------------
@dataclass(frozen=True)
class Home:
    """Where the local NED frame's origin is on the Earth [deg, deg, m above mean sea level].

    Local north / east map to latitude / longitude on the tangent plane at home (an
    equirectangular projection: under 0.1 m of error within 1 km of home)."""

    lat_deg: float = 47.397742
    lon_deg: float = 8.545594
    alt_m: float = 488.0

    def to_geodetic(self, north: float, east: float, down: float) -> tuple[float, float, float]:
        lat = self.lat_deg + math.degrees(north / EARTH_RADIUS_M)
        lon = self.lon_deg + math.degrees(east / (EARTH_RADIUS_M
                                                  * math.cos(math.radians(self.lat_deg))))
        return lat, lon, self.alt_m - down

    def to_ned(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        north = math.radians(lat_deg - self.lat_deg) * EARTH_RADIUS_M
        east = (math.radians(lon_deg - self.lon_deg) * EARTH_RADIUS_M
                * math.cos(math.radians(self.lat_deg)))
        return north, east, self.alt_m - alt_m
