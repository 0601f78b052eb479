"""Replay a learned policy in physics: animated GIF (and MP4), EB timeline figure and field log.

The greedy policy of a run's final values (trial 0) is executed in a fresh youBot world until
the target is deposited (or ``max_transitions``). Every ``FRAME_EVERY`` ticks a multi-panel
frame (:mod:`panels`) is recorded: a fixed third-person view of the whole scene, a close-up
of the gripper, the robot's own camera image with the perceptual peak, the perceptual field
and the EBs' node outputs, in sync. ``reset`` (``bullet.reset``) says what a CoD puts back,
so ``reset="none"`` shows a recovery from the world as it is. They
go to ``demo.gif`` (real time, looping), ``demo.mp4`` where imageio-ffmpeg or an ``ffmpeg``
executable is available, and one frame to ``demo_frame.png``; ``demo_timeline.png`` shows which
EB was active when (the paper's Fig. 5, right),
the intention activations and the perceptual field's column profile over time; the node
activations and the decimated perceptual field go to ``data.h5`` under ``demo/`` as a
:class:`~dftseq.behavior.fieldlog.FieldLog`.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from dftseq.behavior.fieldlog import OUTCOMES, TIMELINE_COLUMNS, FieldLog
from dftseq.bullet import panels, resets
from dftseq.bullet import perturb as pt
from dftseq.bullet.attempt import outcome_of
from dftseq.bullet.evaluate import check_reset, with_reset
from dftseq.bullet.runner import load_values, trial_seeds, trial_values
from dftseq.bullet.task import Task
from dftseq.bullet.world import BulletWorld
from dftseq.errors import UserError

FRAME_EVERY = 4  # ticks between GIF frames (30 Hz ticks -> 7.5 frames per simulated second)
FIELD_EVERY = 2  # ticks between logged perceptual-field frames
GIF_SIZE = (320, 240)  # third-person view
GIF_COLOURS = 192  # one shared palette for every frame (small GIF, no flicker)
MAX_GIF_FRAMES = 160  # a longer episode is thinned (lower frame rate, still real time)
INSET_SIZE = (panels.INSET_W, panels.INSET_H)  # the gripper close-up, rendered at panel size


@dataclass
class Recording:
    """What one demo episode produced."""

    frames: list[panels.FrameData] = field(default_factory=list)
    time: list[int] = field(default_factory=list)
    nodes: list[np.ndarray] = field(default_factory=list)
    percept_time: list[int] = field(default_factory=list)
    percept: list[np.ndarray] = field(default_factory=list)
    profile: list[np.ndarray] = field(default_factory=list)
    timeline: list[tuple[int, ...]] = field(default_factory=list)
    perturbed: list[pt.Perturbed] = field(default_factory=list)
    causes: list[str] = field(default_factory=list)  # each attempt's cause ("" on success)
    reset: str = "scene"  # what a failure puts back (bullet.reset)
    deposited: bool = False


class SceneCamera:
    """A fixed third-person camera (above, behind-left of the scene) that frames the whole
    layout - robot start, blocks and containers - once, at the episode's start: it never
    moves, so nothing swings or jitters; the close-up (:class:`GripperCamera`) shows the grasp."""

    DIRECTION = np.array([0.35, -0.6, 0.75]) / np.linalg.norm([0.35, -0.6, 0.75])
    FOV = 45.0  # degrees, vertical (the frame is 4:3)
    MARGIN = 0.35  # m around the layout's points (the robot's body and reach)

    def __init__(self, world: BulletWorld) -> None:
        lay = world.scene.layout
        pts = np.vstack([lay.robot[None, :2], lay.blocks, lay.obstacles.reshape(-1, 2),
                         lay.containers])
        lo, hi = pts.min(axis=0) - self.MARGIN, pts.max(axis=0) + self.MARGIN
        self.look = np.append((lo + hi) / 2, 0.1)
        radius = 0.5 * float(np.linalg.norm(hi - lo))
        half_width = np.tan(np.radians(self.FOV / 2)) * GIF_SIZE[0] / GIF_SIZE[1]
        self.eye = self.look + radius / half_width * self.DIRECTION

    def __call__(self, world: BulletWorld) -> tuple[np.ndarray, np.ndarray]:
        """(eye, look-at point) for this frame: always the same."""
        return self.eye, self.look


class GripperCamera:
    """A close-up of the gripper from the robot's left side, level with the fingertips, so
    the block between the fingers fills much of the view (rendered once per GIF frame)."""

    SIDE = 0.3  # m from the tool centre point, along the base's left axis
    UP = 0.17  # m: the eye above the fingertips, looking down (the floor behind, no sky)
    LOOK_UP = 0.03  # m: the look-at point above the tool centre point (fingers and block)
    FOV = 40.0

    def __call__(self, world: BulletWorld) -> np.ndarray:
        yaw = world.bot.pose()[2]
        look = world.bot.tcp_position() + np.array([0.0, 0.0, self.LOOK_UP])
        left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        eye = look + self.SIDE * left + np.array([0.0, 0.0, self.UP])
        rgb, _ = world.sim.render(eye, look, (0, 0, 1), *INSET_SIZE, fov=self.FOV,
                                  near=0.02, far=5.0)
        return rgb


def record_tick(world: BulletWorld, rec: Recording, camera: SceneCamera,
                close: GripperCamera) -> None:
    """Store this tick's node activations, column profile, percept and (every few) a frame."""
    t = world.ticks
    rec.time.append(t)
    rec.nodes.append(world.arch.node_activations())
    rec.profile.append(world.profile.copy())
    if t % FIELD_EVERY == 0:
        rec.percept_time.append(t)
        rec.percept.append(world.arch.sim.fields["percept"].u.copy())
    if t % FRAME_EVERY == 0:
        eye, centre = camera(world)
        rgb, _ = world.sim.render(eye, centre, (0, 0, 1), *GIF_SIZE, fov=camera.FOV, far=12.0)
        rec.frames.append(panels.FrameData(
            t=t * world.tick_dt, scene=rgb, camera=np.array(world.rgb, copy=True),
            percept=world.arch.sim.fields["percept"].u.copy(), profile=world.profile.copy(),
            active=world.active, status=status_lines(world, rec), inset=close(world),
            no_return=panels.no_return(world.rgb, world.frame.depth)))


