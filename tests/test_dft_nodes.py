"""Node dynamics: analytic fixed points, Euler-Maruyama noise scaling, two-phase order."""

import numpy as np
import pytest
from scipy.optimize import brentq

from dftseq.dft import Sigmoid, Simulator
from dftseq.dft.fastnodes import node_step


def test_node_settles_at_analytic_fixed_point_without_self_excitation():
    sim = Simulator(dt=1.0, seed=0)
    sim.add_node("a", tau=10.0, h=-5.0)
    sim.set_input("a", 3.2)
    sim.run(400)
    assert sim.activation("a") == pytest.approx(-5.0 + 3.2, abs=1e-9)


@pytest.mark.parametrize("kind,beta", [("logistic", 4.0), ("abs", 100.0)])
def test_self_excited_node_reaches_root_of_fixed_point_equation(kind, beta):
    sig = Sigmoid(kind, beta)
    sim = Simulator(dt=0.5, seed=0)
    sim.add_node("a", tau=5.0, h=-5.0, sigmoid=sig, self_excitation=5.0)
    sim.set_input("a", 5.0)  # monostable: the node ignites from rest
    sim.run(600)
    root = brentq(lambda u: -u - 5.0 + 5.0 + 5.0 * float(sig(u)), -10.0, 10.0)
    assert sim.activation("a") == pytest.approx(root, abs=1e-8)
    assert root > 0  # the upper (on) attractor


def test_coupled_nodes_fixed_point_is_linear_solution_when_subthreshold():
    # a -> b with weight 2; both far below threshold, so sigma ~ 0 and b ~ h + 2 sigma(a)
    sim = Simulator(dt=1.0, seed=0)
    sim.add_node("a", tau=10.0, h=-5.0)
    sim.add_node("b", tau=20.0, h=-3.0)
    sim.connect("a", "b", 2.0)
    sim.set_input("a", 6.0)  # a -> +1, sigma(a) = expit(4)
    sim.run(800)
    fa = 1.0 / (1.0 + np.exp(-4.0))
    assert sim.activation("b") == pytest.approx(-3.0 + 2.0 * fa, abs=1e-8)


def _noisy_variance(dt: float) -> float:
    sim = Simulator(dt=dt, seed=7)
    sim.add_node("a", tau=5.0, h=0.0, sigmoid=Sigmoid(beta=1e-9), noise=2.0)
    n = int(12000 / dt)
    xs = np.empty(n)
    for k in range(n):
        sim.step()
        xs[k] = sim.activation("a")
    return float(np.var(xs[n // 10:]))


def test_noise_scales_with_sqrt_dt_so_stationary_variance_is_dt_independent():
    # tau du = -u dt + q dW -> Var = q^2 / (2 tau) = 0.4; Euler-Maruyama gives
    # q^2 / (2 tau - dt), which tends to it as dt -> 0 (without sqrt(dt) it would scale with dt)
    v1, v2 = _noisy_variance(1.0), _noisy_variance(0.25)
    assert v1 == pytest.approx(4.0 / 9.0, rel=0.1)
    assert v2 == pytest.approx(4.0 / 9.75, rel=0.1)


def test_build_order_does_not_change_result():
    def build(order):
        sim = Simulator(dt=1.0, seed=3)
        for name in order:
            sim.add_node(name, tau=10.0, h=-5.0, self_excitation=2.0, noise=0.5)
        sim.connect("x", "y", 6.0)
        sim.connect("y", "x", -4.0)
        sim.connect("z", "y", 3.0)
        sim.set_input("x", 6.0)
        sim.set_input("z", 5.5)
        sim.run(200)
        return {n: sim.activation(n) for n in order}

    a, b = build(["x", "y", "z"]), build(["z", "y", "x"])
    for n in a:
        assert a[n] == pytest.approx(b[n], abs=1e-12)


def test_compiled_node_step_equals_simulator_step():
    sim = Simulator(dt=1.0, seed=0)
    for i, name in enumerate("abcd"):
        sim.add_node(name, tau=5.0 + i, h=-5.0 + i, self_excitation=1.0 + i)
    sim.connect("a", "b", 3.0)
    sim.connect("c", "a", -2.0)
    sim.connect("d", "c", 4.0)
    sim.set_input("a", 6.0)
    sim.set_input("d", 7.0)
    g = sim.nodes
    u, out = g.u.copy(), np.zeros(4)
    zeros = np.zeros(4)
    for _ in range(50):
        sim.step()
        node_step(u, out, g.W, g.h, sim.dt / g.tau, g.beta, g.theta, g.kind, g.stimulus,
                  zeros, zeros)
    np.testing.assert_allclose(u, g.u, atol=1e-12)
