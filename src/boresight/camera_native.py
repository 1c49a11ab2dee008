"""The camera's per-frame geometry, compiled: one numeric pose and a few targets.

Every camera frame of a run asks the same questions of one aircraft pose -- where does the
target project (eqs. 7-9), how far off the optical axis is it (eq. 15), how far away -- once for
the detector and once per sigma point for the filter. Evaluated by numpy on 3-vectors each
answer costs ~80 us of array overhead, about a tenth of a 100-s run. :func:`frame` evaluates
the same functions of :mod:`boresight.camera` (:func:`~boresight.camera.camera_coordinates`,
:func:`~boresight.camera.off_axis_of`), traced with CasADi symbols and compiled to C
(:mod:`boresight._native`, exact arithmetic), in ~10 us; :mod:`boresight.camera` calls it for
one pose and up to :data:`MAX_TARGETS` targets, numpy does the rest (batched poses, the report's
thousands of frames). The mount and the intrinsics are inputs, so one library per number of
targets serves every camera.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np

from boresight._backend import is_symbolic
from boresight._native import native

__all__ = ["MAX_TARGETS", "frame"]

#: the most targets (columns) one compiled call takes
MAX_TARGETS = 32


@functools.cache
def _function(n: int) -> Any:
    """The compiled frame geometry of ``n`` targets:
    ``(p_uav (3), attitude (3), targets (3, n), R_gb (3, 3), axis_body (3), (f, cx, cy))
    -> (u, v, z_c, xi, range)`` as rows of a ``(5, n)`` array."""
    import casadi as ca

    from boresight._backend import matvec, sqrt
    from boresight.camera import camera_coordinates, off_axis_of
    from boresight.frames import R_bv

    p, att, tg = ca.SX.sym("p", 3), ca.SX.sym("att", 3), ca.SX.sym("t", 3, n)
    gb, axis_b, k = ca.SX.sym("R_gb", 3, 3), ca.SX.sym("axis", 3), ca.SX.sym("k", 3)
    a = [att[0], att[1], att[2]]
    t = [tg[i, :] for i in range(3)]
    x_c, y_c, z_c = camera_coordinates(p, a, t, gb)
    d = [t[i] - p[i] for i in range(3)]
    xi = off_axis_of(matvec(R_bv(*a), axis_b), d)
    rng = sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    out = ca.vertcat(k[1] + k[0] * x_c / z_c, k[2] + k[0] * y_c / z_c, z_c, xi, rng)
    return native(ca.Function(f"camera_frame_{n}", [p, att, tg, gb, axis_b, k], [out]))


@functools.lru_cache(maxsize=64)
def _mount_inputs(elevation: float, azimuth: float) -> tuple[np.ndarray, np.ndarray]:
    from boresight.camera import Mount, _mount_matrix, optical_axis_body

    m = Mount(elevation, azimuth)
    return np.asarray(_mount_matrix(m)), np.asarray(optical_axis_body(m), dtype=float)


def frame(p_uav_ned: Any, attitude: Sequence[Any], p_target_ned: Any, mount: Any,
          focal_px: float = 1.0, cx: float = 0.0, cy: float = 0.0) -> np.ndarray | None:
    """Rows ``(u, v, z_c, xi, range)`` of the targets ``p_target_ned`` ((3,) or (3, n)) seen
    from one pose, shape ``(5, n)`` (``n = 1`` for one target), or None unless the pose is one
    numeric pose, the mount numeric and ``n <= MAX_TARGETS`` (the caller evaluates numpy then).
    ``u, v`` are meaningless where ``z_c <= 0`` (behind the camera): the caller decides."""
    if is_symbolic(p_uav_ned, p_target_ned, mount.elevation, mount.azimuth, *attitude):
        return None
    try:
        p = np.asarray(p_uav_ned, dtype=float)
        att = np.asarray(attitude, dtype=float)
        tg = np.asarray(p_target_ned, dtype=float)
        el, az = float(mount.elevation), float(mount.azimuth)
    except (TypeError, ValueError):     # ragged batches
        return None
    if p.shape != (3,) or att.shape != (3,) or tg.ndim not in (1, 2) or tg.shape[0] != 3:
        return None
    n = 1 if tg.ndim == 1 else tg.shape[1]
    if not 1 <= n <= MAX_TARGETS:
        return None
    gb, axis = _mount_inputs(el, az)
    out = _function(n)(p, att, tg, gb, axis, (focal_px, cx, cy))
    return np.asarray(out, dtype=float).reshape(5, n)