def status_lines(world: BulletWorld, rec: Recording) -> list[str]:
    """The status box: transition count, the last event, failures (and perturbations)."""
    rows = rec.timeline
    lines = [f"{len(rows)} transitions of the greedy policy, done" if rec.deposited
             else f"transition {len(rows) + 1} of the greedy policy"]  # the one under way
    if rows:
        b, out = rows[-1][3], rows[-1][6]
        cause = (rec.causes[-1] if len(rec.causes) == len(rows) else "") or OUTCOMES[out]
        lines.append(f"last: {world.behaviours[b].replace('_', ' ')} -> "
                     f"{'CoS' if OUTCOMES[out] == 'success' else 'CoD ' + cause}")
    fails = sum(OUTCOMES[r[6]] != "success" for r in rows)
    acts = [p for p in rec.perturbed if p.kind != "noise"]
    extra = f", {acts[-1].kind} at {acts[-1].tick * world.tick_dt:.1f} s" if acts else ""
    lines.append(f"failures {fails} (reset: {rec.reset})"
                 + (f", {goal_reached(world)}" if rec.deposited else extra))
    return lines


def goal_reached(world: BulletWorld) -> str:
    """What the end of a successful replay says: the block deposited, or with
    ``bullet.deliver`` of several blocks, all of them delivered in order."""
    task = getattr(world, "task", None)
    n = len(task.deliveries) if task is not None else 0
    return f"{n} blocks delivered in order" if n > 1 else "block deposited"


