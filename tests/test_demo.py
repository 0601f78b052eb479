"""``dftseq demo``: the multi-panel frame, the GIF and MP4, and ``--gui`` without a display."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from dftseq.bullet import panels
from dftseq.bullet.replay import MAX_GIF_FRAMES
from dftseq.cli.main import app

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("visual_search", "approach_target", "reach")


def frame(profile: np.ndarray, active: str | None = "reach", t: float = 3.0) -> panels.FrameData:
    percept = np.full((24, 80), -5.0)
    percept[4, profile > 0.5] = 3.0
    return panels.FrameData(t=t, scene=np.full((240, 320, 3), 90, np.uint8),
                            camera=np.full((60, 80, 3), 60, np.uint8), percept=percept,
                            profile=profile, active=active, status=["transition 1"])


def traces(n: int = 90) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) / 30.0
    out = np.zeros((n, len(NAMES), 3))
    out[30:, 2, 0] = 1.0  # reach's intention on from 1 s
    out[80:, 2, 1] = 1.0  # then its CoS
    return t, out


def test_frame_has_every_panel_and_an_even_size() -> None:
    img = panels.compose(frame(np.zeros(80)), *traces(), NAMES)
    lay = panels.Layout(len(NAMES))
    assert img.shape == (lay.height, panels.WIDTH, 3) and lay.height % 2 == 0
    cam = img[lay.views_y:lay.views_y + panels.VIEW_H, panels.HALF:]
    assert np.all(cam[100:200, 40:280] == 60)  # the camera image, scaled up, unmarked
    scene = img[lay.views_y + 40:lay.views_y + 200, 40:280]
    assert np.all(scene == 90)


def test_peak_marker_sits_over_the_peak_columns() -> None:
    prof = np.zeros(80)
    prof[50:56] = 1.0
    img = panels.compose(frame(prof), *traces(), NAMES)
    lay = panels.Layout(len(NAMES))
    row = img[lay.views_y + panels.VIEW_H // 2, panels.HALF:]
    white = np.flatnonzero(np.all(row == panels.PEAK, axis=1))
    px = panels.HALF / 80
    assert white.min() == pytest.approx(50 * px, abs=1) and white.max() == pytest.approx(
        56 * px - 1, abs=1)
    assert panels.peak_columns(prof) == (50, 55, 52)
    assert panels.peak_columns(np.zeros(80)) is None


def test_chart_highlights_the_active_eb_and_draws_its_outputs() -> None:
    img = panels.compose(frame(np.zeros(80), active="reach"), *traces(), NAMES)
    lay = panels.Layout(len(NAMES))
    rows = [img[lay.chart_y + i * panels.ROW_H + 2, 5] for i in range(len(NAMES))]
    assert tuple(rows[2]) == panels.ACTIVE_ROW and tuple(rows[0]) == panels.PANEL
    reach = img[lay.chart_y + 2 * panels.ROW_H:lay.chart_y + 3 * panels.ROW_H,
                panels.LABEL_W:]
    first = img[lay.chart_y:lay.chart_y + panels.ROW_H, panels.LABEL_W:]
    for colour in (panels.INTENTION, panels.COS):
        assert np.any(np.all(reach == colour, axis=2))
        assert not np.any(np.all(first == colour, axis=2)) or colour == panels.INTENTION
    assert not np.any(np.all(img == panels.COD, axis=2)[lay.chart_y:])  # no CoD output


def test_gif_and_mp4_of_frames(tmp_path: Path) -> None:
    from dftseq.bullet.replay import write_gif, write_mp4

    prof = np.zeros(80)
    frames = []
    for k in range(6):
        prof = np.roll(prof, 3)
        prof[10] = 1.0
        frames.append(panels.compose(frame(prof, t=k / 7.5), *traces(), NAMES))
    write_gif(frames, tmp_path / "d.gif", 1 / 30)
    with Image.open(tmp_path / "d.gif") as gif:
        assert gif.n_frames == 6 and gif.size == (panels.WIDTH, frames[0].shape[0])
        assert gif.info["duration"] == 130  # 4 ticks of 1/30 s, in centiseconds
    assert write_mp4(frames, tmp_path / "d.mp4", 1 / 30)
    assert (tmp_path / "d.mp4").stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.gif", "d.mp4"]


def test_a_long_gif_is_thinned_but_keeps_real_time(tmp_path: Path) -> None:
    from dftseq.bullet.replay import write_gif

    one = panels.compose(frame(np.zeros(80)), *traces(), NAMES)
    frames = [np.roll(one, k, axis=1) for k in range(MAX_GIF_FRAMES + 1)]
    write_gif(frames, tmp_path / "d.gif", 1 / 30)
    with Image.open(tmp_path / "d.gif") as gif:
        assert gif.n_frames == (MAX_GIF_FRAMES + 2) // 2 and gif.info["duration"] == 270


def test_without_an_encoder_no_mp4_is_written(tmp_path: Path, monkeypatch) -> None:
    import builtins
    import shutil

    from dftseq.bullet.replay import write_mp4

    real = builtins.__import__

    def no_imageio(name, *a, **k):
        if name.startswith("imageio_ffmpeg"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_imageio)
    monkeypatch.setattr(shutil, "which", lambda _: None)
    frames = [panels.compose(frame(np.zeros(80)), *traces(), NAMES)]
    assert not write_mp4(frames, tmp_path / "d.mp4", 1 / 30)
    assert list(tmp_path.iterdir()) == []


def test_gui_without_a_display_is_one_error_line(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    result = CliRunner().invoke(app, ["demo", str(tmp_path), "--gui"])
    assert result.exit_code == 2
    errors = [x for x in result.output.splitlines() if x.startswith("error:")]
    assert len(errors) == 1 and "DISPLAY is not set" in errors[0]
    assert list(tmp_path.iterdir()) == []


def test_demo_refuses_an_unknown_perturbation(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["demo", str(tmp_path), "--perturb", "shove"])
    assert result.exit_code == 2 and "unknown perturbation" in result.output
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_demo_writes_multi_panel_gif_mp4_and_frame(tmp_path: Path) -> None:
    v = np.zeros((8, 8))
    v[7, 0] = 1.0
    for i in range(6):
        v[i, i + 1] = 1.0
    np.save(tmp_path / "v.npy", v)
    r = CliRunner().invoke(app, ["-q", "train", str(ROOT / "tasks/pick_place_bullet.yaml"),
                                 "--transitions", "1", "--init-from", str(tmp_path / "v.npy"),
                                 "--set", "exploration.epsilon0=0", "--runs-dir",
                                 str(tmp_path / "runs")])
    assert r.exit_code == 0, r.output
    run = Path(r.output.strip().splitlines()[-1])
    r = CliRunner().invoke(app, ["demo", str(run), "--out", str(tmp_path / "demo"),
                                 "--perturb", "push"])
    assert r.exit_code == 0, r.output
    gif = Path(r.output.strip().splitlines()[-1])
    assert gif == tmp_path / "demo" / "demo.gif"
    assert (gif.parent / "demo.mp4").stat().st_size > 10_000
    with Image.open(gif) as g:
        assert g.size == (panels.WIDTH, panels.Layout(7).height)
        assert 20 < g.n_frames <= MAX_GIF_FRAMES
    with Image.open(gif.parent / "demo_frame.png") as png:
        assert png.size == (panels.WIDTH, panels.Layout(7).height)


def test_layout_has_the_close_up_beside_field_and_status() -> None:
    lay = panels.Layout(len(NAMES))
    f = frame(np.zeros(80))
    f.inset = np.zeros((panels.INSET_H, panels.INSET_W, 3), np.uint8)
    f.inset[40:120, 100:200] = (200, 180, 20)  # a yellow block between the fingers
    img = panels.compose(f, *traces(), NAMES)
    assert img.shape == (lay.height, panels.WIDTH, 3) and lay.height % 2 == 0
    inset = img[lay.inset_y:lay.inset_y + panels.INSET_H, :panels.INSET_W]
    assert np.all(inset[50:110, 110:190] == (200, 180, 20))  # the block, 1:1, not a speck
    assert np.all(inset[150:, 250:] == 0)  # the rest of the rendered close-up
    assert lay.status_y == lay.heat_y + panels.HEAT_H < lay.chart_y
    without = panels.compose(frame(np.zeros(80)), *traces(), NAMES)
    assert np.all(without[lay.inset_y + 40:lay.inset_y + 180, 20:280] == panels.PANEL)


def test_camera_pixels_without_depth_return_are_dark_and_columns_stay_aligned() -> None:
    prof = np.zeros(80)
    prof[20:30] = 1.0
    f = frame(prof)
    f.camera = np.full((60, 80, 3), 255, np.uint8)
    f.camera[36:, :] = 120  # floor below the horizon
    f.no_return = np.zeros((60, 80), bool)
    f.no_return[:36, :] = True
    img = panels.compose(f, *traces(), NAMES)
    lay = panels.Layout(len(NAMES))
    cam = img[lay.views_y:lay.views_y + panels.VIEW_H, panels.HALF:]
    assert np.all(cam[20:130, 140:300] == panels.NO_RETURN)  # rows 5..32, right of the peak
    assert np.all(cam[150:230, 140:300] == 120)  # the floor rows, unchanged
    px = panels.HALF / 80  # the peak box over image columns 20..29, as over the heat map
    white = np.flatnonzero(np.all(cam[100] == panels.PEAK, axis=1))
    assert white.min() == pytest.approx(20 * px, abs=1)
    assert white.max() == pytest.approx(30 * px - 1, abs=1)
    assert np.all(f.camera[:36] == 255)  # the frame's own image is not changed


def test_demo_refuses_an_unknown_reset(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["demo", str(tmp_path), "--reset", "everything"])
    assert result.exit_code == 2
    errors = [x for x in result.output.splitlines() if x.startswith("error:")]
    assert len(errors) == 1 and "--reset 'everything': unknown reset" in errors[0]
    assert list(tmp_path.iterdir()) == []


def test_close_up_shows_the_block_in_the_gripper_and_the_scene_camera_stays_put() -> None:
    """One short physics episode: staged at the block, reach; the close-up (from the base's
    left) shows the target's colour as a patch, not a speck; the scene camera never moves."""
    from dftseq.bullet import staging
    from dftseq.bullet.perception import colour_mask
    from dftseq.bullet.replay import GripperCamera, SceneCamera
    from dftseq.bullet.runner import trial_seeds
    from dftseq.bullet.world import KNOWN, BulletWorld
    from dftseq.spec.model import TaskSpec

    spec = TaskSpec(name="t", world="bullet", behaviours=list(KNOWN), sequence=list(KNOWN))
    _, ws, ns = trial_seeds(0, 0)
    world = BulletWorld(spec, ws, ns)
    try:
        scene = SceneCamera(world)
        eye0 = scene(world)[0].copy()
        staging.at_target(world, oriented=True)
        assert world.attempt(world.behaviours.index("reach")).success
        inset = GripperCamera()(world)
        assert inset.shape == (panels.INSET_H, panels.INSET_W, 3)
        p = world.cfg.perception
        block = colour_mask(inset, world.target_hue, p.hue_bins, 0.4, 0.3)
        assert block.sum() > 400  # at least ~20 x 20 px of the block
        rows, cols = np.nonzero(block)
        assert 0.2 < cols.mean() / panels.INSET_W < 0.8  # near the middle, where the fingers are
        assert np.array_equal(scene(world)[0], eye0)  # fixed: the same eye after the episode
    finally:
        world.close()


