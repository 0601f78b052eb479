"""Colour-space perception: per-column hue histograms of the camera image (no pybullet).

COSIVINA's ColorExtraction (reference dft.md section 3.6): a pixel counts if its saturation and
value pass thresholds; its hue bin and image column index a [hue x column] count array. The
perceptual field's input is the saturating count plus a Gaussian ridge along the columns at the
target hue, so that only the target colour can reach threshold (the paper, section III).
"""

from __future__ import annotations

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

    Saturation and value are tested on the integer image first, so the hue is computed only
    for the few coloured pixels.
    """
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    mx = np.maximum(np.maximum(r, g), b)
    mn = np.minimum(np.minimum(r, g), b)
    chroma = mx - mn  # uint8, mx >= mn
    ok = (chroma >= min_saturation * mx) & (mx >= min_value * 255.0) & (chroma > 0)
    width = rgb.shape[1]
    rows, cols = np.nonzero(ok)
    hue = rgb_to_hsv(rgb[rows, cols][None])[0][0]
    bins = np.minimum((hue * hue_bins + 0.5).astype(np.int64) % hue_bins, hue_bins - 1)
    counts = np.bincount(bins * width + cols, minlength=hue_bins * width)
    return counts.reshape(hue_bins, width).astype(np.float64)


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
    """Pixels (h, w) whose hue bin lies within ``half_width`` bins of ``hue`` (coloured ones);
    only ``columns`` are examined if given (the others are False)."""
    if columns is not None:
        out = np.zeros(rgb.shape[:2], dtype=bool)
        out[:, columns] = colour_mask(rgb[:, columns], hue, hue_bins, min_saturation,
                                      min_value, half_width)
        return out
    h, s, v = rgb_to_hsv(rgb)
    ok = (s >= min_saturation) & (v >= min_value) & (s > 0)
    bins = np.minimum((h * hue_bins + 0.5).astype(np.int64) % hue_bins, hue_bins - 1)
    centre = int(round(hue * hue_bins)) % hue_bins
    diff = (bins - centre + hue_bins // 2) % hue_bins - hue_bins // 2
    return ok & (np.abs(diff) <= half_width)