def run_greedy(world: BulletWorld, values: np.ndarray, task: Task,
               max_transitions: int = 30, rec: Recording | None = None) -> Recording:
    """Execute the greedy policy (ties: lowest index) until the target is deposited."""
    rec = rec or Recording(reset=task.on_failure)
    camera, close = SceneCamera(world), GripperCamera()

    def observe(w: BulletWorld) -> None:
        record_tick(w, rec, camera, close)

    world.observers.append(observe)
    B = len(world.behaviours)
    state, progress = B, 0
    try:
        for k in range(max_transitions):
            b = int(np.argmax(values[state, :B]))
            start = world.ticks
            a = world.attempt(b)
            s2, progress, _, terminal = task.outcome(b, a, progress)
            rec.timeline.append((0, k + 1, state, b, start, world.ticks, outcome_of(a)))
            rec.causes.append(a.cause)
            if terminal:  # the goal done, or (bullet.deliver) a block out of order
                rec.deposited = a.deposited
                for _ in range(8):  # a few more frames of the block in the container
                    world.idle_tick()
                break
            resets.put_back(world, task.reset_after(a, terminal))
            state = s2
    finally:
        world.observers.remove(observe)  # only ours: a caller's observers stay attached
    return rec


def field_log(world: BulletWorld, rec: Recording) -> FieldLog:
    """The recording as a FieldLog: every node per tick, the percept every FIELD_EVERY ticks."""
    nodes = np.array(rec.nodes)
    tl = np.array(rec.timeline, dtype=np.int64).reshape(-1, len(TIMELINE_COLUMNS))
    return FieldLog(
        time=np.array(rec.time, dtype=np.int64), trial=np.zeros(len(rec.time), dtype=np.int64),
        nodes={n: nodes[:, i] for i, n in enumerate(world.arch.node_names)},
        fields={"percept": np.array(rec.percept), "percept_time": np.array(rec.percept_time)},
        timeline={k: tl[:, i] for i, k in enumerate(TIMELINE_COLUMNS)},
        behaviours=world.behaviours, states=(*world.behaviours, "failure"),
        decimation=FIELD_EVERY)


def node_outputs(world: BulletWorld, rec: Recording) -> np.ndarray:
    """(T, B, 3) sigmoid outputs of each EB's intention, CoS and CoD nodes per tick."""
    u = np.array(rec.nodes)
    names = world.arch.node_names
    idx = [[names.index(f"{b}.{k}") for k in ("intention", "cos", "cod")]
           for b in world.behaviours]
    return panels.logistic(u[:, np.array(idx)])


def render_frames(world: BulletWorld, rec: Recording) -> list[np.ndarray]:
    """Every recorded frame as a multi-panel RGB image."""
    times = np.array(rec.time) * world.tick_dt
    outputs = node_outputs(world, rec)
    frames = []
    for f in rec.frames:
        n = int(np.searchsorted(times, f.t, side="right"))
        frames.append(panels.compose(f, times[:n], outputs[:n], world.behaviours))
    return frames


def write_gif(frames: list[np.ndarray], path: Path, tick_dt: float) -> None:
    """An animated GIF played in real time (one frame per FRAME_EVERY ticks), looping; all
    frames share one palette, so unchanged regions compress well and nothing flickers. More
    than MAX_GIF_FRAMES frames are thinned to every k-th, each shown k times as long."""
    from PIL import Image

    if not frames:
        raise RuntimeError("no frames recorded")
    stride = -(-len(frames) // MAX_GIF_FRAMES)
    frames = frames[::stride]
    picks = [frames[i] for i in np.linspace(0, len(frames) - 1, 6).astype(int)]
    palette = Image.fromarray(np.vstack(picks)).quantize(GIF_COLOURS,
                                                         method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
              for f in frames]
    ms = 10 * round(100 * FRAME_EVERY * stride * tick_dt)  # GIF delays are centiseconds
    images[0].save(path, save_all=True, append_images=images[1:], duration=ms, loop=0,
                   optimize=False)


def write_mp4(frames: list[np.ndarray], path: Path, tick_dt: float) -> bool:
    """An H.264 MP4 through imageio-ffmpeg (extra ``video``) or an ``ffmpeg`` on PATH;
    returns False (nothing written) when neither is available."""
    fps = 1.0 / (FRAME_EVERY * tick_dt)
    h, w = frames[0].shape[:2]
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.mp4")
    try:
        import imageio_ffmpeg

        writer = imageio_ffmpeg.write_frames(str(tmp), (w, h), fps=fps, codec="libx264",
                                             pix_fmt_out="yuv420p", macro_block_size=2,
                                             ffmpeg_log_level="error")
        writer.send(None)
        for f in frames:
            writer.send(np.ascontiguousarray(f))
        writer.close()
    except ImportError:
        exe = shutil.which("ffmpeg")
        if exe is None:
            return False
        cmd = [exe, "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s",
               f"{w}x{h}", "-r", f"{fps:.4f}", "-i", "-", "-c:v", "libx264", "-pix_fmt",
               "yuv420p", str(tmp)]
        subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames), check=True)
    os.replace(tmp, path)
    return True


