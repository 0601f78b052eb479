"""Known answers for the DFT building blocks: patterns, projections, the Euler step's
inputs, callbacks and resets, each against a formula written out here."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from dftseq.dft import (
    PERIODIC,
    ZERO,
    Boost,
    Chain,
    Contract,
    Expand,
    Field,
    Gauss,
    Kernel,
    Pattern,
    Reorder,
    Simulator,
    Smooth,
    gauss_pattern,
)
from dftseq.dft.kernel import gauss_1d
from dftseq.dft.nodes import NodeGroup
from dftseq.dft.sigmoid import Sigmoid


# ------------------------------------------------------------------------ patterns
def test_gauss_pattern_1d_values_by_formula():
    got = gauss_pattern((7,), (2.5,), 1.5, amplitude=3.0)
    want = [3.0 * math.exp(-0.5 * ((i - 2.5) / 1.5) ** 2) for i in range(7)]
    np.testing.assert_allclose(got, want, rtol=1e-15)


def test_gauss_pattern_2d_is_the_outer_product_with_a_width_per_axis():
    got = gauss_pattern((4, 6), (1.0, 4.0), (0.8, 2.0), amplitude=2.0)
    rows = [math.exp(-0.5 * ((i - 1.0) / 0.8) ** 2) for i in range(4)]
    cols = [math.exp(-0.5 * ((j - 4.0) / 2.0) ** 2) for j in range(6)]
    np.testing.assert_allclose(got, 2.0 * np.outer(rows, cols), rtol=1e-15)
    assert got.shape == (4, 6)


def test_gauss_pattern_periodic_takes_the_short_way_round():
    n = 10
    got = gauss_pattern((n,), (0.0,), 1.0, periodic=True)
    want = [math.exp(-0.5 * min(i, n - i) ** 2) for i in range(n)]
    np.testing.assert_allclose(got, want, rtol=1e-15)
    flat = gauss_pattern((n,), (0.0,), 1.0)  # without wrap the far end is far
    assert flat[-1] == pytest.approx(math.exp(-0.5 * 81))


def test_gauss_pattern_zero_width_is_a_one_at_the_nearest_cell():
    np.testing.assert_array_equal(gauss_pattern((5,), (2.2,), 0.0, amplitude=4.0),
                                  [0, 0, 4.0, 0, 0])
    np.testing.assert_array_equal(gauss_pattern((5,), (2.7,), 0.0), [0, 0, 0, 1.0, 0])


def test_gauss_1d_spans_the_cutoff_and_normalises_on_request():
    g = gauss_1d(1.2, 3.0, normalized=False)
    r = math.ceil(3.6)
    assert g.size == 2 * r + 1 and g[r] == 1.0
    np.testing.assert_allclose(g, [math.exp(-0.5 * (x / 1.2) ** 2) for x in range(-r, r + 1)])
    assert gauss_1d(1.2, 3.0, normalized=True).sum() == pytest.approx(1.0)
    np.testing.assert_array_equal(gauss_1d(0.0, 5.0, True), [1.0])


# ------------------------------------------------------------------------ projections
X = np.arange(24.0).reshape(2, 3, 4)


@pytest.mark.parametrize(("axes", "mode", "want"), [
    (None, "sum", X.sum()), (None, "max", 23.0),
    ((0,), "sum", X.sum(axis=0)), ((1, 2), "max", np.array([11.0, 23.0])),
    ((-1,), "sum", X.sum(axis=2)), ((-2, 0), "max", X.max(axis=(0, 1))),
])
def test_contract_sums_or_maximises_the_given_axes(axes, mode, want):
    op = Contract(axes=axes, mode=mode)
    got = op(X)
    np.testing.assert_array_equal(got, want)
    assert op.out_shape(X.shape) == np.shape(want)


def test_contract_refuses_an_unknown_mode():
    with pytest.raises(ValueError, match="Contract mode must be 'sum' or 'max', not 'mean'"):
        Contract(mode="mean")


@pytest.mark.parametrize(("axis", "shape"), [(0, (5, 3)), (1, (3, 5)), (-1, (3, 5)),
                                             (-2, (5, 3))])
def test_expand_inserts_the_axis_where_numpy_does(axis, shape):
    x = np.array([1.0, 2.0, 3.0])
    op = Expand(axis=axis, size=5)
    assert op.out_shape((3,)) == shape
    got = op(x)
    assert got.shape == shape
    np.testing.assert_array_equal(got, np.broadcast_to(np.expand_dims(x, axis), shape))
    # a ridge: every slice along the new axis is the input
    np.testing.assert_array_equal(np.moveaxis(got, axis, 0)[4], x)


def test_boost_pattern_reorder_and_chain():
    np.testing.assert_array_equal(Boost((2, 3))(np.float64(0.5)), np.full((2, 3), 0.5))
    assert Boost((2, 3)).out_shape(()) == (2, 3)
    pat = Pattern([1, 2, 4])  # ints: the pattern is kept as float64
    np.testing.assert_array_equal(pat(np.float64(0.25)), [0.25, 0.5, 1.0])
    assert pat.out_shape(()) == (3,) and pat.pattern.dtype == np.float64
    r = Reorder((2, 0, 1))
    assert r.out_shape((2, 3, 4)) == (4, 2, 3)
    np.testing.assert_array_equal(r(X), np.transpose(X, (2, 0, 1)))
    chain = Chain(Contract(axes=(0,)), Reorder((1, 0)), Contract(axes=(1,), mode="max"))
    assert chain.out_shape(X.shape) == (4,)
    np.testing.assert_array_equal(chain(X), X.sum(axis=0).T.max(axis=1))


def test_smooth_of_a_delta_is_the_gaussian_with_its_peak_amplitude():
    n = 21
    delta = np.zeros(n)
    delta[10] = 1.0
    got = Smooth((n,), 2.0, amplitude=3.0)(delta)
    want = [3.0 * math.exp(-0.5 * ((i - 10) / 2.0) ** 2) for i in range(n)]
    np.testing.assert_allclose(got, want, atol=1e-12)
    normed = Smooth((n,), 2.0, amplitude=3.0, normalized=True)(delta)
    assert normed.sum() == pytest.approx(3.0)
    edge = np.zeros(n)
    edge[0] = 1.0
    wraps = Smooth((n,), 2.0, border=PERIODIC)(edge)
    cut = Smooth((n,), 2.0, border=ZERO)(edge)
    assert wraps[-1] == pytest.approx(math.exp(-0.5 * 0.25)) and cut[-1] == pytest.approx(0.0)
    with pytest.raises(ValueError, match=r"Smooth built for shape \(21,\), got \(20,\)"):
        Smooth((n,), 2.0).out_shape((20,))


# ------------------------------------------------------------------------ the Euler step
@pytest.mark.parametrize("inp", [
    0.7,  # a scalar
    np.float32(0.7),
    np.array([0.1, 0.2, 0.3, 0.4]),  # one row, broadcast over the field's rows
    np.arange(12.0).reshape(3, 4)[:, ::-1],  # not contiguous
    np.arange(12, dtype=np.float32).reshape(3, 4),  # another dtype
])
def test_field_integrate_is_the_euler_formula_for_any_input_it_broadcasts(inp):
    f = Field("f", (3, 4), tau=4.0, h=-2.0)
    f.u = np.linspace(-3.0, 3.0, 12).reshape(3, 4)
    u0 = f.u.copy()
    f.integrate(inp, 0.5, None)
    want = u0 + 0.5 / 4.0 * (-u0 + (-2.0) + np.broadcast_to(np.asarray(inp, np.float64),
                                                             (3, 4)))
    np.testing.assert_allclose(f.u, want, rtol=1e-14)
    assert f.u.shape == (3, 4) and f.u.dtype == np.float64


def test_field_integrate_adds_the_scaled_noise():
    f = Field("f", (5,), tau=2.0, h=0.0, noise=3.0)
    xi = np.array([1.0, -1.0, 0.5, 0.0, 2.0])
    f.integrate(np.zeros(5), 0.25, xi)
    np.testing.assert_allclose(f.u, math.sqrt(0.25) / 2.0 * 3.0 * xi, rtol=1e-14)


def test_field_input_is_stimulus_plus_lateral_interaction():
    sim = Simulator(dt=1.0, seed=0)
    kern = Kernel((Gauss(2.0, 1.0, normalized=False),), global_inhibition=-0.1, border=ZERO)
    f = sim.add_field("f", (9,), tau=5.0, h=-1.0, kernel=kern)
    f.output = np.zeros(9)
    f.output[4] = 1.0
    sim.set_input("f", np.arange(9.0))
    got = sim._field_input(f)
    lateral = [2.0 * math.exp(-0.5 * (i - 4) ** 2) - 0.1 for i in range(9)]
    np.testing.assert_allclose(got, np.arange(9.0) + lateral, atol=1e-12)
    plain = sim.add_field("g", (3,), tau=5.0, h=-1.0)
    sim.set_input("g", 2.5)
    np.testing.assert_array_equal(sim._field_input(plain), [2.5, 2.5, 2.5])


def test_set_input_copies_arrays_and_broadcasts_scalars():
    sim = Simulator(dt=1.0, seed=0)
    sim.add_field("f", (2, 3))
    a = np.ones((2, 3))
    sim.set_input("f", a)
    a[0, 0] = 9.0
    assert sim.fields["f"].stimulus[0, 0] == 1.0  # a copy, not the caller's array
    sim.set_input("f", np.array([1, 2, 3]))  # ints, broadcast over rows
    np.testing.assert_array_equal(sim.fields["f"].stimulus, [[1.0, 2, 3], [1, 2, 3]])
    assert sim.fields["f"].stimulus.dtype == np.float64
    sim.set_input("f", 0.5)
    np.testing.assert_array_equal(sim.fields["f"].stimulus, np.full((2, 3), 0.5))
    sim.add_node("n")
    sim.set_input("n", np.float64(1.5))
    assert sim.nodes.stimulus[0] == 1.5


def test_an_input_callback_sets_the_stimulus_from_the_time_before_each_step():
    sim = Simulator(dt=0.5, seed=0)
    sim.add_node("n", tau=1.0, h=0.0)
    seen = []

    def drive(t):
        seen.append(t)
        return 2.0 * t
    sim.set_input_callback("n", drive)
    sim.run(3)
    assert seen == [0.0, 0.5, 1.0]
    assert sim.nodes.stimulus[0] == 2.0  # from t = 1.0
    sim.set_input_callback("n", None)  # removed: the stimulus stays as last set
    sim.run(1)
    assert seen == [0.0, 0.5, 1.0] and sim.nodes.stimulus[0] == 2.0
    sim.set_input_callback("n", None)  # removing twice is fine
    with pytest.raises(KeyError, match="no element named 'm'"):
        sim.set_input_callback("m", drive)


def test_reset_puts_activations_at_rest_clears_stimuli_and_time_but_not_the_rng():
    sim = Simulator(dt=1.0, seed=3)
    sim.add_node("n", tau=2.0, h=-1.5, noise=1.0)
    sim.add_field("f", (4,), tau=2.0, h=-2.0, noise=1.0)
    sim.set_input("n", 3.0)
    sim.set_input("f", 1.0)
    sim.run(4)
    before = copy.deepcopy(sim.rng)
    sim.reset()
    assert sim.time == 0.0 and sim.steps == 0
    assert sim.nodes.u[0] == -1.5 and sim.nodes.stimulus[0] == 0.0
    np.testing.assert_array_equal(sim.fields["f"].u, np.full(4, -2.0))
    np.testing.assert_array_equal(sim.fields["f"].stimulus, np.zeros(4))
    after = sim.rng.standard_normal(3)
    np.testing.assert_array_equal(after, before.standard_normal(3))  # not reseeded: it goes on
    assert not np.array_equal(after, np.random.Generator(np.random.SFC64(3)).standard_normal(3))
    np.testing.assert_array_equal(sim.nodes.output, Sigmoid()(np.array([-1.5])))


def test_node_group_reset_restores_rest_and_outputs():
    g = NodeGroup()
    g.add("a", 1.0, -2.0, Sigmoid(beta=4.0), 0.0, 0.0)
    g.add("b", 1.0, 1.0, Sigmoid(beta=4.0), 0.0, 0.0)
    g.u = np.array([5.0, -5.0])
    g.stimulus = np.array([1.0, 2.0])
    g.reset()
    np.testing.assert_array_equal(g.u, [-2.0, 1.0])
    np.testing.assert_array_equal(g.stimulus, [0.0, 0.0])
    np.testing.assert_allclose(g.output, 1 / (1 + np.exp(-4.0 * np.array([-2.0, 1.0]))))
    assert g.u is not g.h  # a copy: stepping must not move the resting levels


# ------------------------------------------------------------------------ building checks
def test_field_and_kernel_refuse_bad_shapes_widths_and_borders():
    with pytest.raises(ValueError, match=r"field 'f': shape \(\) must have 1-3 axes \(use "
                       r"Simulator.add_node for 0D nodes\)$"):
        Field("f", ())
    with pytest.raises(ValueError, match=r"field 'f': shape \(2, 2, 2, 2\) must have 1-3"):
        Field("f", (2, 2, 2, 2))
    with pytest.raises(ValueError, match="field 'f': tau must be > 0"):
        Field("f", (3,), tau=0.0)
    assert Field("f", (2, 2, 2)).u.shape == (2, 2, 2)  # three axes are fine
    with pytest.raises(ValueError, match="unknown border 'mirror'"):
        Kernel(border="mirror")
    with pytest.raises(ValueError, match=r"Gauss sigma \(1.0, 2.0\) does not match a 3-D"):
        Gauss(1.0, (1.0, 2.0)).sigmas(3)
    assert Gauss(1.0, 2).sigmas(2) == (2.0, 2.0)
    assert Gauss(1.0, (1, 3)).sigmas(2) == (1.0, 3.0)


def test_add_field_takes_an_int_or_a_tuple_shape_and_its_parameters():
    sim = Simulator(dt=1.0, seed=0)
    f = sim.add_field("f", 5, tau=3.0, h=-1.0, noise=0.5)
    g = sim.add_field("g", (2, 4))
    assert f.shape == (5,) and g.shape == (2, 4)
    assert (f.tau, f.h, f.noise) == (3.0, -1.0, 0.5) and f.sigmoid == Sigmoid()
    np.testing.assert_array_equal(f.u, np.full(5, -1.0))
    with pytest.raises(ValueError, match="element 'f' already exists"):
        sim.add_field("f", 3)


def test_field_output_is_the_sigmoid_for_contiguous_and_strided_activations():
    f = Field("f", (4, 6), sigmoid=Sigmoid(beta=2.0, theta=0.5))
    u = np.linspace(-2.0, 2.0, 24).reshape(4, 6)
    want = 1.0 / (1.0 + np.exp(-2.0 * (u - 0.5)))
    f.u = u.copy()
    np.testing.assert_allclose(f.compute_output(), want, rtol=1e-12)
    f.u = u.T.copy().T  # the same values, Fortran order
    assert not f.u.flags.c_contiguous
    np.testing.assert_allclose(f.compute_output(), want, rtol=1e-12)
    f.u = u.copy()
    f.reset()
    np.testing.assert_allclose(f.output, np.full((4, 6), 1 / (1 + np.exp(-2.0 * (-5.5)))))


def test_field_integrate_takes_a_strided_or_read_only_activation():
    for make in (lambda u: np.asfortranarray(u), lambda u: _read_only(u)):
        f = Field("f", (3, 4), tau=2.0, h=0.0)
        u0 = np.linspace(-1.0, 1.0, 12).reshape(3, 4)
        f.u = make(u0.copy())
        f.integrate(np.ones((3, 4)), 1.0, None)
        np.testing.assert_allclose(f.u, u0 + 0.5 * (-u0 + 1.0), rtol=1e-14)
        assert f.u.flags.c_contiguous and f.u.flags.writeable


def _read_only(u):
    u.flags.writeable = False
    return u


def test_a_noisy_field_without_draws_integrates_without_noise():
    f = Field("f", (4,), tau=2.0, h=0.0, noise=5.0)
    f.integrate(np.full(4, 2.0), 1.0, None)  # xi None: this step has no noise
    np.testing.assert_array_equal(f.u, np.full(4, 1.0))


def test_gauss_1d_below_unit_width_and_gauss_pattern_lengths_must_match():
    g = gauss_1d(0.8, 2.0, normalized=False)
    assert g.size == 2 * 2 + 1
    np.testing.assert_allclose(g, [math.exp(-0.5 * (x / 0.8) ** 2) for x in range(-2, 3)])
    with pytest.raises(ValueError):
        gauss_pattern((4, 5), (1.0,), 1.0)  # one centre for two axes


def test_kernel_components_become_a_tuple_and_an_empty_kernel_is_zero():
    k = Kernel([Gauss(1.0, 1.0)])
    assert isinstance(k.components, tuple)
    assert hash(k) == hash(Kernel((Gauss(1.0, 1.0),)))
    np.testing.assert_array_equal(Kernel().dense(2), np.zeros((1, 1)))
    np.testing.assert_array_equal(Kernel().bind((5,)).apply(np.ones(5)), np.zeros(5))
    inhibit = Kernel(global_inhibition=-0.5).bind((3,)).apply(np.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(inhibit, np.full(3, -3.0))


def test_a_unit_delta_kernel_is_the_identity_and_global_gain_one_is_added():
    delta = Kernel((Gauss(1.0, 0.0, normalized=False),))  # every entry of the kernel is 1
    np.testing.assert_array_equal(delta.dense(1), [1.0])
    f = np.array([0.5, 1.0, 2.0, 0.0, 3.0])
    np.testing.assert_allclose(delta.bind((5,)).apply(f), f, atol=1e-15)
    plus = Kernel(global_inhibition=1.0).bind((3,)).apply(np.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(plus, np.full(3, 6.0))


# ---- the node vector and the simulator's bookkeeping (mutmut's survivors in nodes/simulator)
def _logistic(u: float, beta: float, theta: float) -> float:
    return 1.0 / (1.0 + math.exp(-beta * (u - theta)))


def _abs(u: float, beta: float, theta: float) -> float:
    x = beta * (u - theta)
    return 0.5 * (1.0 + x / (1.0 + abs(x)))


def test_node_outputs_use_each_nodes_own_kind_beta_and_theta():
    """sigma_i(u_i) with per-node sigmoids: all logistic (the fast path) and mixed."""
    g = NodeGroup()
    g.add("a", 10.0, 0.5, Sigmoid("logistic", 4.0, 1.5), 0.0, 0.0)
    g.add("b", 10.0, -0.25, Sigmoid("logistic", 2.0, -1.0), 0.0, 0.0)
    np.testing.assert_allclose(g.compute_output(),
                               [_logistic(0.5, 4.0, 1.5), _logistic(-0.25, 2.0, -1.0)],
                               rtol=1e-15)
    g.add("c", 10.0, 0.75, Sigmoid("abs", 3.0, 0.25), 0.0, 0.0)
    np.testing.assert_allclose(g.compute_output(),
                               [_logistic(0.5, 4.0, 1.5), _logistic(-0.25, 2.0, -1.0),
                                _abs(0.75, 3.0, 0.25)], rtol=1e-15)
    np.testing.assert_allclose(g.output, g.compute_output())  # add() refreshes the output


def test_node_group_add_checks_tau_and_returns_the_named_handle():
    g = NodeGroup()
    with pytest.raises(ValueError, match=r"^node 'x': tau must be > 0$"):
        g.add("x", 0.0, -5.0, Sigmoid(), 0.0, 0.0)
    assert len(g) == 0
    node = g.add("y", 1e-9, -5.0, Sigmoid(), 0.0, 0.0)
    assert (node.name, node.index, node.shape) == ("y", 0, ())
    assert g.add("z", 2.0, -5.0, Sigmoid(), 0.0, 0.0).index == 1


def test_simulator_defaults_and_its_checks():
    sim = Simulator()
    assert (sim.dt, sim.time, sim.steps) == (1.0, 0.0, 0)
    ref = np.random.Generator(np.random.SFC64(0))
    assert sim.rng.standard_normal() == ref.standard_normal()  # default seed 0
    for bad in (0.0, -1.0):
        with pytest.raises(ValueError, match=r"^dt must be > 0$"):
            Simulator(dt=bad)
    assert sim.add_field("f", 4).name == "f" and sim.fields["f"].tau == 10.0
    assert sim.add_node("n").name == "n" and sim.nodes.tau[0] == 10.0
    with pytest.raises(ValueError, match="element 'n' already exists"):
        sim.add_node("n")
    with pytest.raises(ValueError, match="element 'f' already exists"):
        sim.add_node("f")
    with pytest.raises(ValueError, match=r"^connect 'f' \(4,\) -> 'n' \(\): give a projection "
                       r"op \(e\.g\. Contract\(mode='max'\)\)$"):
        sim.connect("f", "n")


def test_steps_count_one_per_step_and_reset_clears_them():
    sim = Simulator(dt=0.5)
    sim.add_node("a")
    sim.run(3)
    assert sim.steps == 3 and sim.time == 1.5
    sim.step()
    assert sim.steps == 4
    sim.reset()
    assert (sim.steps, sim.time) == (0, 0.0)


def test_connect_takes_handles_and_adds_node_weights():
    """Handles work as names; a second connection of one pair adds to the first, and a
    node's connection to itself adds to its self-excitation; the default weight is 1."""
    sim = Simulator()
    a = sim.add_node("a", self_excitation=2.0)
    b = sim.add_node("b")
    f = sim.add_field("f", 3)
    sim.connect(a, b, 0.5)
    sim.connect("a", "b", 0.25)
    sim.connect(a, a)
    sim.connect(b, f, 2.0)
    W = sim.nodes.W
    assert W[1, 0] == 0.75 and W[0, 0] == 3.0 and W[0, 1] == 0.0
    sim.set_input("b", 3.0)
    sim.step()  # f receives 2 * sigma(u_b) from b's output at rest (-5)
    s_b = _logistic(-5.0, 4.0, 0.0)
    np.testing.assert_allclose(sim.activation("f"), -5.0 + 0.1 * (2.0 * s_b), rtol=1e-12)


