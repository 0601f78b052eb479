"""Known answers for the demo's multi-panel frame (``dftseq.bullet.panels``): the layout's
pixel rows, the colour tables, the sigmoid, the peak finder, the runs of the strip chart and
pixels of a composed frame (panel fills, the peak's box, the chart's traces and ticks)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dftseq.bullet import panels as pn
from dftseq.bullet.panels import FrameData, Layout

# Layout: header 18, views 240, header 18, field 96 + status 90, header 18, rows of 26, axis 16
HEAT_Y, STATUS_Y, CHART_Y = 18 + 240 + 18, 18 + 240 + 18 + 96, 18 + 240 + 18 + 96 + 90 + 18


def test_sizes_and_colours():
    assert (pn.WIDTH, pn.HALF, pn.HEADER, pn.VIEW_H, pn.HEAT_H) == (640, 320, 18, 240, 96)
    assert (pn.STATUS_H, pn.INSET_W, pn.INSET_H) == (90, 304, 186)
    assert (pn.ROW_H, pn.LABEL_W, pn.AXIS_H, pn.WINDOW_S) == (26, 118, 16, 12.0)
    assert (pn.BETA, pn.VISIBLE, pn.U_RANGE) == (4.0, 0.02, (-8.0, 4.0))
    assert (pn.BG, pn.PANEL, pn.TEXT, pn.DIM) == ((24, 26, 32), (34, 37, 45), (228, 230, 235),
                                                  (140, 146, 158))
    assert (pn.INTENTION, pn.COS, pn.COD) == ((86, 140, 230), (80, 210, 110), (240, 80, 70))
    assert (pn.ACTIVE_ROW, pn.PEAK, pn.NO_RETURN) == ((52, 58, 74), (255, 255, 255),
                                                      (46, 50, 62))


def test_layout_rows():
    assert (Layout.views_y, Layout.heat_y, Layout.status_y) == (18, HEAT_Y, STATUS_Y)
    assert (Layout.inset_y, Layout.chart_y) == (HEAT_Y, CHART_Y)
    assert (HEAT_Y, STATUS_Y, CHART_Y) == (276, 372, 480)
    assert Layout(3).height == 480 + 3 * 26 + 16 == 574
    assert Layout(0).height == 496 and Layout(1).height == 522


def test_fonts_are_dejavu_and_cached():
    f, b = pn.font(11), pn.font(11, bold=True)
    assert f.size == 11 and Path(f.path).name == "DejaVuSans.ttf"
    assert Path(b.path).name == "DejaVuSans-Bold.ttf" and pn.font(11) is f
    assert pn.font(13, True).size == 13
    dirs = pn._font_dirs()
    assert len(dirs) == 2 and dirs[0].parts[-2:] == ("fonts", "ttf")
    assert dirs[1] == Path("/usr/share/fonts/truetype/dejavu")


def test_logistic_has_beta_4_and_is_clipped_at_20():
    assert pn.logistic(np.array(0.0)) == 0.5
    assert pn.logistic(np.array(1.0)) == 1.0 / (1.0 + math.exp(-4.0))
    assert pn.logistic(np.array(-0.5)) == 1.0 / (1.0 + math.exp(2.0))
    assert pn.logistic(np.array(-100.0)) == 1.0 / (1.0 + math.exp(80.0))
    assert pn.logistic(np.array(-20.0)) == 1.0 / (1.0 + math.exp(80.0))
    assert pn.logistic(np.array(-19.0)) == 1.0 / (1.0 + math.exp(76.0))


def test_magma_table_ends():
    m = pn._magma()
    assert m.shape == (256, 3) and m.dtype == np.uint8
    assert m[0].tolist() == [0, 0, 3] and m[255].tolist() == [251, 252, 191]


def test_heat_map_scales_u_over_its_range_row_0_on_top():
    u = np.array([[-8.0, 4.0], [-20.0, -2.0]])
    img = pn.heat_map(u, (4, 2))
    m = pn._magma()
    assert img.shape == (2, 4, 3)
    assert img[0, 0].tolist() == m[0].tolist() and img[0, 1].tolist() == m[0].tolist()
    assert img[0, 2].tolist() == m[255].tolist() and img[0, 3].tolist() == m[255].tolist()
    assert img[1, 0].tolist() == m[0].tolist()
    assert img[1, 3].tolist() == m[127].tolist()  # (6 / 12) * 255 = 127.5
    assert pn.heat_map(np.array([[100.0]]), (1, 1))[0, 0].tolist() == m[255].tolist()
    assert pn.heat_map(np.array([[-7.0]]), (1, 1))[0, 0].tolist() == m[21].tolist()


def test_hue_strip_rows():
    img = pn.hue_strip(4, (2, 8))
    assert img.shape == (8, 2, 3)
    # hue 1/8: (v, t, p) = (0.95, 0.95 (1 - 0.9 * 0.25), 0.95 * 0.1) -> 242, 187, 24
    assert img[0, 0].tolist() == [242, 187, 24] and img[1, 1].tolist() == [242, 187, 24]
    # hue 5/8: (p, q, v) with f = 0.75: q = 0.95 (1 - 0.675) -> 24, 78, 242
    assert img[5, 0].tolist() == [24, 78, 242]
    assert img[7, 1].tolist() == img[6, 0].tolist() != img[5, 0].tolist()


@pytest.mark.parametrize(("profile", "threshold", "want"), [
    ([0.0, 0.6, 0.9, 0.6, 0.0, 0.0], 0.5, (1, 3, 2)),
    ([0.6, 1.0, 0.0, 0.0], 0.5, (0, 1, 1)),  # centre round(1.0 / 1.6)
    ([0.9, 0.6, 0.0, 0.0, 0.0], 0.5, (0, 1, 0)),  # round(0.6 / 1.5)
    ([0.5, 0.5, 0.0], 0.5, None),  # not above the threshold
    ([0.0, 0.2, 0.3, 0.0], 0.1, (1, 2, 2)),  # round(0.6 / 0.5)
    ([0.0, 0.0], 0.5, None),
])
def test_peak_columns(profile, threshold, want):
    got = pn.peak_columns(np.array(profile), threshold)
    assert got == want
    if got is not None:
        assert all(type(v) is int for v in got)


def test_no_return_needs_the_far_plane_and_a_white_background():
    rgb = np.array([[[255, 255, 255], [200, 200, 200], [199, 255, 255], [255, 255, 255]]],
                   dtype=np.uint8)
    depth = np.array([[1.0, 1.0 - 1e-6, 1.0, 1.0 - 2e-6]])
    assert pn.no_return(rgb, depth).tolist() == [[True, True, False, False]]
    assert pn.no_return(rgb, depth, far=0.5, background=250).tolist() == [[True, False, False,
                                                                            True]]


def _frame(**kw) -> FrameData:
    base = {"t": 5.0, "scene": np.full((30, 40, 3), (10, 200, 30), dtype=np.uint8),
            "camera": np.full((60, 80, 3), (200, 10, 10), dtype=np.uint8),
            "percept": np.full((24, 80), -8.0), "profile": np.zeros(80), "active": None,
            "status": ["one", "two", "three", "four"]}
    base.update(kw)
    return FrameData(**base)


def test_camera_image_darkens_the_pixels_without_return():
    f = _frame()
    assert pn.camera_image(f) is f.camera
    mask = np.zeros((60, 80), dtype=bool)
    mask[0, :3] = True
    f = _frame(no_return=mask)
    img = pn.camera_image(f)
    assert img[0, 0].tolist() == [46, 50, 62] and img[0, 3].tolist() == [200, 10, 10]
    assert f.camera[0, 0].tolist() == [200, 10, 10]  # a copy


def test_runs_are_widened_by_one_sample_each_side():
    on = np.array([False, True, True, False, False, True])
    assert pn._runs(on) == [slice(0, 4), slice(4, 7)]
    assert pn._runs(np.array([True, False, False])) == [slice(0, 2)]
    assert pn._runs(np.array([False, False, True, True])) == [slice(1, 5)]
    assert pn._runs(np.zeros(3, dtype=bool)) == []


def test_dim_mixes_45_percent_colour_into_the_panel():
    assert pn._dim(pn.INTENTION) == (57, 83, 128)
    assert pn._dim(pn.COS) == (54, 114, 74)
    assert pn._dim((0, 0, 0)) == (18, 20, 24)


# ----------------------------------------------------------------------------- compose
def _px(img, x, y):
    return tuple(int(v) for v in img[y, x])


def _has(img, colour, x0, x1, y0, y1):
    return bool(np.all(img[y0:y1, x0:x1] == np.array(colour, dtype=np.uint8), axis=2).any())


BEHAVIOURS = ("visual_search", "approach_target", "open_gripper")


def _compose(frame, n=25, t_end=5.0, outputs=None):
    times = np.linspace(0.0, t_end, n)
    if outputs is None:
        outputs = np.zeros((n, 3, 3))
    return pn.compose(frame, times, outputs, BEHAVIOURS)


def test_compose_size_background_and_panels():
    img = _compose(_frame())
    assert img.shape == (574, 640, 3) and img.dtype == np.uint8
    assert _px(img, 639, 0) == pn.BG and _px(img, 300, 17) == pn.BG  # the header row
    assert _px(img, 5, 100) == (10, 200, 30)  # the scene, resized to 320 x 240
    assert _px(img, 319, 257) == (10, 200, 30) and _px(img, 319, 258) == pn.BG
    assert _px(img, 320, 100) == (200, 10, 10) and _px(img, 639, 257) == (200, 10, 10)
    m0 = tuple(int(v) for v in pn._magma()[0])
    assert _px(img, 330, HEAT_Y) == m0 and _px(img, 639, HEAT_Y + 95) == m0
    strip = pn.hue_strip(24, (10, 96))
    assert _px(img, 308, HEAT_Y) == tuple(strip[0, 0].tolist())
    assert _px(img, 317, HEAT_Y + 95) == tuple(strip[95, 9].tolist())
    assert _px(img, 318, HEAT_Y + 50) == pn.BG and _px(img, 307, HEAT_Y + 50) == pn.BG
    assert _px(img, 303, HEAT_Y + 50) == pn.PANEL


def test_compose_inset_placeholder_and_close_up():
    img = _compose(_frame())
    assert _px(img, 0, HEAT_Y) == pn.PANEL and _px(img, 303, HEAT_Y + 185) == pn.PANEL
    assert _px(img, 304, HEAT_Y + 100) == pn.BG and _px(img, 100, HEAT_Y + 186) == pn.BG
    assert _has(img, pn.DIM, 8, 120, HEAT_Y + 6, HEAT_Y + 20)  # "no close-up"
    inset = np.full((10, 10, 3), (1, 2, 3), dtype=np.uint8)
    img = _compose(_frame(inset=inset))
    assert _px(img, 0, HEAT_Y) == (1, 2, 3) and _px(img, 303, HEAT_Y + 185) == (1, 2, 3)
    assert not _has(img, pn.DIM, 8, 120, HEAT_Y + 6, HEAT_Y + 20)


def test_compose_without_a_peak_says_so():
    img = _compose(_frame())
    assert _has(img, pn.TEXT, 328, 500, 18 + 240 - 20, 18 + 240)
    assert not _has(img, pn.PEAK, 320, 640, 18, 258)


def test_compose_draws_the_peak_box_marker_and_hue_ring():
    profile = np.zeros(80)
    profile[10:14] = 1.0  # columns 10-13: x 360..375 (4 px per column), centre column 12
    percept = np.full((24, 80), -8.0)
    percept[6, 12] = 4.0  # hue row 6: y = 276 + 6.5 * 4 = 302
    img = _compose(_frame(profile=profile, percept=percept))
    assert _px(img, 360, 100) == pn.PEAK and _px(img, 361, 100) == pn.PEAK
    assert _px(img, 362, 100) == (200, 10, 10) and _px(img, 359, 100) == (200, 10, 10)
    assert _px(img, 375, 100) == pn.PEAK and _px(img, 376, 100) == (200, 10, 10)
    assert _px(img, 366, 19) == pn.PEAK and _px(img, 366, 256) == pn.PEAK  # top and bottom
    assert _px(img, 366, 257) == (200, 10, 10)
    assert _px(img, 370, 25) == pn.PEAK  # the marker below the top edge (xc = 370)
    assert _has(img, pn.PEAK, 379, 420, 22, 34)  # "peak" right of the box
    ring = img[290:315, 356:385]
    assert np.all(ring == 255, axis=2).sum() > 20  # the ring round (370, 302)
    assert _px(img, 370, 302) != pn.PEAK


def test_compose_status_box():
    img = _compose(_frame(active=None))
    y = STATUS_Y + 4
    assert _px(img, 320, STATUS_Y) == pn.PANEL and _px(img, 639, y + 85) == pn.PANEL
    assert _px(img, 400, y + 86) == pn.BG
    assert _has(img, pn.TEXT, 328, 460, y, y + 16)  # t = ...
    assert _has(img, pn.DIM, 328, 520, y + 18, y + 34) and not _has(
        img, pn.INTENTION, 328, 520, y + 18, y + 34)
    for i in range(3):
        assert _has(img, pn.DIM, 328, 400, y + 38 + 15 * i, y + 50 + 15 * i)
    assert not _has(img, pn.DIM, 328, 400, y + 38 + 45, y + 86)  # the fourth line is not shown
    img = _compose(_frame(active="approach_target"))
    assert _has(img, pn.INTENTION, 328, 560, y + 18, y + 34)


def test_compose_headers():
    img = _compose(_frame())
    assert _has(img, pn.TEXT, 6, 150, 3, 15) and _has(img, pn.TEXT, 326, 500, 3, 15)
    assert _has(img, pn.TEXT, 6, 150, HEAT_Y - 15, HEAT_Y - 3)
    assert _has(img, pn.TEXT, 326, 500, HEAT_Y - 15, HEAT_Y - 3)
    y = CHART_Y - 18 + 3
    assert _has(img, pn.TEXT, 6, 110, y, y + 12)
    assert _px(img, 124, y + 3) == pn.INTENTION and _px(img, 134, y + 10) == pn.INTENTION
    assert _px(img, 135, y + 5) != pn.INTENTION and _px(img, 124, y + 2) != pn.INTENTION
    x = 118 + 6 + 26 + int(np.ceil(0))  # the next key starts after "intention"
    assert _has(img, pn.COS, x, 260, y + 3, y + 11) and _has(img, pn.COD, x, 400, y + 3, y + 11)


def test_compose_chart_rows_and_intention_trace():
    n = 25
    out = np.zeros((n, 3, 3))
    out[:, 0, 0] = 1.0  # visual search's intention on
    img = _compose(_frame(active="approach_target"), n=n, outputs=out)
    for i, fill in enumerate((pn.PANEL, pn.ACTIVE_ROW, pn.PANEL)):
        top = CHART_Y + 26 * i
        assert _px(img, 639, top) == fill and _px(img, 0, top + 24) == fill
        assert _px(img, 639, top + 25) == pn.BG
    assert _has(img, pn.TEXT, 6, 110, CHART_Y + 26 + 6, CHART_Y + 26 + 20)  # the active label
    assert _has(img, pn.DIM, 6, 110, CHART_Y + 6, CHART_Y + 20)
    top = CHART_Y  # row 0: base top + 21, span 17 -> the trace at top + 4
    x_end = 118 + 5.0 / 12.0 * (632 - 118)  # t = 5 s of a 12 s window
    assert _px(img, 200, top + 4) == pn.INTENTION and _px(img, 200, top + 12) == pn._dim(
        pn.INTENTION)
    assert _px(img, 200, top + 3) == pn.PANEL and _px(img, 200, top + 22) == pn.PANEL
    assert _px(img, int(x_end) + 3, top + 12) == pn.PANEL and _px(img, 117, top + 12) == pn.PANEL
    row1 = CHART_Y + 26
    assert _px(img, 200, row1 + 21) == pn.INTENTION  # intention 0: on the baseline
    assert _px(img, 200, row1 + 12) == pn.ACTIVE_ROW


def test_compose_cos_and_cod_segments_only_where_visible():
    n = 25
    out = np.zeros((n, 3, 3))
    out[12:, 0, 1] = 0.5  # CoS from sample 12 (t = 2.5 s): y = top + 21 - 8.5
    out[:, 2, 2] = 0.01  # CoD below VISIBLE: not drawn
    img = _compose(_frame(), n=n, outputs=out)
    top = CHART_Y
    x = int(118 + 4.0 / 12.0 * 514)
    assert _has(img, pn.COS, x - 2, x + 3, top + 11, top + 15)
    x_early = int(118 + 1.0 / 12.0 * 514)
    assert not _has(img, pn.COS, x_early - 3, x_early + 3, top, top + 26)
    assert not _has(img, pn.COD, 118, 640, CHART_Y + 52, CHART_Y + 78)


def test_compose_needs_two_samples_to_draw_traces():
    out = np.ones((1, 3, 3))
    img = _compose(_frame(), n=1, outputs=out)
    assert not _has(img, pn.INTENTION, 118, 640, CHART_Y, CHART_Y + 78)


def test_chart_window_and_time_ticks():
    img = _compose(_frame(t=5.0))
    bottom = CHART_Y + 3 * 26
    for s in range(0, 13, 2):  # t0 = 0, t1 = 12
        x = 118 + s / 12 * 514
        assert _px(img, round(x), bottom - 2) == pn.DIM or _px(img, int(x), bottom - 2) == pn.DIM
    assert _has(img, pn.DIM, 110, 140, bottom + 3, bottom + 14)  # "0 s"
    n = 40
    times = np.linspace(0.0, 19.5, n)
    out = np.zeros((n, 3, 3))
    out[:, 0, 0] = 1.0
    img = pn.compose(_frame(t=19.5), times, out, BEHAVIOURS)
    # t0 = 7.5: ticks at 8, 10, ..., 18 s; the 7.5 s edge is not a tick
    for s in range(8, 19, 2):
        x = 118 + (s - 7.5) / 12 * 514
        cols = img[bottom - 2, int(x) - 1:int(x) + 2]
        assert np.all(cols == np.array(pn.DIM, dtype=np.uint8), axis=1).any()
    assert not np.all(img[bottom - 2, 117:120] == np.array(pn.DIM, dtype=np.uint8), axis=1).any()
    first = 118 + (times[times >= 7.5][0] - 7.5) / 12 * 514  # the trace starts in the window
    assert _px(img, int(first) + 2, CHART_Y + 4) == pn.INTENTION
    assert _px(img, 632, CHART_Y + 4) == pn.INTENTION


def test_without_dejavu_the_font_is_pillows_default(monkeypatch):
    monkeypatch.setattr(pn, "_font_dirs", lambda: [Path("/nonexistent")])
    pn.font.cache_clear()
    try:
        f = pn.font(17, bold=True)
        assert not isinstance(getattr(f, "path", None), str)  # Pillow's built-in font
        assert f.getbbox("x") is not None
    finally:
        pn.font.cache_clear()


def test_bold_and_regular_are_looked_up_by_file_name(monkeypatch, tmp_path):
    import shutil

    src = Path(pn.font(11).path).parent
    shutil.copy(src / "DejaVuSans.ttf", tmp_path / "DejaVuSans.ttf")
    monkeypatch.setattr(pn, "_font_dirs", lambda: [tmp_path / "none", tmp_path])
    pn.font.cache_clear()
    try:
        assert Path(pn.font(12).path) == tmp_path / "DejaVuSans.ttf"
        assert not isinstance(getattr(pn.font(12, bold=True), "path", None), str)
    finally:
        pn.font.cache_clear()


# ----------------------------------------------------------------------------- text
# Each strip of the frame redrawn here from the layout's numbers: the same strings at the
# same places in the same fonts must give the very same pixels.
def _ref(size, fill):
    from PIL import Image, ImageDraw

    img = Image.new("RGB", size, fill)
    return img, ImageDraw.Draw(img)


def test_the_header_strips_say_what_each_panel_shows():
    img = _compose(_frame())
    ref, d = _ref((640, 18), pn.BG)
    d.text((6, 3), "scene (fixed camera)", fill=pn.TEXT, font=pn.font(11, bold=True))
    d.text((326, 3), "robot camera (its own RGB) + perceptual peak", fill=pn.TEXT,
           font=pn.font(11, bold=True))
    assert np.array_equal(img[0:18], np.asarray(ref))
    ref, d = _ref((640, 18), pn.BG)
    d.text((6, 3), "gripper close-up (from its left)", fill=pn.TEXT,
           font=pn.font(11, bold=True))
    d.text((326, 3), "perceptual field u(hue, image column)", fill=pn.TEXT,
           font=pn.font(11, bold=True))
    assert np.array_equal(img[258:276], np.asarray(ref))


def test_the_chart_header_and_its_legend():
    img = _compose(_frame())
    ref, d = _ref((640, 18), pn.BG)
    d.text((6, 3), "EB node outputs", fill=pn.TEXT, font=pn.font(11, bold=True))
    x = 124
    for colour, label in ((pn.INTENTION, "intention"), (pn.COS, "CoS (success)"),
                          (pn.COD, "CoD (failure)")):
        d.rectangle((x, 6, x + 10, 13), fill=colour)
        d.text((x + 14, 3), label, fill=pn.TEXT, font=pn.font(11))
        x += 26 + int(d.textlength(label, font=pn.font(11)))
    assert np.array_equal(img[462:480], np.asarray(ref))


def test_the_status_box_text():
    img = _compose(_frame(t=65.25, active="approach_target",
                          status=["line one", "line two", "line three", "hidden"]))
    ref, d = _ref((320, 90), pn.BG)
    d.rectangle((0, 0, 319, 89), fill=pn.PANEL)
    d.text((8, 4), "t =  65.2 s", fill=pn.TEXT, font=pn.font(13, True))
    d.text((8, 22), "active EB: approach target", fill=pn.INTENTION, font=pn.font(13, True))
    for i, line in enumerate(("line one", "line two", "line three")):
        d.text((8, 42 + 15 * i), line, fill=pn.DIM, font=pn.font(11))
    assert np.array_equal(img[372:462, 320:640], np.asarray(ref))
    img = _compose(_frame(t=5.0, active=None, status=[]))
    ref, d = _ref((320, 90), pn.BG)
    d.rectangle((0, 0, 319, 89), fill=pn.PANEL)
    d.text((8, 4), "t =   5.0 s", fill=pn.TEXT, font=pn.font(13, True))
    d.text((8, 22), "active EB: -", fill=pn.DIM, font=pn.font(13, True))
    assert np.array_equal(img[372:462, 320:640], np.asarray(ref))


def test_the_placeholders():
    img = _compose(_frame())
    ref, d = _ref((304, 186), pn.PANEL)
    d.text((8, 6), "no close-up", fill=pn.DIM, font=pn.font(11))
    assert np.array_equal(img[276:462, 0:304], np.asarray(ref))
    ref, d = _ref((320, 240), (200, 10, 10))
    d.text((8, 220), "no perceptual peak", fill=pn.TEXT, font=pn.font(12))
    assert np.array_equal(img[18:258, 320:640], np.asarray(ref))


def test_the_peak_label():
    profile = np.zeros(80)
    profile[10:14] = 1.0
    img = _compose(_frame(profile=profile))
    ref, d = _ref((320, 240), (200, 10, 10))
    d.rectangle((40, 1, 55, 238), outline=pn.PEAK, width=2)
    d.polygon(((43, 2), (57, 2), (50, 12)), fill=pn.PEAK)
    d.text((59, 4), "peak", fill=pn.PEAK, font=pn.font(12, bold=True))
    assert np.array_equal(img[18:258, 320:640], np.asarray(ref))


def test_a_peak_at_the_right_edge_keeps_its_label_in_the_frame():
    profile = np.zeros(80)
    profile[76:] = 1.0  # box to x 639: the label at WIDTH - 40
    img = _compose(_frame(profile=profile))
    ref, d = _ref((320, 240), (200, 10, 10))
    d.text((280, 4), "peak", fill=pn.PEAK, font=pn.font(12, bold=True))
    strip = np.asarray(ref)[4:20, 280:300]
    assert np.array_equal(img[22:38, 600:620], strip)


def test_the_row_labels():
    img = _compose(_frame(active="approach_target"))
    for i, (name, active) in enumerate((("visual search", False), ("approach target", True),
                                        ("open gripper", False))):
        ref, d = _ref((118, 25), pn.ACTIVE_ROW if active else pn.PANEL)
        d.text((6, 6), name, fill=pn.TEXT if active else pn.DIM, font=pn.font(11, bold=active))
        top = 480 + 26 * i
        assert np.array_equal(img[top:top + 25, 0:118], np.asarray(ref)), name


def test_the_time_axis_labels():
    img = _compose(_frame(t=5.0))
    ref, d = _ref((640, 17), pn.BG)
    for s in range(0, 13, 2):
        x = 118 + (s - 0.0) / 12.0 * (632 - 118)
        d.line((x, -1, x, 3), fill=pn.DIM)
        d.text((x - 8, 2), f"{s} s", fill=pn.DIM, font=pn.font(10))
    assert np.array_equal(img[557:574], np.asarray(ref))


def test_cos_and_cod_lines_are_two_pixels_wide_and_need_visible_outputs():
    n = 25
    out = np.zeros((n, 3, 3))
    out[:, 2, 2] = 0.5  # open gripper's CoD: y = top + 21 - 8.5
    out[:, 1, 1] = 0.0205  # just above VISIBLE
    out[:, 0, 1] = 0.0195  # just below
    img = _compose(_frame(), n=n, outputs=out)
    col = img[:, 300]
    cod = np.all(col == np.array(pn.COD, dtype=np.uint8), axis=1)
    assert cod.sum() == 2 and set(np.flatnonzero(cod)) <= set(range(532 + 11, 532 + 15))
    cos = np.all(img[:, 200:400] == np.array(pn.COS, dtype=np.uint8), axis=2)
    assert cos[506:532].any() and not cos[480:506].any()
