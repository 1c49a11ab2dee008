"""What the strapdown camera sees, for the pictures a person looks at: the footprint of the
visibility cone on the ground, the cone's edge in the image, a ground grid and the target
projected into the image.

Every projection goes through :func:`boresight.camera.project_to_pixels` and the optical axis
of eq. 14 (:func:`boresight.camera.optical_axis_ned`): the animation, the interactive report and
the MCAP export draw the same camera. Positions NED [m], angles [rad], pixels ``(u, v)`` with
``u`` to the right of the image and ``v`` down.
"""

from __future__ import annotations

import math

import numpy as np

from boresight.camera import Camera, optical_axis_ned, project_to_pixels

__all__ = ["footprint", "footprints", "fov_circle_px", "target_pixels", "grid_spacing",
           "ground_grid_px", "ground_grids_px",
           "view_reach", "NEAR_M"]

#: ground lines closer to the camera plane than this (along the optical axis) are cut [m]
NEAR_M = 1.0


def footprint(p_uav: np.ndarray, attitude: np.ndarray, camera: Camera, n_rays: int = 24,
              max_range: float | None = None) -> np.ndarray:
    """Ground polygon (n_rays, 2) of the visibility cone, north/east [m]: the cone's edge
    rays (half-angle mu/2 about the optical axis, eq. 14) cut by the ground or the range
    (``max_range``, default the camera's). One pose of :func:`footprints`."""
    return footprints(np.asarray(p_uav, float)[None], np.asarray(attitude, float)[None], camera,
                      n_rays, max_range)[0]


