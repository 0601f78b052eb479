"""Field regimes (reference/dft.md 3.7): detection, self-sustained memory, selection; kernels."""

import numpy as np
import pytest
import scipy.fft as sfft

from dftseq.dft import (
    ZERO,
    Chain,
    Contract,
    Expand,
    Gauss,
    Kernel,
    Pattern,
    Simulator,
    Smooth,
    gauss_pattern,
)
from dftseq.dft import kernel as kernel_module
from dftseq.dft.kernel import PERIODIC

N = 100


def _field_1d(excitation: float, inhibition: float, global_: float) -> Simulator:
    sim = Simulator(dt=1.0, seed=0)
    comps = [Gauss(excitation, 5.0)]
    if inhibition:
        comps.append(Gauss(-inhibition, 10.0))
    sim.add_field("f", N, tau=20.0, h=-5.0, kernel=Kernel(tuple(comps), global_))
    return sim


def _peak_after_removal(sim: Simulator) -> tuple[float, float]:
    sim.set_input("f", gauss_pattern((N,), (50,), 5.0, 8.0))
    sim.run(300)
    during = float(sim.activation("f").max())
    sim.set_input("f", 0.0)
    sim.run(1000)
    return during, float(sim.activation("f").max())


def test_memory_regime_peak_is_self_sustained_after_input_removal():
    sim = _field_1d(30.0, 27.5, 0.0)
    during, after = _peak_after_removal(sim)
    assert during > 0 and after > 2.0
    u = sim.activation("f")
    assert abs(int(np.argmax(u)) - 50) <= 1  # the peak stays where the input was
    assert u[0] < 0 and u[99] < 0  # and stays localised


def test_stabilized_regime_peak_decays_after_input_removal():
    during, after = _peak_after_removal(_field_1d(17.5, 15.0, 0.0))
    assert during > 0
    assert after == pytest.approx(-5.0, abs=1e-3)


def test_selection_field_picks_one_of_two_inputs():
    sim = _field_1d(17.5, 0.0, -0.9)
    sim.set_input("f", gauss_pattern((N,), (30,), 5.0, 6.0) + gauss_pattern((N,), (70,), 5.0, 5.5))
    sim.run(500)
    u = sim.activation("f")
    assert u[30] > 0 > u[70]
    assert int(np.argmax(u)) == 30
    # without the global inhibition both peaks form
    sim2 = _field_1d(17.5, 0.0, 0.0)
    sim2.set_input("f", sim.fields["f"].stimulus)
    sim2.run(500)
    u2 = sim2.activation("f")
    assert u2[30] > 0 and u2[70] > 0


