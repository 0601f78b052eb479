"""Colour-space perception: per-column hue histograms of the camera image (no pybullet).

COSIVINA's ColorExtraction (reference dft.md section 3.6): a pixel counts if its saturation and
value pass thresholds; its hue bin and image column index a [hue x column] count array. The
perceptual field's input is the saturating count plus a Gaussian ridge along the columns at the
target hue, so that only the target colour can reach threshold (the paper, section III).

The per-pixel loops (:func:`hue_histogram`, :func:`colour_mask`) are compiled; they do the
arithmetic of :func:`rgb_to_hsv` in the same order, so they give its results bit for bit
(tested against the numpy formulas on every 8-bit colour).
"""

from __future__ import annotations

import numba
import numpy as np


def rgb_to_hsv(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue in [0, 1), saturation and value of an (h, w, 3) uint8 image."""
    x = rgb.astype(np.float64) / 255.0
    r, g, b = x[..., 0], x[..., 1], x[..., 2]
    mx = x.max(axis=-1)
    mn = x.min(axis=-1)
    d = mx - mn
    safe = np.where(d > 0, d, 1.0)
    hue = np.where(mx == r, (g - b) / safe, np.where(mx == g, 2.0 + (b - r) / safe,
                                                   4.0 + (r - g) / safe))
    hue = np.where(d > 0, (hue / 6.0) % 1.0, 0.0)
    sat = np.where(mx > 0, d / np.where(mx > 0, mx, 1.0), 0.0)
    return hue, sat, mx


def hue_histogram(rgb: np.ndarray, hue_bins: int, min_saturation: float,
                  min_value: float) -> np.ndarray:
    """Counts (hue_bins, width): coloured pixels per hue bin and image column.

    A pixel counts if its chroma (max - min of r, g, b) is >= ``min_saturation`` * max, its
    max >= ``min_value`` * 255 (both tested on the integers) and its chroma > 0; its hue is
    :func:`rgb_to_hsv`'s.
    """
    counts = np.zeros((hue_bins, rgb.shape[1]))
    _hue_counts(np.ascontiguousarray(rgb), int(hue_bins), float(min_saturation),
                float(min_value), counts)
    return counts


@numba.njit(cache=True)
def _hue(r: float, g: float, b: float, mx: float, d: float) -> float:
    """rgb_to_hsv's hue in [0, 1) of one pixel (d = max - min > 0)."""
    if mx == r:
        h = (g - b) / d
    elif mx == g:
        h = 2.0 + (b - r) / d
    else:
        h = 4.0 + (r - g) / d
    return (h / 6.0) % 1.0


@numba.njit(cache=True)
def _bin(hue: float, hue_bins: int) -> int:
    return min(int(hue * hue_bins + 0.5) % hue_bins, hue_bins - 1)


@numba.njit(cache=True)
def _hue_counts(rgb: np.ndarray, hue_bins: int, min_saturation: float, min_value: float,
                counts: np.ndarray) -> None:
    for i in range(rgb.shape[0]):
        for j in range(rgb.shape[1]):
            ri, gi, bi = int(rgb[i, j, 0]), int(rgb[i, j, 1]), int(rgb[i, j, 2])
            mxi, mni = max(ri, gi, bi), min(ri, gi, bi)
            chroma = mxi - mni
            if chroma >= min_saturation * mxi and mxi >= min_value * 255.0 and chroma > 0:
                r, g, b = ri / 255.0, gi / 255.0, bi / 255.0
                mx, mn = max(r, g, b), min(r, g, b)
                counts[_bin(_hue(r, g, b, mx, mx - mn), hue_bins), j] += 1.0


@numba.njit(cache=True)
def _mask_columns(rgb: np.ndarray, columns: np.ndarray, centre: int, hue_bins: int,
                  min_saturation: float, min_value: float, half_width: int,
                  out: np.ndarray) -> None:
    half = hue_bins // 2
    for i in range(rgb.shape[0]):
        for j in columns:
            r, g, b = rgb[i, j, 0] / 255.0, rgb[i, j, 1] / 255.0, rgb[i, j, 2] / 255.0
            mx, mn = max(r, g, b), min(r, g, b)
            d = mx - mn
            s = d / mx if mx > 0 else 0.0
            if s >= min_saturation and mx >= min_value and s > 0:
                diff = (_bin(_hue(r, g, b, mx, d), hue_bins) - centre + half) % hue_bins - half
                out[i, j] = abs(diff) <= half_width


def hue_ridge(hue: float, hue_bins: int, width: int, amplitude: float,
              sigma: float) -> np.ndarray:
    """A Gaussian ridge over the hue axis (periodic), constant along the columns."""
    x = np.arange(hue_bins, dtype=np.float64) - hue * hue_bins
    x = (x + hue_bins / 2.0) % hue_bins - hue_bins / 2.0
    g = amplitude * np.exp(-0.5 * (x / sigma) ** 2)
    return np.repeat(g[:, None], width, axis=1)


def colour_input(counts: np.ndarray, gain: float, saturation_count: float) -> np.ndarray:
    """Saturating input from pixel counts: gain * tanh(count / saturation_count)."""
    return gain * np.tanh(counts / saturation_count)


def column_bearing(column: float, width: int, hfov: float) -> float:
    """Bearing (rad, positive = left) of an image column under a pinhole camera."""
    f = (width / 2.0) / np.tan(hfov / 2.0)
    return float(np.arctan2((width - 1) / 2.0 - column, f))


def horizontal_fov(vfov_deg: float, width: int, height: int) -> float:
    """Horizontal field of view (rad) of a camera with vertical FOV ``vfov_deg``."""
    return float(2.0 * np.arctan(np.tan(np.radians(vfov_deg) / 2.0) * width / height))


def hue_band(counts: np.ndarray, hue: float, half_width: int = 1) -> np.ndarray:
    """Column counts (width,) of the hue bins within ``half_width`` bins of ``hue``."""
    n = counts.shape[0]
    centre = int(round(hue * n)) % n
    rows = [(centre + k) % n for k in range(-half_width, half_width + 1)]
    return counts[rows].sum(axis=0)


def colour_mask(rgb: np.ndarray, hue: float, hue_bins: int, min_saturation: float,
                min_value: float, half_width: int = 1,
                columns: np.ndarray | None = None) -> np.ndarray:
    """Pixels (h, w) whose hue bin lies within ``half_width`` bins of ``hue`` (coloured ones:
    :func:`rgb_to_hsv`'s saturation >= ``min_saturation`` and > 0, value >= ``min_value``);
    only ``columns`` are examined if given (the others are False)."""
    cols = np.arange(rgb.shape[1]) if columns is None else np.asarray(columns, np.int64)
    out = np.zeros(rgb.shape[:2], dtype=bool)
    centre = int(round(hue * hue_bins)) % hue_bins
    _mask_columns(np.ascontiguousarray(rgb), cols, centre, int(hue_bins),
                  float(min_saturation), float(min_value), int(half_width), out)
    return out