def footprints(p_uav: np.ndarray, attitude: np.ndarray, camera: Camera, n_rays: int = 24,
               max_range: float | None = None) -> np.ndarray:
    """:func:`footprint` of ``K`` poses at once (positions and attitudes ``(K, 3)``):
    ``(K, n_rays, 2)``."""
    fov = camera.fov
    reach = camera.max_range if max_range is None else max_range
    p_uav = np.asarray(p_uav, dtype=float)
    att = np.asarray(attitude, dtype=float)
    a = np.asarray(optical_axis_ned([att[:, 0], att[:, 1], att[:, 2]], camera.mount),
                   dtype=float).T                                           # (K, 3)
    helper = np.where((np.abs(a[:, 2]) < 0.9)[:, None], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    e1 = np.cross(a, helper)
    e1 /= np.sqrt(np.sum(e1 * e1, axis=1))[:, None]
    e2 = np.cross(a, e1)
    ang = np.linspace(0.0, 2.0 * np.pi, n_rays, endpoint=False)
    half = fov / 2.0
    rays = (np.cos(half) * a[:, :, None]
            + np.sin(half) * (np.cos(ang) * e1[:, :, None] + np.sin(ang) * e2[:, :, None]))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(rays[:, 2] > 1e-9, -p_uav[:, 2, None] / rays[:, 2], np.inf)
    t = np.minimum(t, reach)
    pts = p_uav[:, :, None] + rays * t[:, None, :]                           # (K, 3, n)
    return np.transpose(pts[:, :2], (0, 2, 1))


def fov_circle_px(camera: Camera) -> tuple[float, float, float]:
    """The edge of the visibility cone in the image, ``(cx, cy, radius)`` [px]: a cone of
    half-angle mu/2 about the optical axis meets the image plane of a pinhole camera in the
    circle of radius ``f tan(mu/2)`` about the principal point (inscribed in the image)."""
    cx, cy = camera.principal_point
    return cx, cy, camera.focal_px * math.tan(camera.fov / 2.0)


def target_pixels(p_uav: np.ndarray, attitude: np.ndarray, p_target: np.ndarray,
                  camera: Camera) -> np.ndarray:
    """The target's projection, ``(N, 2)`` [px] for poses and targets ``(N, 3)``; NaN rows
    where it is behind the camera. In the image or not, in range or not."""
    cx, cy = camera.principal_point
    uv = project_to_pixels(np.asarray(p_uav, float).T, np.asarray(attitude, float).T,
                           np.asarray(p_target, float).T, camera.mount, camera.focal_px, cx, cy)
    return np.asarray(uv, dtype=float).T


def view_reach(p_uav: np.ndarray, camera: Camera) -> float:
    """How far on the ground the pictures draw the footprint and the grid [m]: the camera's
    detection range, at most four times the highest altitude flown and 3 km (positions
    ``(N, 3)``)."""
    return float(min(camera.max_range, 4.0 * np.max(-np.asarray(p_uav)[:, 2]), 3000.0))


def grid_spacing(reach_m: float) -> float:
    """A round ground-grid spacing [m] giving about six lines across ``reach_m``."""
    raw = max(reach_m, 10.0) / 6.0
    mag = 10.0 ** math.floor(math.log10(raw))
    return float(min((m * mag for m in (1.0, 2.0, 2.5, 5.0, 10.0)), key=lambda s: abs(s - raw)))


def _clip_near(p0: np.ndarray, p1: np.ndarray, depth0: np.ndarray, depth1: np.ndarray):
    """Cut segments (..., 3) to depth >= NEAR_M; return both ends (cut where needed) and
    which segments have a part in front."""
    keep = (depth0 >= NEAR_M) | (depth1 >= NEAR_M)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (NEAR_M - depth0) / (depth1 - depth0)
        cut = p0 + (p1 - p0) * s[..., None]
    q0 = np.where((depth0 < NEAR_M)[..., None], cut, p0)
    q1 = np.where((depth1 < NEAR_M)[..., None], cut, p1)
    return q0, q1, keep


def _clip_rect(seg: np.ndarray, width: float, height: float) -> tuple[np.ndarray, np.ndarray]:
    """Liang-Barsky: segments (..., 4) ``u0 v0 u1 v1`` cut to the image rectangle; returns
    the cut segments and which have a part inside."""
    u0, v0, u1, v1 = np.moveaxis(seg, -1, 0)
    du, dv = u1 - u0, v1 - v0
    lo, hi = np.zeros(u0.shape), np.ones(u0.shape)
    ok = np.all(np.isfinite(seg), axis=-1)
    for p, q in ((-du, u0), (du, width - u0), (-dv, v0), (dv, height - v0)):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = q / p
        ok &= ~((p == 0) & (q < 0))
        lo = np.where(p < 0, np.maximum(lo, r), lo)
        hi = np.where(p > 0, np.minimum(hi, r), hi)
    ok &= lo < hi
    return np.stack([u0 + lo * du, v0 + lo * dv, u0 + hi * du, v0 + hi * dv], axis=-1), ok


def ground_grid_px(p_uav: np.ndarray, attitude: np.ndarray, camera: Camera, spacing: float,
                   reach_m: float) -> np.ndarray:
    """The ground grid (lines of constant north and east every ``spacing`` m within
    ``reach_m`` of the point below the aircraft) as the camera sees it: image segments
    ``(K, 4)`` = ``u0 v0 u1 v1`` [px], cut to the image. One pose of :func:`ground_grids_px`.

    A straight ground line is a straight image line (pinhole), so each grid line is cut in
    front of the camera (depth along the optical axis of at least :data:`NEAR_M`) and its two
    ends are projected with :func:`boresight.camera.project_to_pixels`.
    """
    return ground_grids_px(np.asarray(p_uav, float)[None], np.asarray(attitude, float)[None],
                           camera, spacing, reach_m)[0]


def _grid_lines(c: np.ndarray, spacing: float, reach_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Grid coordinates every ``spacing`` within ``reach_m`` of each ``c`` (K,): ``(K, L)``
    padded with NaN, and which are lines."""
    first = np.ceil((c - reach_m) / spacing)
    count = np.floor((c + reach_m) / spacing) + 1 - first
    j = np.arange(max(int(np.max(count)), 0))
    valid = j[None, :] < count[:, None]
    return np.where(valid, spacing * (first[:, None] + j[None, :]), np.nan), valid


def ground_grids_px(p_uav: np.ndarray, attitude: np.ndarray, camera: Camera, spacing: float,
                    reach_m: float) -> list[np.ndarray]:
    """:func:`ground_grid_px` of ``K`` poses at once (positions and attitudes ``(K, 3)``):
    one ``(S_k, 4)`` array of image segments per pose (north lines first, then east lines)."""
    p_uav = np.asarray(p_uav, dtype=float)
    att = np.asarray(attitude, dtype=float)
    K = len(p_uav)
    if K == 0:
        return []
    n0, e0 = p_uav[:, 0:1], p_uav[:, 1:2]
    ns, ok_n = _grid_lines(p_uav[:, 0], spacing, reach_m)
    es, ok_e = _grid_lines(p_uav[:, 1], spacing, reach_m)
    Ln, Le = ns.shape[1], es.shape[1]

    def ends(side: float) -> np.ndarray:       # (K, Ln + Le, 3): one end of every line
        north = np.stack([ns, np.broadcast_to(e0 + side * reach_m, (K, Ln)), np.zeros((K, Ln))],
                         axis=-1)
        east = np.stack([np.broadcast_to(n0 + side * reach_m, (K, Le)), es, np.zeros((K, Le))],
                        axis=-1)
        return np.concatenate([north, east], axis=1)

    p0, p1 = ends(-1.0), ends(+1.0)
    a = np.asarray(optical_axis_ned([att[:, 0], att[:, 1], att[:, 2]], camera.mount),
                   dtype=float).T                                           # (K, 3)

    def depth(p: np.ndarray) -> np.ndarray:
        d = p - p_uav[:, None, :]
        return d[..., 0] * a[:, None, 0] + d[..., 1] * a[:, None, 1] + d[..., 2] * a[:, None, 2]

    q0, q1, keep = _clip_near(p0, p1, depth(p0), depth(p1))
    keep &= np.concatenate([ok_n, ok_e], axis=1)
    cx, cy = camera.principal_point
    pts = np.stack([q0, q1], axis=2).reshape(K, -1, 3)                       # (K, 2S, 3)
    pose = [p_uav[:, i, None] for i in range(3)]
    with np.errstate(invalid="ignore"):    # padding and lines wholly behind: masked below
        uv = project_to_pixels(pose, [att[:, i, None] for i in range(3)],
                               [pts[..., i] for i in range(3)], camera.mount, camera.focal_px,
                               cx, cy)
    seg = np.moveaxis(np.asarray(uv, dtype=float), 0, -1).reshape(K, -1, 4)
    seg, inside = _clip_rect(seg, float(camera.width_px), float(camera.height_px))
    keep &= inside
    return [seg[k][keep[k]] for k in range(K)]