def test_no_return_is_the_white_background_at_the_far_plane_only() -> None:
    rgb = np.full((4, 3, 3), 255, np.uint8)
    rgb[1] = 0  # a blacked-out row (blackout): not painted, whatever the depth
    rgb[2] = (200, 180, 20)  # a yellow block, in front
    depth = np.ones((4, 3))
    depth[2] = 0.4
    depth[3, 0] = 0.5  # a white wall within range
    mask = panels.no_return(rgb, depth)
    assert mask[0].all() and not mask[1].any() and not mask[2].any()
    assert mask[3].tolist() == [False, True, True]


def test_demo_perturbs_the_blocks_the_bound_behaviours_act_on(tmp_path: Path, monkeypatch):
    """`demo --perturb` acts on each behaviour's own block (as `evaluate` does): in a task of
    bound behaviours the perturbations must know which block each EB is bound to."""
    from dftseq.bullet import perturb as pt
    from dftseq.bullet import replay
    from dftseq.spec import load_task

    spec = load_task(ROOT / "tasks/sort_two_bullet.yaml").spec
    seen = {}

    class Stop(Exception):
        pass

    class World:
        def __init__(self, *args):
            self.task = None

        def close(self):
            pass

    def attach(world, kinds, rng, log, objects=None):
        seen.update(kinds=kinds, objects=objects)
        raise Stop

    monkeypatch.setattr(replay, "load_demo", lambda run_dir, trial=0: (spec, None))
    monkeypatch.setattr(replay, "BulletWorld", World)
    monkeypatch.setattr(pt, "attach", attach)
    with pytest.raises(Stop):
        replay.demo(tmp_path, out=tmp_path / "d", perturb="push")
    assert seen["objects"] == pt.acted_on(spec)
    assert seen["objects"]["approach_target_red_block"].block == "red_block"


