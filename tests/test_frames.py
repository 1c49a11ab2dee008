import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boresight.frames import R_bv, R_cg, R_gb, euler_rates

angle = st.floats(-np.pi, np.pi, allow_nan=False)
pitch = st.floats(-1.4, 1.4, allow_nan=False)


def Rx(a):
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def Ry(a):
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def Rz(a):
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


@settings(max_examples=200, deadline=None)
@given(angle, pitch, angle)
def test_R_bv_is_321_euler_rotation(phi, theta, psi):
    R = R_bv(phi, theta, psi)
    np.testing.assert_allclose(R, Rz(psi) @ Ry(theta) @ Rx(phi), atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.floats(0, np.pi), angle)
def test_R_gb_orthonormal_and_first_column_is_axis(el, az):
    R = R_gb(el, az)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(
        R[:, 0], [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], atol=1e-12)


@pytest.mark.parametrize("el", np.deg2rad([0, 30, 60, 90, 120, 150]))
def test_R_gb_equals_paper_eq8_at_zero_azimuth(el):
    ce, se = np.cos(el), np.sin(el)
    paper = np.array([[ce, 0, -se], [0, 1, 0], [se, 0, ce]])  # eq. 8 with alpha_az = 0
    np.testing.assert_allclose(R_gb(el, 0.0), paper, atol=1e-15)


def test_R_cg_maps_camera_z_to_optical_axis():
    R = R_cg()
    np.testing.assert_array_equal(R @ [0, 0, 1], [1, 0, 0])
    np.testing.assert_array_equal(R @ [1, 0, 0], [0, 1, 0])
    np.testing.assert_allclose(R @ R.T, np.eye(3))


def test_mount_directions():
    down = R_gb(np.pi / 2)[:, 0]
    np.testing.assert_allclose(down, [0, 0, 1], atol=1e-15)
    right = R_gb(np.deg2rad(30), np.pi / 2)[:, 0]
    np.testing.assert_allclose(right, [0, np.cos(np.pi / 6), 0.5], atol=1e-15)
    back = R_gb(np.deg2rad(150))[:, 0]
    assert back[0] < 0 and back[2] > 0


@settings(max_examples=100, deadline=None)
@given(angle, pitch, st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2))
def test_euler_rates_match_eq3_matrix(phi, theta, p, q, r):
    M = np.array([
        [1, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)],
        [0, np.cos(phi), -np.sin(phi)],
        [0, np.sin(phi) / np.cos(theta), np.cos(phi) / np.cos(theta)]])
    np.testing.assert_allclose(euler_rates(phi, theta, p, q, r), M @ [p, q, r], atol=1e-9)


def test_batched_rotations_match_single():
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 1, (3, 7))
    R = R_bv(a[0], a[1], a[2])
    assert R.shape == (3, 3, 7)
    for i in range(7):
        np.testing.assert_allclose(R[:, :, i], R_bv(*a[:, i]), atol=1e-15)


def test_public_api_exports_resolve():
    import boresight

    for name in boresight.__all__:
        assert getattr(boresight, name) is not None
