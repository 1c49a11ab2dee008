"""Rotations between the paper's frames (Sun & Pack eqs. 7-9) and Euler kinematics (eq. 3).

Frames: inertial / vehicle frame NED; body frame x forward, y right, z down; gimbal frame whose
x axis is the camera's optical axis; camera frame with z along the optical axis, x to the right
of the image and y down the image.

All functions accept numpy scalars/arrays (batched along trailing axes) or CasADi symbols.
"""

from __future__ import annotations

from typing import Any

from boresight._backend import cos, matrix, sin, tan, vector

__all__ = ["R_bv", "R_gb", "R_cg", "euler_rates"]


def R_bv(phi: Any, theta: Any, psi: Any) -> Any:
    """Rotation from the body frame to the vehicle (NED) frame, paper eq. 7 (also eq. 1).

    Parameters
    ----------
    phi, theta, psi : roll, pitch, yaw [rad] (3-2-1 Euler angles).

    Returns
    -------
    3x3 matrix (numpy shape (3, 3, *batch) or CasADi 3x3) with ``v_ned = R_bv @ v_body``.
    """
    cph, sph = cos(phi), sin(phi)
    cth, sth = cos(theta), sin(theta)
    cps, sps = cos(psi), sin(psi)
    return matrix([
        [cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps],
        [cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps],
        [-sth, sph * cth, cph * cth],
    ])


def R_gb(elevation: Any, azimuth: Any = 0.0) -> Any:
    """Camera mount: rotation from the gimbal frame to the body frame, paper eq. 8.

    The mount is the body frame turned by ``azimuth`` about body z (positive to the right) and
    then tilted down by ``elevation`` about the new y axis: ``R_gb = R_z(az) R_y(-el)``. Its
    first column is the optical axis in the body frame,
    ``(cos el cos az, cos el sin az, sin el)``: el = 90 deg looks straight down, 30 deg
    forward-down, 150 deg backward-down, and az = 90 deg with el = 30 deg looks to the right,
    30 deg below the horizon.

    At ``azimuth = 0`` this is exactly the paper's eq. 8. For azimuth != 0 the printed eq. 8
    (which also has a typo, ``sin az`` for ``sin alpha_az``) is not a proper rotation whose first
    column points along the camera; the composition above is, and reduces to it at az = 0.
    """
    ce, se = cos(elevation), sin(elevation)
    ca, sa = cos(azimuth), sin(azimuth)
    return matrix([
        [ca * ce, -sa, -ca * se],
        [sa * ce, ca, -sa * se],
        [se, 0.0, ce],
    ])


def R_cg() -> Any:
    """Rotation from the camera frame to the gimbal frame, paper eq. 9 (a constant).

    Camera z (optical axis) maps to gimbal x, camera x (image right) to gimbal y and camera y
    (image down) to gimbal z.
    """
    return matrix([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def euler_rates(phi: Any, theta: Any, p: Any, q: Any, r: Any) -> Any:
    """Euler angle rates from body rates, paper eq. 3. Singular at ``cos(theta) = 0``.

    Returns the vector ``(phi_dot, theta_dot, psi_dot)``.
    """
    sph, cph = sin(phi), cos(phi)
    cth = cos(theta)
    tth = tan(theta)
    return vector(
        p + sph * tth * q + cph * tth * r,
        cph * q - sph * r,
        (sph * q + cph * r) / cth,
    )
