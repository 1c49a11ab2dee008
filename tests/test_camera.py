import math

import numpy as np
import pytest

from boresight.camera import (
    Camera,
    Mount,
    cos_off_axis,
    ground_point,
    ground_point_batch,
    in_view,
    off_axis_angle,
    optical_axis_body,
    optical_axis_ned,
    project_to_pixels,
)
from boresight.frames import R_bv, R_gb


def eq14(phi, th, psi, el):
    """Paper eq. 14 as printed (azimuth 0)."""
    ce, se = np.cos(el), np.sin(el)
    c, s = np.cos, np.sin
    return np.array([
        ce * c(th) * c(psi) + se * (c(phi) * s(th) * c(psi) + s(phi) * s(psi)),
        ce * c(th) * s(psi) + se * (c(phi) * s(th) * s(psi) - s(phi) * c(psi)),
        -ce * s(th) + se * c(phi) * c(th)])


def random_pose(rng):
    p_u = np.r_[rng.uniform(-300, 300, 2), rng.uniform(-300, -20)]
    att = (rng.uniform(-0.8, 0.8), rng.uniform(-0.5, 0.5), rng.uniform(-np.pi, np.pi))
    return p_u, att


def test_mount_in_degrees_and_its_rotation_is_eq8():
    m = Mount.degrees(30.0, 90.0)
    assert (m.elevation, m.azimuth) == pytest.approx((math.radians(30.0), math.radians(90.0)))
    assert Mount.degrees(60.0).azimuth == 0.0 and Mount(1.0).azimuth == 0.0
    np.testing.assert_allclose(m.R_gb(), R_gb(m.elevation, m.azimuth), atol=0)
    np.testing.assert_allclose(optical_axis_body(m), R_gb(m.elevation, m.azimuth)[:, 0],
                               atol=1e-15)


def test_optical_axis_matches_eq14_and_is_unit():
    rng = np.random.default_rng(0)
    for _ in range(300):
        _, att = random_pose(rng)
        el = rng.uniform(0, np.pi)
        a = optical_axis_ned(att, Mount(el))
        np.testing.assert_allclose(a, eq14(*att, el), atol=1e-12)
        np.testing.assert_allclose(a, R_bv(*att) @ R_gb(el) @ [1, 0, 0], atol=1e-12)
        assert np.linalg.norm(a) == pytest.approx(1.0, abs=1e-12)


def test_off_axis_angle_matches_eq15():
    rng = np.random.default_rng(1)
    for _ in range(300):
        p_u, att = random_pose(rng)
        p_t = np.r_[rng.uniform(-300, 300, 2), 0.0]
        el, az = rng.uniform(0, np.pi), rng.uniform(-np.pi, np.pi)
        los = (p_t - p_u) / np.linalg.norm(p_t - p_u)
        axis = R_bv(*att) @ R_gb(el, az)[:, 0]
        ref = math.acos(np.clip(axis @ los, -1, 1))
        assert off_axis_angle(p_u, att, p_t, Mount(el, az)) == pytest.approx(ref, abs=1e-9)
        assert cos_off_axis(p_u, att, p_t, Mount(el, az)) == pytest.approx(axis @ los, abs=1e-12)


def test_xi_zero_on_axis_and_in_view_boundary():
    p_u = np.array([10.0, -20.0, -150.0])
    att = (0.2, -0.1, 0.7)
    mount = Mount.degrees(60)
    a = optical_axis_ned(att, mount)
    on_axis = p_u + 250.0 * a
    assert off_axis_angle(p_u, att, on_axis, mount) == pytest.approx(0.0, abs=1e-12)
    fov = np.deg2rad(40)
    # rotate the axis by just under / over half the field of view
    perp = np.cross(a, [0, 0, 1.0])
    perp /= np.linalg.norm(perp)
    for delta, seen in [(-1e-6, True), (1e-6, False)]:
        ang = fov / 2 + delta
        d = np.cos(ang) * a + np.sin(ang) * perp
        assert in_view(p_u, att, p_u + 200 * d, mount, fov=fov) is seen
    assert in_view(p_u, att, on_axis, mount, fov=fov, max_range=249.0) is False
    assert in_view(p_u, att, on_axis, mount, fov=fov, max_range=251.0) is True