def test_set_input_stores_a_float_copy():
    sim = Simulator()
    sim.add_field("f", 3)
    value = np.array([1, 2, 3])
    sim.set_input("f", value)
    stim = sim.fields["f"].stimulus
    assert stim.dtype == np.float64 and stim is not value
    stim[0] = 0.5  # a float field keeps fractions written into it
    assert stim[0] == 0.5 and value[0] == 1


def test_noise_draws_follow_sorted_names_and_skip_noiseless_elements():
    """Euler-Maruyama by hand: one step from rest adds sqrt(dt)/tau q xi, with xi from one
    SFC64 stream: the noisy nodes (sorted by name, all drawn when any is noisy), then only
    the noisy fields, in sorted order; noiseless elements draw nothing."""
    dt, tau, q = 0.25, 5.0, 0.5
    sim = Simulator(dt=dt, seed=11)
    sim.add_node("zeta", tau=tau, h=0.0, noise=q)
    sim.add_node("alpha", tau=tau, h=0.0, noise=0.25)
    sim.add_field("b_noisy", 3, tau=tau, h=0.0, noise=q)
    sim.add_field("a_quiet", 2, tau=tau, h=0.0)
    sim.step()
    rng = np.random.Generator(np.random.SFC64(11))
    xi_nodes = rng.standard_normal(2)  # alpha, zeta
    xi_field = rng.standard_normal(3)
    c = math.sqrt(dt) / tau
    # h = u = 0 and no couplings: no drift, only the noise term
    np.testing.assert_allclose([sim.activation("alpha"), sim.activation("zeta")],
                               [c * 0.25 * xi_nodes[0], c * q * xi_nodes[1]],
                               rtol=1e-13)
    np.testing.assert_allclose(sim.activation("b_noisy"), c * q * xi_field, rtol=1e-13)
    np.testing.assert_array_equal(sim.activation("a_quiet"), np.zeros(2))
    # without noisy nodes nothing is drawn for them: the field's draw comes first
    sim2 = Simulator(dt=dt, seed=11)
    sim2.add_node("n", tau=tau, h=0.0)
    sim2.add_field("b_noisy", 3, tau=tau, h=0.0, noise=q)
    sim2.step()
    first = np.random.Generator(np.random.SFC64(11)).standard_normal(3)
    np.testing.assert_allclose(sim2.activation("b_noisy"), c * q * first, rtol=1e-13)
    assert sim2.activation("n") == 0.0
