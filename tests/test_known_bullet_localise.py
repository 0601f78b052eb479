"""Known answers for RGB-D localisation (``dftseq.bullet.localise``) with a camera built
here from the textbook lookAt and perspective matrices (no pybullet): a pixel's world point
follows from the pinhole model, z_world = eye + z (forward + x_ndc tan(fov_x/2) right +
y_ndc tan(fov_y/2) up)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.bullet import localise as loc

W, H, FOV, NEAR, FAR = 80, 60, 60.0, 0.02, 6.0


def look_at(eye, target, up) -> np.ndarray:
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = [-s @ eye, -u @ eye, f @ eye]
    return m


def perspective(fov_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    t = 1.0 / math.tan(math.radians(fov_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = t / aspect, t
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


EYE = np.array([1.0, 2.0, 0.5])


def frame(depth: np.ndarray | None = None) -> loc.RGBD:
    """A camera at EYE looking along +x (world), up +z."""
    d = np.ones((H, W)) if depth is None else depth
    return loc.RGBD(np.zeros((H, W, 3), np.uint8), d, look_at(EYE, EYE + [1, 0, 0], [0, 0, 1]),
                    perspective(FOV, W / H, NEAR, FAR), NEAR, FAR)


def pinhole(row: int, col: int, z: float) -> np.ndarray:
    """The world point at planar depth z of pixel (row, col), by the pinhole model."""
    x_ndc, y_ndc = 2.0 * col / W - 1.0, 1.0 - 2.0 * (row + 1.0) / H
    ty = math.tan(math.radians(FOV) / 2)
    right, up = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    return EYE + z * (np.array([1.0, 0, 0]) + x_ndc * ty * W / H * right + y_ndc * ty * up)


def test_gl_matrix_reads_column_major():
    m = loc.gl_matrix(list(range(16)))
    assert m[0, 1] == 4 and m[1, 0] == 1 and m[3, 2] == 11 and m.dtype == np.float64


def test_metric_depth_and_its_inverse():
    f = frame(np.array([[0.0, 1.0, 0.5]]))
    z = f.metric_depth()
    assert z[0, 0] == pytest.approx(NEAR) and z[0, 1] == pytest.approx(FAR)
    assert z[0, 2] == pytest.approx(FAR * NEAR / (FAR - (FAR - NEAR) * 0.5))
    zs = np.array([0.05, 0.5, 2.0, 5.9])
    buf = loc.buffer_from_metric(zs, NEAR, FAR)
    np.testing.assert_allclose(frame(buf[None, :]).metric_depth()[0], zs, rtol=1e-12)
    # a zero depth is floored (no division by zero) and far beyond the far plane
    assert loc.buffer_from_metric(np.array([0.0]), NEAR, FAR)[0] < -1e6


@pytest.mark.parametrize(("row", "col", "z"), [(29, 40, 2.0), (0, 0, 1.0), (59, 79, 3.5),
                                               (10, 60, 0.7)])
def test_backproject_against_the_pinhole_model(row, col, z):
    f = frame()
    depth = np.full((H, W), z)
    got = loc.backproject(f, np.array([row]), np.array([col]), depth)
    np.testing.assert_allclose(got[0], pinhole(row, col, z), atol=1e-9)
    # the same through the depth buffer itself
    f2 = frame(loc.buffer_from_metric(depth, NEAR, FAR))
    np.testing.assert_allclose(loc.backproject(f2, np.array([row]), np.array([col]))[0],
                               pinhole(row, col, z), atol=1e-9)


def test_points_keep_only_the_columns_the_depth_and_enough_pixels():
    buf = np.ones((H, W))
    buf[20, 10] = buf[21, 10] = buf[20, 50] = loc.buffer_from_metric(np.array(2.0), NEAR, FAR)
    mask = np.zeros((H, W), bool)
    mask[20, 10] = mask[21, 10] = mask[20, 50] = mask[30, 10] = True  # (30, 10): no return
    f = frame(buf)
    pts = loc._points(f, mask, np.array([10]), None, 2)
    np.testing.assert_allclose(pts, [pinhole(20, 10, 2.0), pinhole(21, 10, 2.0)], atol=1e-9)
    assert loc._points(f, mask, np.array([10]), None, 3) is None
    assert loc._points(f, mask, np.array([50]), None, 1).shape == (1, 3)
    assert not mask[:, 11:50].any() and mask.sum() == 4  # the caller's mask is not changed


def test_locate_is_the_median_pushed_behind_along_the_horizontal_ray():
    z = np.full((H, W), 2.0)
    z[30, 40] = 2.4
    mask = np.zeros((H, W), bool)
    mask[28:31, 40] = True
    f = frame(np.where(mask, 0.5, 1.0))
    cols = np.arange(W)
    p = loc.locate(f, mask, cols, EYE, depth=z)
    pts = np.array([pinhole(r, 40, z[r, 40]) for r in (28, 29, 30)])
    np.testing.assert_allclose(p, np.median(pts, axis=0), atol=1e-9)
    q = loc.locate(f, mask, cols, EYE, depth=z, behind=0.1)
    ray = p[:2] - EYE[:2]
    np.testing.assert_allclose(q[:2], p[:2] + 0.1 * ray / np.hypot(*ray), atol=1e-9)
    assert q[2] == pytest.approx(p[2])
    assert loc.locate(f, mask, cols, EYE, depth=z, min_pixels=4) is None
    # an object straight below the eye: no horizontal direction, nothing pushed
    below = loc.locate(f, mask, cols, np.array([*p[:2], 3.0]), depth=z, behind=0.1)
    np.testing.assert_allclose(below, p, atol=1e-12)


def test_in_view_front_back_and_sides():
    f = frame()
    assert loc.in_view(f, EYE + [2.0, 0.0, 0.0])
    assert not loc.in_view(f, EYE + [-2.0, 0.0, 0.0])  # behind the camera
    # the horizontal half-angle is atan(tan(30 deg) * 4/3) = 37.6 deg
    half = math.atan(math.tan(math.radians(30)) * W / H)
    assert loc.in_view(f, EYE + [1.0, math.tan(half) * 0.99, 0.0])
    assert not loc.in_view(f, EYE + [1.0, math.tan(half) * 1.01, 0.0])
    assert loc.in_view(f, EYE + [1.0, 0.0, -math.tan(math.radians(30)) * 0.99])
    assert not loc.in_view(f, EYE + [1.0, 0.0, -math.tan(math.radians(30)) * 1.01])
    assert not loc.in_view(f, EYE + [10.0, 0.0, 0.0])  # beyond the far plane


def test_near_edges_by_hand():
    c = np.array([3.0, 2.0])
    # eye in front on x only: one edge, the near x face at the eye's clipped y
    e = loc.near_edges(c, np.array([1.0, 2.1, 0.5]), 0.2, 0.13)
    assert len(e) == 1
    np.testing.assert_allclose(e[0], [2.8, 2.1, 0.13])
    # eye off a corner: both faces, y clipped to the box
    e = loc.near_edges(c, np.array([4.0, 0.0, 0.5]), 0.2, 0.13)
    np.testing.assert_allclose(e[0], [3.2, 1.8, 0.13])
    np.testing.assert_allclose(e[1], [3.2, 1.8, 0.13])
    # eye exactly on the slab's edge counts as inside; inside the box: no edge
    assert loc.near_edges(c, np.array([2.75, 2.0, 0.5]), 0.25, 0.13) == []
    # inside the slab on x, outside on y: the y face only (x is skipped, not the end)
    e = loc.near_edges(c, np.array([3.1, 5.0, 0.5]), 0.2, 0.13)
    assert len(e) == 1
    np.testing.assert_allclose(e[0], [3.1, 2.2, 0.13])
    assert loc.near_edges(c, np.array([3.0, 2.0, 0.5]), 0.2, 0.13) == []


def _box_pixels(f: loc.RGBD, xs: np.ndarray, ys: np.ndarray, z: float):
    """Mask and metric depth of world points (x, y, z) in the camera (nearest pixel)."""
    mask = np.zeros((H, W), bool)
    depth = np.full((H, W), 10.0)
    for x, y in zip(xs, ys, strict=True):
        p = f.proj @ f.view @ np.array([x, y, z, 1.0])
        ndc = p[:3] / p[3]
        col = int(round((ndc[0] + 1) * W / 2))
        row = int(round((1 - ndc[1]) * H / 2 - 1))
        mask[row, col] = True
        depth[row, col] = x - EYE[0]  # planar depth along +x
    return mask, depth


def box_frame(xs: np.ndarray, ys: np.ndarray, z: float):
    """A frame whose depth buffer holds the points (x, y, z), their mask and metric depth."""
    mask, depth = _box_pixels(frame(), xs, ys, z)
    return frame(np.where(mask, loc.buffer_from_metric(depth, NEAR, FAR), 1.0)), mask, depth


def test_locate_box_from_its_near_extent_and_from_the_middle():
    # the near face of a box (outer half-width 0.2) 1.5 m ahead, seen from straight in front
    ys = np.linspace(1.85, 2.15, 15)
    f, mask, depth = box_frame(np.full(15, EYE[0] + 1.5), ys, 0.4)
    got = loc.locate_box(f, mask, np.arange(W), EYE, 0.2, 0.3, depth=depth, quantile=0.0)
    pts = loc.backproject(f, *np.nonzero(mask), depth)
    assert got[0] == pytest.approx(pts[:, 0].min() + 0.2, abs=1e-9)  # eye below lo in x
    assert got[1] == pytest.approx(0.5 * (pts[:, 1].min() + pts[:, 1].max()), abs=1e-9)
    assert got[2] == pytest.approx(np.median(pts[:, 2]), abs=1e-9)
    # the eye beyond hi in x (the face seen from behind): the centre is half a box before
    # it, and that box's near top edge (x = hi, in front of the camera) is in view
    back = EYE + [1.6, 0.0, 0.0]
    got = loc.locate_box(f, mask, np.arange(W), back, 0.2, 0.3, depth=depth, quantile=0.0)
    assert got[0] == pytest.approx(pts[:, 0].max() - 0.2, abs=1e-9)
    assert loc.locate_box(f, mask, np.arange(W), EYE, 0.2, 0.3, depth=depth,
                          min_pixels=100) is None


def test_locate_box_pixel_count_columns_and_depth_override():
    f, mask, depth = box_frame(np.full(2, EYE[0] + 1.5), np.array([1.95, 2.05]), 0.4)
    cols = np.arange(W)
    assert loc.locate_box(f, mask, cols, EYE, 0.2, 0.3, depth=depth) is not None  # 2 pixels
    assert loc.locate_box(f, mask, cols, EYE, 0.2, 0.3, depth=depth, min_pixels=3) is None
    left = np.nonzero(mask.any(axis=0))[0].min()
    assert loc.locate_box(f, mask, np.array([left]), EYE, 0.2, 0.3, depth=depth) is None
    # the metric depth given overrides the depth buffer (e.g. the noisy depth)
    nearer = depth - 0.3
    got = loc.locate_box(f, mask, cols, EYE, 0.2, 0.3, depth=nearer, quantile=0.0)
    buf = loc.locate_box(f, mask, cols, EYE, 0.2, 0.3, quantile=0.0)
    assert got[0] == pytest.approx(buf[0] - 0.3, abs=1e-6)


def test_locate_box_checks_the_prior_estimates_edge_as_well():
    ys = np.linspace(1.85, 2.15, 15)
    f, mask, depth = box_frame(np.full(15, EYE[0] + 1.5), ys, 0.4)
    cols = np.arange(W)
    ok = loc.locate_box(f, mask, cols, EYE, 0.2, 0.3, depth=depth, quantile=0.0)
    # a prior far to the side: its near edge is outside the image, so the estimate is refused
    prior = np.array([EYE[0] + 1.7, EYE[1] + 3.0, 0.4])
    assert loc.in_view(f, np.array([ok[0] - 0.2, EYE[1], 0.3]))
    assert loc.locate_box(f, mask, cols, EYE, 0.2, 0.3, prior=prior, depth=depth) is None
    near_prior = ok.copy()
    got = loc.locate_box(f, mask, cols, EYE, 0.2, 0.3, prior=near_prior, depth=depth,
                         quantile=0.0)
    np.testing.assert_allclose(got, ok)


def test_locate_box_refuses_when_its_near_wall_is_out_of_view():
    ys = np.linspace(1.85, 2.15, 15)
    f, mask, depth = box_frame(np.full(15, EYE[0] + 1.5), ys, 0.4)
    ok = loc.locate_box(f, mask, np.arange(W), EYE, 0.2, 0.3, depth=depth, quantile=0.0)
    assert ok is not None
    # a prior estimate whose near top edge is far below the image: refused
    prior = np.array([EYE[0] + 0.4, 2.0, 0.0])
    assert loc.locate_box(f, mask, np.arange(W), EYE, 0.2, -2.0, depth=depth,
                          prior=prior, quantile=0.0) is None
    # the eye within the pixels' extent on both axes (above the box): no near edge, refused
    above = np.array([EYE[0] + 1.5, 2.0, 2.0])
    assert loc.locate_box(f, mask, np.arange(W), above, 0.2, 0.3, depth=depth) is None


def test_locate_box_uses_the_quantiles_of_the_extent():
    ys = np.linspace(1.85, 2.15, 31)
    f, mask, depth = box_frame(np.full(31, EYE[0] + 1.5), ys, 0.4)
    pts = loc.backproject(f, *np.nonzero(mask), depth)
    got = loc.locate_box(f, mask, np.arange(W), EYE, 0.2, 0.3, depth=depth, quantile=0.1)
    lo, hi = np.quantile(pts[:, 1], (0.1, 0.9))
    assert got[1] == pytest.approx(0.5 * (lo + hi), abs=1e-12)
    assert loc.cut_by_bottom_edge(mask) is False
    mask[-1, 3] = True
    assert loc.cut_by_bottom_edge(mask) is True