def test_ground_point_matches_eqs_24_25():
    rng = np.random.default_rng(2)
    n = 0
    while n < 300:
        p_u, att = random_pose(rng)
        el = rng.uniform(0, np.pi)
        a = eq14(*att, el)
        gp = ground_point(p_u, att, Mount(el))
        if a[2] <= 0:
            assert gp is None
            continue
        n_i = a + p_u  # the paper's n_axis^i
        pln = p_u[0] - (n_i[0] - p_u[0]) * p_u[2] / (n_i[2] - p_u[2])
        ple = p_u[1] - (n_i[1] - p_u[1]) * p_u[2] / (n_i[2] - p_u[2])
        np.testing.assert_allclose(gp, [pln, ple, 0.0], atol=1e-9)
        n += 1


def test_ground_point_level_down_looking_is_straight_below():
    gp = ground_point([12.0, -7.0, -120.0], (0.0, 0.0, 1.3), Mount(np.pi / 2))
    np.testing.assert_allclose(gp, [12.0, -7.0, 0.0], atol=1e-12)


def test_ground_point_none_when_axis_at_or_above_horizon():
    assert ground_point([0, 0, -100], (0, 0, 0), Mount(0.0)) is None           # horizontal
    assert ground_point([0, 0, -100], (0, 0.4, 0), Mount.degrees(20)) is None  # nose up 23 deg
    assert ground_point([0, 0, -100], (0, 0.2, 0), Mount.degrees(20)) is not None


def test_ground_point_batch_agrees():
    rng = np.random.default_rng(3)
    P = np.stack([random_pose(rng)[0] for _ in range(50)], axis=1)
    A = rng.uniform(-0.8, 0.8, (3, 50))
    gb = ground_point_batch(P, A, Mount.degrees(45))
    for i in range(50):
        g = ground_point(P[:, i], A[:, i], Mount.degrees(45))
        if g is None:
            assert np.isnan(gb[0, i])
        else:
            np.testing.assert_allclose(gb[:, i], g, atol=1e-9)


def test_pixels_centre_and_cone_inscribed_in_image():
    cam = Camera(Mount(np.pi / 2), fov=np.deg2rad(60), width_px=1280, height_px=960)
    p_u, att = np.array([0, 0, -100.0]), (0.0, 0.0, 0.0)
    np.testing.assert_allclose(cam.pixels(p_u, att, [0, 0, 0]), [640, 480], atol=1e-9)
    # image right is body right (east when heading north); image up is forward (north)
    uv = cam.pixels(p_u, att, [10, 5, 0])
    assert uv[0] > 640 and uv[1] < 480
    # a target on the edge of the cone lands on the edge of the inscribed circle
    half = np.deg2rad(30) - 1e-9
    for ang in np.linspace(0, 2 * np.pi, 13):
        tgt = [100 * np.tan(half) * np.cos(ang), 100 * np.tan(half) * np.sin(ang), 0]
        uv = cam.pixels(p_u, att, tgt)
        assert uv is not None
        assert np.hypot(uv[0] - 640, uv[1] - 480) == pytest.approx(480, abs=1e-3)
        assert 0 <= uv[0] <= 1280 and 0 <= uv[1] <= 960
    assert cam.pixels(p_u, att, [200, 0, 0]) is None  # out of the cone


def test_projection_inverts_to_line_of_sight():
    rng = np.random.default_rng(4)
    cam = Camera(Mount(np.deg2rad(70), 0.3), fov=np.deg2rad(50))
    for _ in range(50):
        p_u, att = random_pose(rng)
        a = optical_axis_ned(att, cam.mount)
        tgt = p_u + 150 * (a + 0.2 * rng.normal(size=3))
        uv = project_to_pixels(p_u, att, tgt, cam.mount, cam.focal_px, *cam.principal_point)
        if uv is None:
            continue
        cx, cy = cam.principal_point
        ray_c = np.array([(uv[0] - cx) / cam.focal_px, (uv[1] - cy) / cam.focal_px, 1.0])
        R = R_bv(*att) @ R_gb(cam.mount.elevation, cam.mount.azimuth) @ np.array(
            [[0, 0, 1], [1, 0, 0], [0, 1, 0.0]])
        ray = R @ ray_c
        los = tgt - p_u
        np.testing.assert_allclose(ray / np.linalg.norm(ray), los / np.linalg.norm(los),
                                   atol=1e-9)


