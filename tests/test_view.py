"""The camera's view: cone edge in the image, ground grid, target pixels (boresight.view)."""

import math

import numpy as np
import pytest

from boresight.camera import Camera, Mount, optical_axis_ned
from boresight.view import (
    footprint,
    footprints,
    fov_circle_px,
    grid_spacing,
    ground_grid_px,
    ground_grids_px,
    target_pixels,
)

CAMS = [Camera(Mount(math.radians(90), 0.0), fov=math.radians(60)),
        Camera(Mount(math.radians(35), math.radians(80)), fov=math.radians(40), width_px=800,
               height_px=800),
        Camera(Mount(math.radians(120), 0.0), fov=math.radians(70))]


def _pose(rng):
    p = np.r_[rng.uniform(-200, 200, 2), -rng.uniform(60, 300)]
    att = np.r_[rng.uniform(-0.6, 0.6), rng.uniform(-0.3, 0.3), rng.uniform(-math.pi, math.pi)]
    return p, att


@pytest.mark.parametrize("cam", CAMS)
def test_a_target_on_the_cone_edge_projects_onto_the_fov_circle(cam):
    rng = np.random.default_rng(1)
    cx, cy, r = fov_circle_px(cam)
    for _ in range(20):
        p, att = _pose(rng)
        a = np.asarray(optical_axis_ned(att, cam.mount), float)
        e1 = np.cross(a, [0.3, -0.2, 0.9])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(a, e1)
        ang = rng.uniform(0, 2 * math.pi)
        ray = (math.cos(cam.fov / 2) * a
               + math.sin(cam.fov / 2) * (math.cos(ang) * e1 + math.sin(ang) * e2))
        tgt = p + rng.uniform(50, 500) * ray
        uv = target_pixels(p[None], att[None], tgt[None], cam)[0]
        assert math.hypot(uv[0] - cx, uv[1] - cy) == pytest.approx(r, rel=1e-9)
        inside = p + 300 * (0.9 * a + 0.1 * ray) / np.linalg.norm(0.9 * a + 0.1 * ray)
        uv_in = target_pixels(p[None], att[None], inside[None], cam)[0]
        assert math.hypot(uv_in[0] - cx, uv_in[1] - cy) < r


def test_target_pixels_agree_with_the_camera_and_mark_behind_the_camera():
    cam = CAMS[0]
    p, att = np.array([0.0, 0.0, -100.0]), np.zeros(3)
    tgt = np.array([[10.0, -20.0, 0.0], [0.0, 0.0, -300.0]])   # below, and above the aircraft
    uv = target_pixels(np.tile(p, (2, 1)), np.tile(att, (2, 1)), tgt, cam)
    np.testing.assert_allclose(uv[0], cam.pixels(p, att, tgt[0]), rtol=1e-12)
    assert np.all(np.isnan(uv[1]))


@pytest.mark.parametrize("cam", CAMS)
def test_ground_grid_segments_are_the_projected_grid_lines_inside_the_image(cam):
    rng = np.random.default_rng(7)
    spacing, reach = 50.0, 600.0
    checked = 0
    for _ in range(15):
        p, att = _pose(rng)
        seg = ground_grid_px(p, att, cam, spacing, reach)
        ends = seg.reshape(-1, 2)
        assert np.all((ends >= -1e-6) & (ends <= [cam.width_px + 1e-6, cam.height_px + 1e-6]))
        # points of grid lines in view must lie on a returned segment (and nowhere else)
        a = np.asarray(optical_axis_ned(att, cam.mount), float)
        s = np.linspace(-reach, reach, 121)
        for north in spacing * np.arange(math.ceil((p[0] - reach) / spacing),
                                         math.floor((p[0] + reach) / spacing) + 1):
            pts = np.column_stack([np.full_like(s, north), p[1] + s, np.zeros_like(s)])
            front = (pts - p) @ a >= 2.0
            uv = target_pixels(np.tile(p, (len(pts), 1)), np.tile(att, (len(pts), 1)), pts, cam)
            shown = front & (uv[:, 0] > 1) & (uv[:, 0] < cam.width_px - 1) & \
                (uv[:, 1] > 1) & (uv[:, 1] < cam.height_px - 1)
            for q in uv[shown]:
                d0, d1 = seg[:, 0:2], seg[:, 2:4]
                t = np.clip(np.sum((q - d0) * (d1 - d0), 1) / np.sum((d1 - d0) ** 2, 1), 0, 1)
                dist = np.linalg.norm(d0 + t[:, None] * (d1 - d0) - q, axis=1)
                assert dist.min() < 1e-6 * max(1.0, np.abs(q).max())
                checked += 1
    assert checked > 200    # the property was tested on many points


def test_ground_grid_is_empty_when_the_camera_looks_at_the_sky():
    cam = Camera(Mount(math.radians(-30), 0.0), fov=math.radians(40))
    seg = ground_grid_px(np.array([0.0, 0.0, -100.0]), np.zeros(3), cam, 50.0, 500.0)
    assert seg.shape == (0, 4)


def test_grid_spacing_is_round_and_gives_a_few_lines():
    for reach in (60, 400, 600, 2500):
        s = grid_spacing(reach)
        assert 3 <= reach / s <= 12
        assert s / 10 ** math.floor(math.log10(s)) in (1.0, 2.0, 2.5, 5.0)


@pytest.mark.parametrize("cam", CAMS)
def test_many_poses_at_once_draw_what_each_pose_draws_alone(cam):
    """The report draws every sample's footprint and grid in one batch: the poses of a batch
    (whose grids differ in their number of lines, padded) must not change one another's."""
    rng = np.random.default_rng(11)
    poses = [_pose(rng) for _ in range(12)]
    P, A = np.array([p for p, _ in poses]), np.array([a for _, a in poses])
    spacing, reach = 40.0, 500.0
    grids = ground_grids_px(P, A, cam, spacing, reach)
    polys = footprints(P, A, cam, 16, max_range=reach)
    assert len(grids) == len(poses) and polys.shape == (12, 16, 2)
    lines = set()
    for k, (p, att) in enumerate(poses):
        alone = ground_grid_px(p, att, cam, spacing, reach)
        # the same arithmetic; numpy's vector sine and cosine may round a batch's last bit
        np.testing.assert_allclose(grids[k], alone, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(polys[k], footprint(p, att, cam, 16, max_range=reach),
                                   rtol=1e-12, atol=1e-9)
        lines.add(len(alone))
    assert len(lines) > 1          # the batch did pad grids of different sizes
