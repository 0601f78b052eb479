"""RGB-D localisation: image pixels -> 3-D points in the world frame (pure numpy).

The depth buffer d in [0, 1] of an OpenGL-style camera (pybullet's TinyRenderer) is turned back
into world points through the inverse of projection x view (reference perception-motor.md
section 1): pixel (row v, column u) of an H x W image has NDC x = 2u/W - 1, y = 1 - 2(v+1)/H,
z = 2d - 1, and X_h = (P V)^-1 [x, y, z, 1], X = X_h[:3] / X_h[3]. The object that a perceptual
peak stands for is located from the pixels of its colour in the peak's image columns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RGBD:
    """One camera frame: colour, raw depth buffer and the matrices that made it."""

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) depth buffer in [0, 1] (1 = background)
    view: np.ndarray  # (4, 4) view matrix (numpy row-major)
    proj: np.ndarray  # (4, 4) projection matrix
    near: float
    far: float

    def metric_depth(self) -> np.ndarray:
        """Planar depth along the optical axis in metres: z = f n / (f - (f - n) d)."""
        n, f = self.near, self.far
        return f * n / (f - (f - n) * self.depth)


def gl_matrix(m: tuple[float, ...] | list[float]) -> np.ndarray:
    """A 16-float column-major OpenGL matrix as a numpy (4, 4) array."""
    return np.reshape(np.asarray(m, dtype=np.float64), (4, 4), order="F")


def buffer_from_metric(z: np.ndarray, near: float, far: float) -> np.ndarray:
    """The depth buffer value of metric planar depth ``z`` (inverse of ``metric_depth``)."""
    return (far - far * near / np.maximum(z, 1e-9)) / (far - near)


def backproject(frame: RGBD, rows: np.ndarray, cols: np.ndarray,
                depth: np.ndarray | None = None) -> np.ndarray:
    """World points (n, 3) of pixels (rows, cols); ``depth`` overrides the buffer (metric)."""
    h, w = frame.depth.shape
    d = frame.depth[rows, cols] if depth is None else buffer_from_metric(
        depth[rows, cols], frame.near, frame.far)
    inv = np.linalg.inv(frame.proj @ frame.view)
    ndc = np.stack([2.0 * cols / w - 1.0, 1.0 - 2.0 * (rows + 1.0) / h, 2.0 * d - 1.0,
                    np.ones(rows.size)], axis=-1)
    x = ndc @ inv.T
    return x[:, :3] / x[:, 3:]


def cut_by_bottom_edge(mask: np.ndarray) -> bool:
    """Whether the object's pixels reach the image's bottom row: part of it is below the
    view, and its visible pixels' median is biased towards the far side (a block on the floor
    that the approach brings close was located 4 cm behind and 2 cm above its centre)."""
    return bool(mask[-1].any())


def _points(frame: RGBD, mask: np.ndarray, columns: np.ndarray, depth: np.ndarray | None,
            min_pixels: int) -> np.ndarray | None:
    """World points (N, 3) of the ``mask`` pixels within image ``columns`` that have a depth
    return, or None if fewer than ``min_pixels``."""
    sel = np.zeros_like(mask)
    sel[:, columns] = mask[:, columns]
    sel &= frame.depth < 1.0
    rows, cols = np.nonzero(sel)
    if rows.size < min_pixels:
        return None
    return backproject(frame, rows, cols, depth)


def locate(frame: RGBD, mask: np.ndarray, columns: np.ndarray, eye: np.ndarray,
           depth: np.ndarray | None = None, behind: float = 0.0,
           min_pixels: int = 2) -> np.ndarray | None:
    """World (x, y, z) of the object whose pixels are ``mask`` within image ``columns``.

    The median of the back-projected pixels (the visible surface), pushed ``behind`` metres
    further along the horizontal viewing direction (a cube's centre lies half an edge behind
    its front face). None if fewer than ``min_pixels`` pixels qualify.
    """
    pts = _points(frame, mask, columns, depth, min_pixels)
    if pts is None:
        return None
    p = np.median(pts, axis=0)
    ray = p[:2] - eye[:2]
    norm = float(np.hypot(*ray))
    if behind and norm > 1e-6:
        p[:2] += behind * ray / norm
    return p


def in_view(frame: RGBD, point: np.ndarray) -> bool:
    """Whether world ``point`` projects into the image (in front of the near plane)."""
    x = frame.proj @ frame.view @ np.append(point, 1.0)
    if x[3] <= 0:
        return False
    ndc = x[:3] / x[3]
    return bool(np.all(np.abs(ndc) <= 1.0))


def near_edges(centre: np.ndarray, eye: np.ndarray, half_outer: float,
               height: float) -> list[np.ndarray]:
    """The points of an axis-aligned box's near walls' top edges nearest to ``eye`` (one per
    axis on which the eye is outside the box)."""
    out = []
    for a in range(2):
        d = eye[a] - centre[a]
        if abs(d) <= half_outer:
            continue
        p = np.array([0.0, 0.0, height])
        p[a] = centre[a] + np.sign(d) * half_outer
        b = 1 - a
        p[b] = np.clip(eye[b], centre[b] - half_outer, centre[b] + half_outer)
        out.append(p)
    return out


def locate_box(frame: RGBD, mask: np.ndarray, columns: np.ndarray, eye: np.ndarray,
               half_outer: float, height: float, prior: np.ndarray | None = None,
               depth: np.ndarray | None = None, quantile: float = 0.02,
               min_pixels: int = 2) -> np.ndarray | None:
    """World (x, y, z) of the centre of an axis-aligned open box (outer half-width
    ``half_outer``, walls ``height`` high) whose pixels are ``mask`` in ``columns``, at every
    range its near walls are in view.

    Per world axis, from the back-projected pixels' extent [lo, hi] (``quantile`` and
    1 - ``quantile``): the eye outside that slab sees the box's near outer face there (from
    afar), or that wall's top edge (close up, looking over it at the far wall's inside), so
    the centre is ``half_outer`` beyond the near extent; the eye inside the slab sees both
    side walls, so the centre is the middle of the extent. z is the pixels' median height.
    None if fewer than ``min_pixels`` pixels qualify, or if the near top edge of the box
    found - or of the ``prior`` estimate - is outside the image, or the eye is above the box:
    then the nearest pixels seen are inside the box (the near wall is under the camera).
    """
    pts = _points(frame, mask, columns, depth, min_pixels)
    if pts is None:
        return None
    centre = np.median(pts, axis=0)
    for a in range(2):
        lo, hi = np.quantile(pts[:, a], (quantile, 1.0 - quantile))
        if eye[a] < lo:
            centre[a] = lo + half_outer
        elif eye[a] > hi:
            centre[a] = hi - half_outer
        else:
            centre[a] = 0.5 * (lo + hi)
    for c in (centre,) if prior is None else (centre, prior):
        edges = near_edges(c, eye, half_outer, height)
        if not edges or not all(in_view(frame, p) for p in edges):
            return None
    return centre