def test_numeric_projection_has_the_bits_of_the_component_formula():
    """The numpy path of project_to_pixels rotates three components at once; it must give the
    exact bits of the component-by-component formula (eqs. 7-9 written out), over every batch
    shape the filters use."""
    from boresight.camera import project_to_pixels
    from boresight.frames import R_bv, R_cg, R_gb

    def reference(p, att, tg, el, az, f, cx, cy):
        R_b, R_g, R_c = R_bv(*att), R_gb(el, az), R_cg()
        d = [tg[i] - p[i] for i in range(3)]
        d_b = [R_b[0, j] * d[0] + R_b[1, j] * d[1] + R_b[2, j] * d[2] for j in range(3)]
        d_g = [R_g[0, j] * d_b[0] + R_g[1, j] * d_b[1] + R_g[2, j] * d_b[2] for j in range(3)]
        xc, yc, zc = (float(R_c[0, j]) * d_g[0] + float(R_c[1, j]) * d_g[1]
                      + float(R_c[2, j]) * d_g[2] for j in range(3))
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack(np.broadcast_arrays(cx + f * xc / zc, cy + f * yc / zc))
        return np.where(zc <= 1e-9, np.nan, uv)

    rng = np.random.default_rng(5)
    for k in range(400):
        el, az = rng.uniform(0.0, math.pi), rng.uniform(-math.pi, math.pi) * (k % 2)
        p = np.r_[rng.normal(0.0, 100.0, 2), -150.0]
        att = rng.normal(0.0, 0.5, 3 if k % 4 < 2 else (3, 9))
        tg = rng.normal(0.0, 100.0, 3 if k % 4 in (0, 3) else (3, 9))
        if k % 4 >= 2:
            p = p[:, None] + rng.normal(0.0, 1.0, (3, 9))
        got = project_to_pixels(p, list(att), tg, Mount(el, az), 800.0, 320.0, 240.0)
        want = reference(p, list(att), tg, el, az, 800.0, 320.0, 240.0)
        if got is None:
            assert np.all(np.isnan(want))
        else:
            assert np.array_equal(np.asarray(got), want.reshape(np.shape(got)), equal_nan=True)


def test_one_pose_is_compiled_with_the_numbers_of_the_batched_numpy_path():
    """camera_native evaluates one pose and a few targets: the same pixels (bit for bit), the
    same off-axis angle and range (to rounding) and visibility as numpy's batched path, which
    takes everything else (batched poses, many targets)."""
    from boresight import camera_native

    rng = np.random.default_rng(11)
    for k in range(300):
        m = Mount(rng.uniform(0.2, 2.9), rng.uniform(-1.5, 1.5) * (k % 2))
        p = np.r_[rng.normal(0.0, 100.0, 2), -rng.uniform(50.0, 400.0)]
        att = rng.normal(0.0, 0.4, 3)
        n = int(rng.integers(1, 12))
        tg = np.vstack([rng.normal(0.0, 200.0, (2, n)), np.zeros(n)])
        fast = camera_native.frame(p, att, tg, m, 800.0, 640.0, 480.0)
        assert fast is not None and fast.shape == (5, n)
        P, A = np.repeat(p[:, None], n, 1), np.repeat(att[:, None], n, 1)   # numpy's path
        want_uv = project_to_pixels(P, A, tg, m, 800.0, 640.0, 480.0)
        got_uv = project_to_pixels(p, att, tg, m, 800.0, 640.0, 480.0)
        assert np.array_equal(got_uv, want_uv, equal_nan=True)
        assert np.array_equal(np.isnan(want_uv[0]), fast[2] <= 1e-9)
        np.testing.assert_allclose(off_axis_angle(p, att, tg, m), off_axis_angle(P, A, tg, m),
                                   rtol=0.0, atol=1e-14)
        np.testing.assert_allclose(fast[4], np.linalg.norm(tg - p[:, None], axis=0),
                                   rtol=1e-15)
        cam = Camera(m, fov=math.radians(60.0), max_range=300.0)
        assert np.array_equal(cam.sees(p, att, tg), in_view(P, A, tg, m, fov=cam.fov,
                                                               max_range=300.0))
        one = tg[:, 0]
        assert off_axis_angle(p, att, one, m) == pytest.approx(float(fast[3, 0]), abs=0.0)
        assert isinstance(cam.sees(p, att, one), bool)
    # what is not one numeric pose with a few targets is left to numpy
    assert camera_native.frame(P, A, tg, m) is None
    assert camera_native.frame(p, att, np.zeros((3, camera_native.MAX_TARGETS + 1)), m) is None
    import casadi as ca

    assert camera_native.frame(ca.SX.sym("p", 3), att, tg, m) is None
