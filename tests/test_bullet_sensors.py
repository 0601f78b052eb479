"""The youBot's sensor path: seeded sensor noise and the force-feedback ``holding`` signal."""

from __future__ import annotations

import numpy as np

from dftseq.bullet import staging
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.sensors import SensorNoise
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)


def make_world(seed: int = 0, **bullet) -> BulletWorld:
    spec = TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ, bullet=bullet)
    _, ws, ns = trial_seeds(seed, 0)
    return BulletWorld(spec, ws, ns)


def test_sensor_noise_is_zero_by_default_and_seeded():
    n = SensorNoise()
    img = np.full((4, 5, 3), 100, dtype=np.uint8)
    rng = np.random.default_rng(0)
    assert n.rgb(img, rng) is img and n.ir(np.ones(3), 0.5, rng).tolist() == [1, 1, 1]
    noisy = SensorNoise(pixel_std=10.0, depth_std=0.01, ir_std=0.02)
    a = noisy.rgb(img, np.random.default_rng(1))
    b = noisy.rgb(img, np.random.default_rng(1))
    assert a.dtype == np.uint8 and np.array_equal(a, b) and a.std() > 5
    r = noisy.ir(np.full(1000, 0.3), 0.5, np.random.default_rng(2))
    assert 0.015 < r.std() < 0.025 and r.max() <= 0.5
    z = noisy.depth(np.full(1000, 1.0), np.random.default_rng(3))
    assert 0.008 < z.std() < 0.012


def test_world_applies_its_sensor_noise_from_its_own_stream():
    w1, w2 = make_world(), make_world()
    try:
        assert w1.sensor_noise == SensorNoise()
        w1.sense(frame=True)
        clean = w1.rgb.copy()
        for w in (w1, w2):
            w.sensor_noise = SensorNoise(pixel_std=8.0, ir_std=0.05)
            w.sense(frame=True)
        assert np.array_equal(w1.rgb, w2.rgb)  # same seed, same noise
        assert np.abs(w1.rgb.astype(int) - clean).mean() > 3
        assert np.array_equal(w1.scene.layout.blocks, w2.scene.layout.blocks)
    finally:
        w1.close()
        w2.close()


def test_holding_follows_the_finger_forces():
    w = make_world(randomise=False)
    try:
        assert not w.holding  # fingers open, nothing between them
        staging.at_target(w, oriented=True)
        for name in ("reach", "close_gripper"):
            assert w.attempt(SEQ.index(name)).success
        w.sense()
        assert w.holding
        w.bot.finger_cmd = 0.025
        for _ in range(40):
            w.idle_tick()
        w.sense()
        assert not w.holding
    finally:
        w.close()