def test_periodic_kernel_wraps_and_zero_border_does_not():
    k_per = Kernel((Gauss(1.0, 2.0),))
    k_zero = Kernel((Gauss(1.0, 2.0),), border=ZERO)
    f = np.zeros(20)
    f[0] = 1.0
    per, zero = k_per.bind((20,)).apply(f), k_zero.bind((20,)).apply(f)
    assert per.sum() == pytest.approx(1.0)  # normalised kernel, nothing lost
    assert per[19] == pytest.approx(per[1]) and per[19] > 0.1
    assert zero[19] == pytest.approx(0.0, abs=1e-12)
    assert zero[1] == pytest.approx(per[1])
    k = k_zero.dense(1)
    full = np.convolve(f, k, mode="full")[k.size // 2: k.size // 2 + f.size]
    np.testing.assert_allclose(full, zero, atol=1e-12)


def test_2d_fft_convolution_matches_direct_sum():
    rng = np.random.default_rng(1)
    f = rng.random((16, 24))
    kern = Kernel((Gauss(3.0, (1.5, 2.0)), Gauss(-1.0, 3.0)), global_inhibition=-0.01)
    out = kern.bind(f.shape).apply(f)
    k = kern.dense(2)
    hr, hc = k.shape[0] // 2, k.shape[1] // 2
    ref = np.zeros_like(f)
    for i in range(16):
        for j in range(24):
            for a in range(k.shape[0]):
                for b in range(k.shape[1]):
                    ref[(i + a - hr) % 16, (j + b - hc) % 24] += k[a, b] * f[i, j]
    np.testing.assert_allclose(out, ref - 0.01 * f.sum(), atol=1e-10)


def test_projections_contract_expand_pattern_and_smooth():
    sim = Simulator(dt=1.0, seed=0)
    sim.add_field("p", (8, 12), tau=1.0, h=-5.0)
    sim.add_field("ridge", (8, 12), tau=1.0, h=0.0)
    sim.add_field("col", 12, tau=1.0, h=0.0)
    sim.add_field("pre", 12, tau=1.0, h=0.0)
    sim.add_node("n", tau=1.0, h=0.0)
    stim = np.zeros((8, 12))
    stim[2, 5] = 15.0
    sim.set_input("p", stim)
    sim.connect("p", "col", 1.0, Contract(axes=(0,), mode="max"))
    sim.connect("col", "ridge", 2.0, Expand(0, 8))
    sim.connect("p", "n", 1.0, Chain(Contract(mode="max")))
    sim.connect("n", "pre", 1.0, Pattern(gauss_pattern((12,), (6,), 2.0)))
    sim.connect("col", "pre", 1.0, Smooth((12,), 1.0))
    sim.run(3)
    col = sim.activation("col")
    assert col[5] == pytest.approx(1.0, abs=1e-6) and col[0] < 1e-8
    ridge = sim.activation("ridge")
    # a ridge: constant along the new axis, 2 x the column field's output read in this step
    np.testing.assert_allclose(ridge[:, 5], 2.0 * sim.output("col")[5], atol=1e-12)
    assert sim.activation("n") == pytest.approx(1.0, abs=1e-6)
    assert int(np.argmax(sim.activation("pre"))) in (5, 6)


def test_connect_rejects_shape_mismatch():
    sim = Simulator()
    sim.add_field("a", 10)
    sim.add_node("n")
    with pytest.raises(ValueError, match="projection"):
        sim.connect("a", "n")
    with pytest.raises(ValueError, match="op maps"):
        sim.connect("a", "n", op=Contract(axes=()))


def test_build_order_of_fields_nodes_and_couplings_does_not_change_result():
    """Two-phase step: every coupling reads last step's outputs, whatever the build order."""
    kern = Kernel((Gauss(10.0, 3.0), Gauss(-5.0, 8.0)), global_inhibition=-0.05)

    def build(reverse: bool) -> dict[str, np.ndarray]:
        sim = Simulator(dt=1.0, seed=7)
        elements = [lambda: sim.add_field("a", 40, tau=10.0, kernel=kern, noise=0.2),
                    lambda: sim.add_field("b", (6, 40), tau=8.0, noise=0.2),
                    lambda: sim.add_node("n", tau=5.0, self_excitation=4.0, noise=0.2)]
        couplings = [("a", "b", 2.0, Expand(axis=0, size=6)),
                     ("b", "a", 1.5, Contract(axes=(0,), mode="max")),
                     ("a", "n", 6.0, Contract(mode="max")),
                     ("n", "a", -2.0, None)]
        for make in (elements[::-1] if reverse else elements):
            make()
        for src, dst, w, op in (couplings[::-1] if reverse else couplings):
            sim.connect(src, dst, w, op)
        sim.set_input("a", gauss_pattern((40,), (20,), 3.0, 7.0))
        sim.run(150)
        return {k: np.array(sim.activation(k)) for k in ("a", "b", "n")}

    fwd, rev = build(False), build(True)
    assert fwd["n"] > 0.0 and fwd["a"].max() > 0.0  # the loop did something
    for k in fwd:
        np.testing.assert_allclose(fwd[k], rev[k], atol=1e-10)


@pytest.mark.parametrize("border", [PERIODIC, ZERO])
@pytest.mark.parametrize("shape", [(72,), (80,), (24, 80), (7, 9, 11)])
@pytest.mark.parametrize("route", ["pocketfft", "public"])
def test_direct_pocketfft_convolution_is_scipy_fft_bit_for_bit(border, shape, route,
                                                               monkeypatch):
    """The lateral convolution calls pocketfft directly; it must give exactly what
    ``scipy.fft.rfftn``/``irfftn`` give (the route it replaces, and the one it takes on a
    scipy without that binding), on every call (the padded buffer is reused)."""
    assert kernel_module._pocketfft is not None  # this scipy has the direct route
    if route == "public":
        monkeypatch.setattr(kernel_module, "_pocketfft", None)
    kern = Kernel((Gauss(3.0, 1.5), Gauss(-1.0, 4.0)), global_inhibition=-0.02, border=border)
    conv = kern.bind(shape)
    rng = np.random.default_rng(7)
    padded = conv._fft_shape != conv.shape
    assert padded == (border == ZERO)
    for _ in range(3):
        f = rng.random(shape)
        spec = sfft.rfftn(f, s=conv._fft_shape if padded else None, workers=1)
        spec *= conv._spectrum
        want = sfft.irfftn(spec, s=conv._fft_shape, workers=1)
        want = want[tuple(slice(0, n) for n in shape)] + kern.global_inhibition * f.sum()
        got = conv.apply(f)
        assert got.shape == shape
        np.testing.assert_array_equal(got, want)
