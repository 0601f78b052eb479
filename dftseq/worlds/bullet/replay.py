"""Replay a learned policy in physics: animated GIF, EB timeline figure and field log.

The greedy policy of a run's final values (trial 0) is executed in a fresh youBot world until
the target is deposited (or ``max_transitions``). An overview camera films every few ticks into
``demo.gif`` (its last frame also as ``demo_frame.png``); ``demo_timeline.png`` shows which
EB was active when (the paper's Fig. 5, right),
the intention activations and the perceptual field's column profile over time; the node
activations and the decimated perceptual field go to ``data.h5`` under ``fields/demo/`` as a
:class:`~dftseq.behavior.fieldlog.FieldLog`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from dftseq.behavior.fieldlog import OUTCOMES, TIMELINE_COLUMNS, FieldLog
from dftseq.errors import UserError
from dftseq.worlds.bullet.runner import EpisodeLogic, load_values, outcome_of, trial_seeds
from dftseq.worlds.bullet.world import BulletWorld

FRAME_EVERY = 4  # ticks between GIF frames (30 Hz ticks -> 7.5 frames per simulated second)
FIELD_EVERY = 2  # ticks between logged perceptual-field frames
GIF_SIZE = (320, 240)


@dataclass
class Recording:
    """What one demo episode produced."""

    frames: list[np.ndarray] = field(default_factory=list)
    time: list[int] = field(default_factory=list)
    nodes: list[np.ndarray] = field(default_factory=list)
    percept_time: list[int] = field(default_factory=list)
    percept: list[np.ndarray] = field(default_factory=list)
    profile: list[np.ndarray] = field(default_factory=list)
    timeline: list[tuple[int, ...]] = field(default_factory=list)
    deposited: bool = False


def overview_eye(world: BulletWorld) -> tuple[np.ndarray, np.ndarray]:
    """A fixed camera above and beside the scene, looking at its centre."""
    lay = world.scene.layout
    pts = np.vstack([lay.blocks[world.scene.target_index], lay.container, lay.robot[:2]])
    centre = np.append(pts.mean(axis=0), 0.1)
    span = float(np.max(np.ptp(pts, axis=0))) + 0.8
    return centre + np.array([0.35 * span, -0.6 * span, 0.6 * span]), centre


def record_tick(world: BulletWorld, rec: Recording,
                camera: tuple[np.ndarray, np.ndarray]) -> None:
    """Store this tick's node activations, column profile, percept and (every few) a frame."""
    t = world.ticks
    rec.time.append(t)
    rec.nodes.append(world.arch.node_activations())
    rec.profile.append(world.profile.copy())
    if t % FIELD_EVERY == 0:
        rec.percept_time.append(t)
        rec.percept.append(world.arch.sim.fields["percept"].u.copy())
    if t % FRAME_EVERY == 0:
        eye, centre = camera
        rgb, _ = world.sim.render(eye, centre, (0, 0, 1), *GIF_SIZE, fov=45.0, far=12.0)
        rec.frames.append(rgb)


def run_greedy(world: BulletWorld, values: np.ndarray, logic: EpisodeLogic,
               max_transitions: int = 30, rec: Recording | None = None) -> Recording:
    """Execute the greedy policy (ties: lowest index) until the target is deposited."""
    rec = rec or Recording()
    camera = overview_eye(world)

    def observe(w: BulletWorld) -> None:
        record_tick(w, rec, camera)

    world.observers.append(observe)
    B = len(world.behaviours)
    state, progress = B, 0
    try:
        for k in range(max_transitions):
            b = int(np.argmax(values[state, :B]))
            start = world.ticks
            a = world.attempt(b)
            s2, progress, _, terminal = logic.outcome(b, a, progress)
            rec.timeline.append((0, k + 1, state, b, start, world.ticks, outcome_of(a)))
            if terminal:
                rec.deposited = True
                for _ in range(8):  # a few more frames of the block in the container
                    world.idle_tick()
                break
            if not a.success:
                world.reset()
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


def write_gif(frames: list[np.ndarray], path: Path, tick_dt: float) -> None:
    """An animated GIF played in real time (one frame per FRAME_EVERY ticks), looping."""
    from PIL import Image

    if not frames:
        raise RuntimeError("no frames recorded")
    images = [Image.fromarray(f) for f in frames]
    ms = int(round(1000 * FRAME_EVERY * tick_dt))
    images[0].save(path, save_all=True, append_images=images[1:], duration=ms, loop=0,
                   optimize=False)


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
    ax1.set_title("greedy policy in physics" + (": target deposited" if rec.deposited else ""))
    nodes = np.array(rec.nodes)
    for n in names:
        j = world.arch.node_names.index(f"{n}.intention")
        ax2.plot(t, nodes[:, j], linewidth=0.9, label=n.replace("_", " "))
    ax2.axhline(0.0, color="k", linewidth=0.5, linestyle=":")
    ax2.set_ylabel("intention u")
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
    """Replace ``fields/demo/`` in the run's data.h5 with this episode's log."""
    from dftseq.record.fields import write_field_log as write
    from dftseq.record.writer import RunWriter

    path = run_dir / "data.h5"
    with h5py.File(path, "r+") as f:
        if "fields/demo" in f:
            del f["fields/demo"]
        write(RunWriter(f), log, prefix="demo/")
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


def demo(run_dir: str | Path, out: str | Path | None = None, seed: int = 0) -> Path:
    """Replay the run's learned policy in physics; returns the GIF's path (see :func:`gif_path`
    for ``out``)."""
    from dftseq.spec import load_task

    run_dir = Path(run_dir)
    spec_path = run_dir / "spec.resolved.yaml"
    if not spec_path.is_file():
        raise UserError(f"{run_dir}: not a run directory (no spec.resolved.yaml)")
    spec = load_task(spec_path).spec
    if spec.world != "bullet":
        spec = spec.model_copy(update={"world": "bullet"})
    values = load_values(run_dir)
    values = values[0] if values.ndim == 3 else values
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    try:
        rec = run_greedy(world, values, EpisodeLogic(spec))
        gif = gif_path(run_dir, out)
        write_gif(rec.frames, gif, world.tick_dt)
        _save_png(rec.frames[-1], gif.with_name(gif.stem + "_frame.png"))
        timeline_png(world, rec, gif.with_name(gif.stem + "_timeline.png"))
        if (run_dir / "data.h5").is_file():
            write_field_log(run_dir, field_log(world, rec))
    finally:
        world.close()
    return gif