def poster_index(rec: Recording, behaviours: tuple[str, ...]) -> int:
    """The frame for ``demo_frame.png``: the end of transport (block carried, peak history
    and every EB's trace in the window), else the last frame."""
    for i in range(len(rec.frames) - 1, -1, -1):
        if rec.frames[i].active == "approach_deposit":
            return i
    return len(rec.frames) - 1


def _save_png(frame: np.ndarray, path: Path) -> None:
    from PIL import Image

    Image.fromarray(frame).save(path)


def timeline_png(world: BulletWorld, rec: Recording, path: Path) -> None:
    """EB bars (coloured by outcome), intention activations, percept column profile."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from dftseq.analysis.timeline import OUTCOME_COLOURS as colours
    names = world.behaviours
    t = np.array(rec.time) * world.tick_dt
    fig = Figure(figsize=(10, 7), dpi=100)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1.2, 1.5]})
    for row in rec.timeline:
        _, _, _, b, start, end, out = row
        ax1.broken_barh([(start * world.tick_dt, (end - start) * world.tick_dt)],
                        (b - 0.38, 0.76), facecolors=colours[OUTCOMES[out]])
    ax1.set_yticks(range(len(names)), [n.replace("_", " ") for n in names])
    ax1.set_ylim(len(names) - 0.5, -0.5)
    ax1.set_title("greedy policy in physics" + (f": {goal_reached(world)}" if rec.deposited
                                                else ""))
    nodes = np.array(rec.nodes)
    for i, n in enumerate(names):  # past the 10 default colours (bound EBs): dashed
        j = world.arch.node_names.index(f"{n}.intention")
        ax2.plot(t, nodes[:, j], linewidth=0.9, linestyle="-" if i < 10 else "--",
                 label=n.replace("_", " "))
    ax2.axhline(0.0, color="k", linewidth=0.5, linestyle=":")
    ax2.set_ylabel("intention u")
    lo, hi = ax2.get_ylim()  # room above the traces for the legend's rows (4 per row)
    ax2.set_ylim(lo, hi + 0.2 * (hi - lo) * -(-len(names) // 4))
    ax2.legend(fontsize=6, ncol=4, frameon=False, loc="upper right")
    prof = np.array(rec.profile)
    ax3.imshow(prof.T, aspect="auto", origin="lower", cmap="viridis",
               extent=(t[0], t[-1], 0, prof.shape[1]))
    ax3.set_ylabel("image column")
    ax3.set_xlabel("simulated time (s)")
    ax3.set_title("perceptual field output, max over hue", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)


def write_field_log(run_dir: Path, log: FieldLog) -> None:
    """Replace the demo log (top-level ``demo/``; ``fields/demo/`` in files written before)
    in the run's data.h5 with this episode's log."""
    from dftseq.record.fields import write_field_log as write
    from dftseq.record.writer import RunWriter

    path = run_dir / "data.h5"
    with h5py.File(path, "r+") as f:
        for old in ("fields/demo", "demo"):
            if old in f:
                del f[old]
        write(RunWriter(f), log, group="demo")
        f.flush()


def gif_path(run_dir: Path, out: str | Path | None) -> Path:
    """Where the GIF goes: ``out`` if it names a file, ``out/demo.gif`` for a directory (created
    if needed; a path without a suffix counts as one), else ``run_dir/demo.gif``."""
    if out is None:
        return run_dir / "demo.gif"
    out = Path(out)
    if out.is_dir() or not out.suffix:
        out.mkdir(parents=True, exist_ok=True)
        return out / "demo.gif"
    if out.suffix.lower() != ".gif":
        raise UserError(f"--out {out}: the demo is written as a GIF",
                        hint="give a directory or a file name ending in .gif")
    out.parent.mkdir(parents=True, exist_ok=True)
    return out


def load_demo(run_dir: str | Path, trial: int = 0):
    """The run's physics spec and the final values of one of its trials (UserError if it is
    not a run or has no such trial)."""
    from dftseq.spec import load_task

    run_dir = Path(run_dir)
    spec_path = run_dir / "spec.resolved.yaml"
    if not spec_path.is_file():
        raise UserError(f"{run_dir}: not a run directory (no spec.resolved.yaml)")
    spec = load_task(spec_path).spec
    if spec.world != "bullet":
        spec = spec.model_copy(update={"world": "bullet"})
    return spec, trial_values(load_values(run_dir), trial, run_dir)


def demo(run_dir: str | Path, out: str | Path | None = None, seed: int = 0,
         video: bool = True, perturb: str = "none", reset: str | None = None,
         trial: int = 0) -> Path:
    """Replay the learned policy of the run's ``trial`` in physics; returns the GIF's path
    (see :func:`gif_path` for ``out``). With ``video`` an MP4 is written beside it where an
    encoder exists; ``perturb`` applies :mod:`perturb`'s perturbations as ``dftseq evaluate``
    does; ``reset`` overrides ``bullet.reset`` (scene, robot or none; None: the run's)."""
    kinds = pt.kinds_of(perturb)
    check_reset(reset)
    run_dir = Path(run_dir)
    spec, values = load_demo(run_dir, trial)
    spec = with_reset(spec, reset)
    gif = gif_path(run_dir, out)
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    try:
        rec = Recording(reset=spec.bullet.reset)
        pt.attach(world, kinds, np.random.default_rng(np.random.SeedSequence(
            seed, spawn_key=(0, 3))), rec.perturbed, pt.acted_on(spec))
        rec = run_greedy(world, values, world.task, rec=rec)
        frames = render_frames(world, rec)
        write_gif(frames, gif, world.tick_dt)
        if video:
            write_mp4(frames, gif.with_suffix(".mp4"), world.tick_dt)
        _save_png(frames[poster_index(rec, world.behaviours)],
                  gif.with_name(gif.stem + "_frame.png"))
        timeline_png(world, rec, gif.with_name(gif.stem + "_timeline.png"))
        if (run_dir / "data.h5").is_file():
            write_field_log(run_dir, field_log(world, rec))
    finally:
        world.close()
    return gif


def check_display() -> None:
    """UserError unless an X display is there for pybullet's GUI window."""
    if not os.environ.get("DISPLAY"):
        raise UserError("--gui: no display to open pybullet's window on (DISPLAY is not set)",
                        hint="run `dftseq demo RUN_DIR` without --gui to write the GIF")


def gui(run_dir: str | Path, seed: int = 0, trial: int = 0) -> bool:
    """Replay the policy of the run's ``trial`` in pybullet's GUI window at real time; True
    if deposited."""
    check_display()
    spec, values = load_demo(run_dir, trial)
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns, gui=True)
    pace = RealTime(world.tick_dt)
    world.observers.append(pace)
    try:
        return run_greedy(world, values, world.task).deposited
    finally:
        world.close()


class RealTime:
    """A tick observer that sleeps so that simulated time runs at wall-clock speed."""

    def __init__(self, tick_dt: float) -> None:
        self.tick_dt = tick_dt
        self.next = time.perf_counter()

    def __call__(self, world: BulletWorld) -> None:
        self.next += self.tick_dt
        lag = self.next - time.perf_counter()
        if lag > 0:
            time.sleep(lag)
        else:
            self.next = time.perf_counter()
