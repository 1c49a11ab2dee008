"""Fixed (strapdown) camera geometry: optical axis, off-axis angle, visibility, ground point and
pinhole projection (Sun & Pack eqs. 10-15, 11-12, 24-25).

Angles in radians. ``attitude`` is ``(phi, theta, psi)``. Positions are NED [m]; the ground is
the plane ``p_d = 0`` and the aircraft flies at ``p_d < 0``.

The vector functions (:func:`optical_axis_ned`, :func:`cos_off_axis`) are written once for numpy
and CasADi (see :mod:`boresight._backend`) and serve the simulator, estimators and planner.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from boresight._backend import cos, matvec, sin, sqrt, vector
from boresight.frames import R_bv, R_cg, R_gb

__all__ = [
    "Camera", "optical_axis_body", "optical_axis_ned", "line_of_sight", "cos_off_axis",
    "off_axis_angle", "in_view", "ground_point", "ground_point_batch", "project_to_pixels",
]


def optical_axis_body(elevation: Any, azimuth: Any = 0.0) -> Any:
    """Optical axis in the body frame, the first column of eq. 8's ``R_gb``:
    ``(cos el cos az, cos el sin az, sin el)``."""
    return vector(cos(elevation) * cos(azimuth), cos(elevation) * sin(azimuth), sin(elevation))


def optical_axis_ned(phi: Any, theta: Any, psi: Any, elevation: Any, azimuth: Any = 0.0) -> Any:
    """Unit optical axis in the vehicle (NED) frame, eq. 14: ``R_bv R_gb (1, 0, 0)``.

    For ``azimuth = 0`` this equals eq. 14 term by term.
    """
    return matvec(R_bv(phi, theta, psi), optical_axis_body(elevation, azimuth))


def line_of_sight(p_uav_ned: Any, p_target_ned: Any) -> Any:
    """Unit vector from the aircraft to the target, eq. 10."""
    d = [p_target_ned[i] - p_uav_ned[i] for i in range(3)]
    n = sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    return vector(d[0] / n, d[1] / n, d[2] / n)


def cos_off_axis(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any,
                 elevation: Any, azimuth: Any = 0.0) -> Any:
    """``cos xi``, the dot product of eq. 15 (smooth; used by the objectives)."""
    a = optical_axis_ned(attitude[0], attitude[1], attitude[2], elevation, azimuth)
    los = line_of_sight(p_uav_ned, p_target_ned)
    return a[0] * los[0] + a[1] * los[1] + a[2] * los[2]


def off_axis_angle(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any,
                   elevation: float, azimuth: float = 0.0) -> np.ndarray | float:
    """Angle xi between the optical axis and the line of sight, eq. 15 [rad], in [0, pi].

    Computed as ``atan2(|a x l|, a . l)``, which equals eq. 15's ``acos(a . l)`` but keeps full
    precision near 0 and pi. Numpy only (use :func:`cos_off_axis` in symbolic code).
    """
    p_u = np.asarray(p_uav_ned, dtype=float)
    p_t = np.asarray(p_target_ned, dtype=float)
    a = np.asarray(optical_axis_ned(*(np.asarray(v, dtype=float) for v in attitude),
                                    elevation, azimuth))
    d = p_t - p_u
    d = d / np.linalg.norm(d, axis=0)
    dot = np.sum(a * d, axis=0)
    cross = np.linalg.norm(np.cross(a, d, axis=0), axis=0)
    xi = np.arctan2(cross, dot)
    return float(xi) if np.ndim(xi) == 0 else xi


def in_view(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any, elevation: float,
            azimuth: float = 0.0, *, fov: float, max_range: float = math.inf) -> Any:
    """Visibility s of eqs. 5 and 11: True when ``xi <= fov / 2`` (fov = full cone angle mu)
    and the slant range does not exceed ``max_range``.

    The paper's eq. 11 has no range limit (``max_range=inf`` reproduces it); a real camera does.
    """
    xi = off_axis_angle(p_uav_ned, attitude, p_target_ned, elevation, azimuth)
    rng = np.linalg.norm(np.asarray(p_target_ned, float) - np.asarray(p_uav_ned, float), axis=0)
    s = (np.asarray(xi) <= fov / 2.0) & (rng <= max_range)
    return bool(s) if np.ndim(s) == 0 else s


def ground_point(p_uav_ned: Any, attitude: Sequence[Any], elevation: float,
                 azimuth: float = 0.0) -> np.ndarray | None:
    """Where the optical axis meets the ground plane ``p_d = 0``, eqs. 24-25.

    Returns ``(p_ln, p_le, 0.0)``, or ``None`` when the axis does not point below the horizon
    (or the aircraft is not above the ground): there the paper's formula would silently return a
    point behind the aircraft. Numpy, one pose at a time (see :func:`ground_point_batch`).
    """
    p_u = np.asarray(p_uav_ned, dtype=float)
    a = np.asarray(optical_axis_ned(*(float(v) for v in attitude), elevation, azimuth))
    if a[2] <= 1e-12 or p_u[2] >= 0.0:
        return None
    # eqs. 24-25 with n_axis^i - p_u = a
    return np.array([p_u[0] - a[0] * p_u[2] / a[2], p_u[1] - a[1] * p_u[2] / a[2], 0.0])


def ground_point_batch(p_uav_ned: np.ndarray, attitude: np.ndarray, elevation: float,
                       azimuth: float = 0.0) -> np.ndarray:
    """Vectorised :func:`ground_point` for shape (3, N) inputs; NaN where there is none."""
    p_u = np.asarray(p_uav_ned, dtype=float)
    att = np.asarray(attitude, dtype=float)
    a = np.asarray(optical_axis_ned(att[0], att[1], att[2], elevation, azimuth))
    ok = (a[2] > 1e-12) & (p_u[2] < 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ok, -p_u[2] / a[2], np.nan)
    return np.stack([p_u[0] + a[0] * t, p_u[1] + a[1] * t, np.where(ok, 0.0, np.nan)])


def project_to_pixels(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any,
                      elevation: Any, azimuth: Any, focal_px: float, cx: float,
                      cy: float) -> Any:
    """Pinhole projection of the target into the image, ``(u, v)`` [px], or ``None`` when the
    target is behind the camera.

    The target is rotated into the camera frame with ``(R_bv R_gb R_cg)^T`` (eqs. 7-9); camera z
    is the optical axis, x points right in the image and y down, so
    ``u = cx + f x_c / z_c`` and ``v = cy + f y_c / z_c``.

    The projection is written once with :mod:`boresight._backend` operations: when any input
    is a CasADi symbol the result is the symbolic ``(u, v)`` column (no behind-camera test is
    possible there; the estimators of §VI differentiate it). Numeric input returns a numpy
    ``(2,)`` array, or ``None`` behind the camera (``z_c <= 1e-9``). A batch of targets
    ``p_target_ned`` of shape ``(3, N)`` (and/or a batched pose) returns ``(2, N)`` with NaN
    columns behind the camera.
    """
    from boresight._backend import is_symbolic  # local: this function is owned separately

    symbolic = is_symbolic(p_uav_ned, p_target_ned, *[attitude[i] for i in range(3)])
    if not symbolic:
        p_uav_ned = np.asarray(p_uav_ned, dtype=float)
        p_target_ned = np.asarray(p_target_ned, dtype=float)
        attitude = [np.asarray(attitude[i], dtype=float) for i in range(3)]
    R_b = R_bv(attitude[0], attitude[1], attitude[2])
    R_g = R_gb(elevation, azimuth)
    d = [p_target_ned[i] - p_uav_ned[i] for i in range(3)]
    # d_g = R_gb^T R_bv^T d (transposes written out so numpy batches and CasADi both work)
    d_b = [R_b[0, j] * d[0] + R_b[1, j] * d[1] + R_b[2, j] * d[2] for j in range(3)]
    d_g = [R_g[0, j] * d_b[0] + R_g[1, j] * d_b[1] + R_g[2, j] * d_b[2] for j in range(3)]
    R_c = R_cg()  # eq. 9, a constant permutation: camera (x, y, z) = gimbal (y, z, x)
    x_c, y_c, z_c = (float(R_c[0, j]) * d_g[0] + float(R_c[1, j]) * d_g[1]
                     + float(R_c[2, j]) * d_g[2] for j in range(3))
    if symbolic:
        return vector(cx + focal_px * x_c / z_c, cy + focal_px * y_c / z_c)
    behind = z_c <= 1e-9
    if np.ndim(behind) == 0:
        if behind:
            return None
        return np.array([cx + focal_px * x_c / z_c, cy + focal_px * y_c / z_c], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.stack([cx + focal_px * x_c / z_c, cy + focal_px * y_c / z_c])
    return np.where(behind, np.nan, uv)


@dataclass(frozen=True)
class Camera:
    """A camera bolted to the airframe.

    Parameters
    ----------
    elevation, azimuth : mount angles [rad] (see :func:`boresight.frames.R_gb`).
    fov : full cone angle mu [rad] of the visibility test, eq. 11.
    max_range : largest slant range [m] at which the target is detected.
    width_px, height_px : image size; the visibility cone is inscribed in the image, so the
        focal length is ``min(width, height) / 2 / tan(fov / 2)``.
    """

    elevation: float
    azimuth: float = 0.0
    fov: float = math.radians(60.0)
    max_range: float = 600.0
    width_px: int = 1280
    height_px: int = 960

    @property
    def focal_px(self) -> float:
        return min(self.width_px, self.height_px) / 2.0 / math.tan(self.fov / 2.0)

    @property
    def principal_point(self) -> tuple[float, float]:
        return (self.width_px / 2.0, self.height_px / 2.0)

    def off_axis(self, p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any) -> Any:
        return off_axis_angle(p_uav_ned, attitude, p_target_ned, self.elevation, self.azimuth)

    def sees(self, p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any) -> Any:
        return in_view(p_uav_ned, attitude, p_target_ned, self.elevation, self.azimuth,
                       fov=self.fov, max_range=self.max_range)

    def ground_point(self, p_uav_ned: Any, attitude: Sequence[Any]) -> np.ndarray | None:
        return ground_point(p_uav_ned, attitude, self.elevation, self.azimuth)

    def pixels(self, p_uav_ned: Any, attitude: Sequence[Any],
               p_target_ned: Any) -> np.ndarray | None:
        """Pixel coordinates of the target when it is in view (cone and range), else None."""
        if not self.sees(p_uav_ned, attitude, p_target_ned):
            return None
        cx, cy = self.principal_point
        return project_to_pixels(p_uav_ned, attitude, p_target_ned, self.elevation,
                                 self.azimuth, self.focal_px, cx, cy)
