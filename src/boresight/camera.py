"""Fixed (strapdown) camera geometry: the mount, optical axis, off-axis angle, visibility, ground
point and pinhole projection (Sun & Pack eqs. 8, 10-15, 11-12, 24-25).

Angles in radians. ``attitude`` is ``(phi, theta, psi)``. Positions are NED [m]; the ground is
the plane ``p_d = 0`` and the aircraft flies at ``p_d < 0``.

Each equation is written once against :mod:`boresight._backend`, so the simulator, the
estimators and the planner (CasADi symbols, where a :class:`Mount`'s angles may be NLP
parameters) evaluate the very same code: eq. 14 is :func:`optical_axis_ned`, eq. 15
:func:`cos_off_axis` (and its precise numeric form :func:`off_axis_angle`), eqs. 24-25
:func:`axis_ground_point`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from boresight import camera_native
from boresight._backend import atan2, cos, is_symbolic, matvec, sin, sqrt, vector
from boresight.frames import R_bv, R_cg, R_gb

__all__ = [
    "Mount", "Camera", "Pose", "optical_axis_body", "optical_axis_ned", "line_of_sight",
    "cos_off_axis", "off_axis_angle", "off_axis_of", "in_view", "axis_ground_point", "ground_point",
    "ground_point_batch", "ground_point_smooth", "project_to_pixels", "camera_coordinates",
    "PoseErrorModel",
]


@dataclass(frozen=True)
class Mount:
    """Where the camera is bolted: the optical axis turned by ``azimuth`` about body z (positive
    to the right) and tilted down by ``elevation`` (eq. 8, :func:`boresight.frames.R_gb`).

    ``elevation`` 90 deg looks straight down, 30 deg forward-down, 150 deg backward-down;
    ``azimuth`` 90 deg with elevation 30 deg looks out of the right wing, 30 deg below the
    horizon. Radians; the angles may be CasADi symbols (the planner's NLP parameters).
    """

    elevation: Any
    azimuth: Any = 0.0

    @classmethod
    def degrees(cls, elevation_deg: float, azimuth_deg: float = 0.0) -> Mount:
        return cls(math.radians(elevation_deg), math.radians(azimuth_deg))

    def R_gb(self) -> Any:
        """The mount rotation of eq. 8."""
        return R_gb(self.elevation, self.azimuth)


@dataclass(frozen=True)
class Pose:
    """The aircraft pose a camera looks from (what a measurement model needs).

    Attributes
    ----------
    p_ned : numpy.ndarray
        Aircraft position, NED [m], shape ``(3,)``.
    attitude : numpy.ndarray
        Roll, pitch, yaw ``(phi, theta, psi)`` [rad], shape ``(3,)``.
    """

    p_ned: np.ndarray
    attitude: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "p_ned", np.asarray(self.p_ned, dtype=float).reshape(3))
        object.__setattr__(self, "attitude", np.asarray(self.attitude, dtype=float).reshape(3))


@dataclass(frozen=True)
class PoseErrorModel:
    """Statistics of the error of the own pose a camera frame is reported with (the navigation
    error), shared by the simulated world, which draws it, and the filter, which is told it.

    Per axis ``i`` of ``(north, east, down)`` [m] and ``(roll, pitch, yaw)`` [rad] the error is a
    first-order Gauss-Markov (bias) process plus a white part,
    ``e_i(t) = b_i(t) + w_i(t)``: ``b_i`` stationary with standard deviation ``bias_sigma[i]`` and
    correlation time ``bias_tau_s[i]`` (autocorrelation ``bias_sigma^2 exp(-|dt| / tau)``),
    ``w_i`` independent from frame to frame with standard deviation ``white_sigma[i]``.
    Sampled ``dt`` apart the bias follows ``b(t + dt) = phi b(t) + sqrt(1 - phi^2) bias_sigma n``,
    ``phi = exp(-dt / tau)``, ``n ~ N(0, 1)``: exact, whatever ``dt``.
    """

    bias_sigma: tuple[float, ...] = (0.0,) * 6
    bias_tau_s: tuple[float, ...] = (math.inf,) * 6
    white_sigma: tuple[float, ...] = (0.0,) * 6

    def __post_init__(self) -> None:
        for name in ("bias_sigma", "bias_tau_s", "white_sigma"):
            v = tuple(float(c) for c in getattr(self, name))
            if len(v) != 6:
                raise ValueError(f"{name} needs 6 values (north, east, down, roll, pitch, yaw)")
            if any(not c >= 0.0 for c in v) or (name == "bias_tau_s" and min(v) <= 0.0):
                raise ValueError(f"{name} must be {'> 0' if name == 'bias_tau_s' else '>= 0'}")
            object.__setattr__(self, name, v)

    @classmethod
    def ins(cls, *, pos_bias_m: float = 0.0, alt_bias_m: float = 0.0,
            att_bias_rad: float = 0.0, yaw_bias_rad: float = 0.0,
            pos_tau_s: float = math.inf, att_tau_s: float = math.inf,
            pos_white_m: float = 0.0, att_white_rad: float = 0.0) -> PoseErrorModel:
        """An INS/GNSS-like model: horizontal and vertical position bias, roll/pitch and yaw
        bias, one correlation time for position and one for attitude, white parts the same on
        every position (attitude) axis."""
        return cls((pos_bias_m, pos_bias_m, alt_bias_m, att_bias_rad, att_bias_rad,
                    yaw_bias_rad), (pos_tau_s,) * 3 + (att_tau_s,) * 3,
                   (pos_white_m,) * 3 + (att_white_rad,) * 3)

    @property
    def has_bias(self) -> bool:
        return any(s > 0.0 for s in self.bias_sigma)

    @property
    def is_zero(self) -> bool:
        return not self.has_bias and not any(s > 0.0 for s in self.white_sigma)

    def bias_correlation(self, dt: float) -> np.ndarray:
        """``phi = exp(-dt / tau)`` per axis, shape ``(6,)``."""
        return np.exp(-float(dt) / np.asarray(self.bias_tau_s))

    def total_variance(self) -> np.ndarray:
        """``bias_sigma^2 + white_sigma^2`` per axis, shape ``(6,)``: the error's variance in
        one frame."""
        return np.asarray(self.bias_sigma) ** 2 + np.asarray(self.white_sigma) ** 2


def optical_axis_body(mount: Mount) -> Any:
    """Optical axis in the body frame, the first column of eq. 8's ``R_gb``:
    ``(cos el cos az, cos el sin az, sin el)``."""
    el, az = mount.elevation, mount.azimuth
    return vector(cos(el) * cos(az), cos(el) * sin(az), sin(el))


def optical_axis_ned(attitude: Sequence[Any], mount: Mount) -> Any:
    """Unit optical axis in the vehicle (NED) frame, eq. 14: ``R_bv R_gb (1, 0, 0)``.

    For ``azimuth = 0`` this equals eq. 14 term by term.
    """
    return matvec(R_bv(attitude[0], attitude[1], attitude[2]), optical_axis_body(mount))


def line_of_sight(p_uav_ned: Any, p_target_ned: Any) -> Any:
    """Unit vector from the aircraft to the target, eq. 10."""
    d = [p_target_ned[i] - p_uav_ned[i] for i in range(3)]
    n = sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    return vector(d[0] / n, d[1] / n, d[2] / n)


def cos_off_axis(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any, mount: Mount,
                 eps: float = 1e-9) -> Any:
    """``cos xi`` of eq. 15: the optical axis (eq. 14) dotted with the line of sight (eq. 10).

    ``eps`` [m^2] is added under the square root of the distance so the expression (and its
    derivatives in the planner) stays finite when aircraft and target coincide. Smooth; the
    objectives and the planner use it. Numpy (batched along trailing axes) or CasADi.
    """
    a = optical_axis_ned(attitude, mount)
    d0, d1, d2 = (p_target_ned[i] - p_uav_ned[i] for i in range(3))
    n = sqrt(d0**2 + d1**2 + d2**2 + eps)
    return (a[0] * d0 + a[1] * d1 + a[2] * d2) / n


def off_axis_angle(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any,
                   mount: Mount) -> np.ndarray | float:
    """Angle xi between the optical axis and the line of sight, eq. 15 [rad], in [0, pi].

    Computed as ``atan2(|a x l|, a . l)``, which equals eq. 15's ``acos(a . l)`` but keeps full
    precision near 0 and pi. Numeric (use :func:`cos_off_axis` in symbolic code; one pose and a
    few targets are evaluated by the compiled :mod:`boresight.camera_native`, the same
    arithmetic).
    """
    fast = camera_native.frame(p_uav_ned, attitude, p_target_ned, mount)
    if fast is not None:
        xi = fast[3]
        return float(xi[0]) if np.ndim(p_target_ned) == 1 else xi
    p_u = np.asarray(p_uav_ned, dtype=float)
    p_t = np.asarray(p_target_ned, dtype=float)
    a = optical_axis_ned([np.asarray(v, dtype=float) for v in attitude], mount)
    xi = off_axis_of(a, [p_t[i] - p_u[i] for i in range(3)])
    return float(xi) if np.ndim(xi) == 0 else xi


def off_axis_of(axis: Any, d: Sequence[Any]) -> Any:
    """``xi = atan2(|a x l|, a . l)`` of the unit optical axis ``a`` and the line of sight
    ``l = d / |d|`` (eqs. 10, 15) from the aircraft-to-target vector ``d`` (numpy or CasADi)."""
    n = sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    ln = [d[i] / n for i in range(3)]
    a = [axis[i] for i in range(3)]
    dot = a[0] * ln[0] + a[1] * ln[1] + a[2] * ln[2]
    cross = sqrt((a[1] * ln[2] - a[2] * ln[1]) ** 2 + (a[2] * ln[0] - a[0] * ln[2]) ** 2
                 + (a[0] * ln[1] - a[1] * ln[0]) ** 2)
    return atan2(cross, dot)


def in_view(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any, mount: Mount, *,
            fov: float, max_range: float = math.inf) -> Any:
    """Visibility s of eqs. 5 and 11: True when ``xi <= fov / 2`` (fov = full cone angle mu)
    and the slant range does not exceed ``max_range``.

    The paper's eq. 11 has no range limit (``max_range=inf`` reproduces it); a real camera does.
    """
    fast = camera_native.frame(p_uav_ned, attitude, p_target_ned, mount)
    if fast is not None:
        xi, rng = fast[3], fast[4]
        if np.ndim(p_target_ned) == 1:
            xi, rng = xi[0], rng[0]
    else:
        xi = off_axis_angle(p_uav_ned, attitude, p_target_ned, mount)
        rng = np.linalg.norm(np.asarray(p_target_ned, float) - np.asarray(p_uav_ned, float),
                             axis=0)
    s = (np.asarray(xi) <= fov / 2.0) & (rng <= max_range)
    return bool(s) if np.ndim(s) == 0 else s


def axis_ground_point(p_uav_ned: Any, axis_ned: Any, axis_down: Any) -> tuple[Any, Any]:
    """Eqs. 24-25: where the optical axis meets the ground plane ``p_d = 0``, ``(p_ln, p_le)``.

    With ``n_axis^i - p_u = a`` (the unit axis), ``p_l = p_u + a t`` with ``t = -p_ud / a_d``.
    ``axis_down`` is the axis' down component ``a_d`` as the caller guards it (the numeric
    callers test it, the planner smooths it); numpy (batched) or CasADi.
    """
    t = -p_uav_ned[2] / axis_down
    return p_uav_ned[0] + axis_ned[0] * t, p_uav_ned[1] + axis_ned[1] * t


def ground_point_batch(p_uav_ned: np.ndarray, attitude: np.ndarray,
                       mount: Mount) -> np.ndarray:
    """:func:`axis_ground_point` for numpy poses of shape (3,) or (3, N): ``(p_ln, p_le, 0)``,
    NaN where there is none (the axis does not point below the horizon, or the aircraft is not
    above the ground, where the printed formula would give a point behind the aircraft)."""
    p_u = np.asarray(p_uav_ned, dtype=float)
    att = np.asarray(attitude, dtype=float)
    a = np.asarray(optical_axis_ned([att[0], att[1], att[2]], mount))
    ok = (a[2] > 1e-12) & (p_u[2] < 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        pln, ple = axis_ground_point(p_u, a, np.where(ok, a[2], np.nan))
    return np.stack([pln, ple, np.where(ok, 0.0, np.nan)])


def ground_point(p_uav_ned: Any, attitude: Sequence[Any], mount: Mount) -> np.ndarray | None:
    """The ground point of one pose, ``(p_ln, p_le, 0.0)``, or ``None`` where there is none
    (see :func:`ground_point_batch`)."""
    g = ground_point_batch(np.asarray(p_uav_ned, float), np.asarray(attitude, float), mount)
    return None if np.isnan(g[2]) else g


def ground_point_smooth(p_uav_ned: Any, attitude: Sequence[Any], mount: Mount,
                        min_down: float = 0.05) -> tuple[Any, Any]:
    """Ground point ``(p_ln, p_le)`` of eqs. 24-25 for the planner (symbolic-capable).

    The axis' down component is guarded smoothly, ``a_d -> 0.5 (a_d + sqrt(a_d^2 + min_down^2))``
    (about ``max(a_d, min_down)``), so the expression stays finite when the axis nears or passes
    the horizon; there the point lies far away, which is the right direction for a cost.
    """
    a = optical_axis_ned(attitude, mount)
    ad = 0.5 * (a[2] + sqrt(a[2] ** 2 + min_down**2))
    return axis_ground_point(p_uav_ned, a, ad)


def project_to_pixels(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any, mount: Mount,
                      focal_px: float, cx: float, cy: float) -> Any:
    """Pinhole projection of the target into the image, ``(u, v)`` [px], or ``None`` when the
    target is behind the camera.

    The target is rotated into the camera frame with ``(R_bv R_gb R_cg)^T`` (eqs. 7-9); camera z
    is the optical axis, x points right in the image and y down, so
    ``u = cx + f x_c / z_c`` and ``v = cy + f y_c / z_c``.

    When any input is a CasADi symbol the result is the symbolic ``(u, v)`` column (no
    behind-camera test is possible there; the estimators of §VI differentiate it). Numeric input
    returns a numpy ``(2,)`` array, or ``None`` behind the camera (``z_c <= 1e-9``). A batch of
    targets ``p_target_ned`` of shape ``(3, N)`` (and/or a batched pose) returns ``(2, N)`` with
    NaN columns behind the camera.
    """
    symbolic = is_symbolic(p_uav_ned, p_target_ned, *[attitude[i] for i in range(3)])
    if not symbolic:
        fast = camera_native.frame(p_uav_ned, attitude, p_target_ned, mount, focal_px, cx, cy)
        if fast is not None:
            behind = fast[2] <= 1e-9
            if np.ndim(p_target_ned) == 1:
                return None if behind[0] else fast[:2, 0].copy()
            return np.where(behind, np.nan, fast[:2])
        p_uav_ned = np.asarray(p_uav_ned, dtype=float)
        p_target_ned = np.asarray(p_target_ned, dtype=float)
        attitude = [np.asarray(attitude[i], dtype=float) for i in range(3)]
    x_c, y_c, z_c = camera_coordinates(p_uav_ned, attitude, p_target_ned, _mount_matrix(mount))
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


def camera_coordinates(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any,
                       mount_matrix: Any) -> list[Any]:
    """The target in the camera frame, ``(x_c, y_c, z_c) = (R_bv R_gb R_cg)^T (p_t - p_uav)``
    (eqs. 7-9; ``mount_matrix`` is eq. 8's ``R_gb``; R_cg is a constant permutation: camera
    (x, y, z) = gimbal (y, z, x)). Numpy (batched) or CasADi."""
    d = [p_target_ned[i] - p_uav_ned[i] for i in range(3)]
    d_b = _rotate_t(R_bv(attitude[0], attitude[1], attitude[2]), d)
    return _rotate_t(_R_CG, _rotate_t(mount_matrix, d_b))


def _rotate_t(R: Any, v: list[Any]) -> list[Any]:
    """``R^T v`` as ``sum_i R[i, j] v_i`` (j = 0, 1, 2), the transpose written out so numpy
    batches and CasADi both work: on numpy the three components at once (``R`` of shape
    ``(3, 3, *batch)``, each ``v_i`` broadcasting with the batch), on CasADi symbols one by one
    -- the same products and sums in the same order either way."""
    if is_symbolic(R, *v):
        numeric = isinstance(R, np.ndarray)    # a numeric matrix: plain float coefficients

        def c(i: int, j: int) -> Any:
            return float(R[i, j]) if numeric else R[i, j]

        return [c(0, j) * v[0] + c(1, j) * v[1] + c(2, j) * v[2] for j in range(3)]
    batch = R.shape[2:]
    nd = max(max(np.ndim(c) for c in v), len(batch))
    Rs = [R[i].reshape((3,) + (1,) * (nd - len(batch)) + batch) for i in range(3)]
    out = Rs[0] * v[0] + Rs[1] * v[1] + Rs[2] * v[2]
    return [out[j] for j in range(3)]


_R_CG = np.asarray(R_cg(), dtype=float)


def _mount_matrix(mount: Mount) -> Any:
    """eq. 8 of the mount: computed once per numeric mount, symbolic for a symbolic one."""
    if is_symbolic(mount.elevation, mount.azimuth):
        return mount.R_gb()
    return _mount_cached(float(mount.elevation), float(mount.azimuth))


@functools.lru_cache(maxsize=64)
def _mount_cached(elevation: float, azimuth: float) -> np.ndarray:
    R = np.asarray(R_gb(elevation, azimuth), dtype=float)
    R.flags.writeable = False
    return R


@dataclass(frozen=True)
class Camera:
    """A camera bolted to the airframe.

    Parameters
    ----------
    mount : where it points in the body frame (:class:`Mount`).
    fov : full cone angle mu [rad] of the visibility test, eq. 11.
    max_range : largest slant range [m] at which the target is detected (``inf``: the paper's
        unlimited eq. 11).
    width_px, height_px : image size; the visibility cone is inscribed in the image, so the
        focal length is ``min(width, height) / 2 / tan(fov / 2)``.

    In the planner the mount, ``fov`` and ``max_range`` may be CasADi symbols.
    """

    mount: Mount
    fov: Any = math.radians(60.0)
    max_range: Any = 600.0
    width_px: int = 1280
    height_px: int = 960

    @property
    def focal_px(self) -> float:
        return min(self.width_px, self.height_px) / 2.0 / math.tan(self.fov / 2.0)

    @property
    def principal_point(self) -> tuple[float, float]:
        return (self.width_px / 2.0, self.height_px / 2.0)

    def off_axis(self, p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any) -> Any:
        return off_axis_angle(p_uav_ned, attitude, p_target_ned, self.mount)

    def sees(self, p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any) -> Any:
        return in_view(p_uav_ned, attitude, p_target_ned, self.mount, fov=self.fov,
                       max_range=self.max_range)

    def ground_point(self, p_uav_ned: Any, attitude: Sequence[Any]) -> np.ndarray | None:
        return ground_point(p_uav_ned, attitude, self.mount)

    def pixels(self, p_uav_ned: Any, attitude: Sequence[Any],
               p_target_ned: Any) -> np.ndarray | None:
        """Pixel coordinates of the target when it is in view (cone and range), else None."""
        if not self.sees(p_uav_ned, attitude, p_target_ned):
            return None
        cx, cy = self.principal_point
        return project_to_pixels(p_uav_ned, attitude, p_target_ned, self.mount, self.focal_px,
                                 cx, cy)
