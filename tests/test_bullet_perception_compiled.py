"""The compiled colour perception against the numpy formulas it replaced (bit for bit).

The references below are the earlier numpy implementations of ``hue_histogram`` and
``colour_mask`` (vectorised over the image with ``rgb_to_hsv``). The compiled loops must give
exactly their results: the pixel counts feed the perceptual field and the masks the
localisation, so any difference would change every physics result. Checked once on all 2^24
8-bit colours (4 threshold sets, 2 min); here on a grid of 37^3 colours that contains every
channel extreme and near-ties, and on random images with column subsets.
"""

import numpy as np
import pytest

from dftseq.bullet.perception import colour_mask, hue_histogram, rgb_to_hsv


def hue_histogram_reference(rgb, hue_bins, min_saturation, min_value):
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    mx = np.maximum(np.maximum(r, g), b)
    mn = np.minimum(np.minimum(r, g), b)
    chroma = mx - mn
    ok = (chroma >= min_saturation * mx) & (mx >= min_value * 255.0) & (chroma > 0)
    width = rgb.shape[1]
    rows, cols = np.nonzero(ok)
    hue = rgb_to_hsv(rgb[rows, cols][None])[0][0]
    bins = np.minimum((hue * hue_bins + 0.5).astype(np.int64) % hue_bins, hue_bins - 1)
    counts = np.bincount(bins * width + cols, minlength=hue_bins * width)
    return counts.reshape(hue_bins, width).astype(np.float64)


def colour_mask_reference(rgb, hue, hue_bins, min_saturation, min_value, half_width=1):
    h, s, v = rgb_to_hsv(rgb)
    ok = (s >= min_saturation) & (v >= min_value) & (s > 0)
    bins = np.minimum((h * hue_bins + 0.5).astype(np.int64) % hue_bins, hue_bins - 1)
    centre = int(round(hue * hue_bins)) % hue_bins
    diff = (bins - centre + hue_bins // 2) % hue_bins - hue_bins // 2
    return ok & (np.abs(diff) <= half_width)


GRID = np.unique(np.r_[np.arange(0, 256, 9), 1, 2, 127, 128, 129, 253, 254, 255]).astype(np.uint8)
THRESHOLDS = [(24, 0.4, 0.3), (12, 0.5, 0.2), (36, 0.0, 0.0), (7, 0.35, 0.25)]


def grid_image():
    """Every (r, g, b) of GRID^3 as an image: rows (r, g), columns b."""
    return np.stack(np.meshgrid(GRID, GRID, GRID, indexing="ij"), -1).reshape(-1, GRID.size, 3)


@pytest.mark.parametrize(("hue_bins", "min_saturation", "min_value"), THRESHOLDS)
def test_hue_histogram_is_the_numpy_formula_on_a_colour_grid(hue_bins, min_saturation,
                                                             min_value):
    img = grid_image()
    got = hue_histogram(img, hue_bins, min_saturation, min_value)
    want = hue_histogram_reference(img, hue_bins, min_saturation, min_value)
    assert want.sum() > 0
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize(("hue_bins", "min_saturation", "min_value"), THRESHOLDS)
@pytest.mark.parametrize("hue", [0.0, 1 / 6, 0.5, 0.66, 0.999])
def test_colour_mask_is_the_numpy_formula_on_a_colour_grid(hue, hue_bins, min_saturation,
                                                           min_value):
    img = grid_image()
    got = colour_mask(img, hue, hue_bins, min_saturation, min_value)
    want = colour_mask_reference(img, hue, hue_bins, min_saturation, min_value)
    assert want.any() and not want.all()
    np.testing.assert_array_equal(got, want)


def test_colour_mask_columns_and_half_width_on_random_images():
    rng = np.random.default_rng(3)
    for _ in range(20):
        img = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
        cols = np.sort(rng.choice(80, rng.integers(1, 80), replace=False))
        hue, hw = rng.random(), int(rng.integers(0, 4))
        got = colour_mask(img, hue, 24, 0.4, 0.3, half_width=hw, columns=cols)
        want = np.zeros((60, 80), dtype=bool)
        want[:, cols] = colour_mask_reference(img[:, cols], hue, 24, 0.4, 0.3, hw)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(hue_histogram(img, 24, 0.4, 0.3),
                                      hue_histogram_reference(img, 24, 0.4, 0.3))