def test_status_box_counts_the_transition_under_way_and_the_done_ones_at_the_end():
    from types import SimpleNamespace

    from dftseq.bullet import replay

    world = SimpleNamespace(behaviours=["visual_search", "approach_target"], tick_dt=0.1)
    rows = [(0, 0, 0, 0, 0, 5, 0), (0, 1, 1, 1, 5, 9, 0)]   # two successes
    rec = SimpleNamespace(timeline=rows, causes=["", ""], perturbed=[], reset="scene",
                          deposited=False)
    assert replay.status_lines(world, rec)[0] == "transition 3 of the greedy policy"
    rec.deposited = True
    lines = replay.status_lines(world, rec)
    assert lines[0] == "2 transitions of the greedy policy, done"
    assert lines[1] == "last: approach target -> CoS"
    assert lines[2] == "failures 0 (reset: scene), block deposited"
    # with bullet.deliver of two blocks the end says both were delivered
    world.task = SimpleNamespace(deliveries=(("yellow_block", "c"), ("red_block", "c")))
    assert replay.status_lines(world, rec)[2] == \
        "failures 0 (reset: scene), 2 blocks delivered in order"
    world.task = SimpleNamespace(deliveries=(("yellow_block", "c"),))
    assert replay.status_lines(world, rec)[2].endswith(", block deposited")
