"""Fields at dt != 1 (eq. (1)): the Euler factor dt/tau and the noise factor sqrt(dt)/tau.

Below threshold and without lateral interaction a field with a constant stimulus s relaxes
as u(t) = h + s (1 - exp(-t/tau)); explicit Euler converges to that at first order in dt.
Euler-Maruyama noise q adds sqrt(dt)/tau q xi per step, so one step from rest has variance
dt q^2 / tau^2 and the stationary variance is q^2 / (tau (2 - dt/tau)) -> q^2 / (2 tau).
"""

import numpy as np
import pytest

from dftseq.dft import Simulator

TAU, H, S = 10.0, -5.0, 3.0  # u -> h + s = -2: below the sigmoid's threshold 0
DTS = (1.0, 0.5, 0.25)


def _relax(dt: float, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """(times, activation of a 7-site 1D field) every step up to ``t_end``."""
    sim = Simulator(dt=dt, seed=0)
    sim.add_field("f", 7, tau=TAU, h=H)
    sim.set_input("f", S)
    times, us = [], []
    while sim.time < t_end - 1e-9:
        sim.step()
        times.append(sim.time)
        us.append(sim.activation("f").copy())
    return np.array(times), np.array(us)


def _analytic(t: np.ndarray) -> np.ndarray:
    return H + S * (1.0 - np.exp(-t / TAU))


@pytest.mark.parametrize("dt", DTS)
def test_field_relaxes_to_the_analytic_solution_at_any_dt(dt):
    t, u = _relax(dt, 5 * TAU)
    assert np.allclose(u, u[:, :1])  # a homogeneous stimulus keeps the field homogeneous
    exact = _analytic(t)
    # explicit Euler: |u_n - u(t_n)| <= s dt/tau max_x (x e^-x / 2) = s dt/tau / (2e)
    err = np.abs(u[:, 0] - exact)
    assert err.max() <= S * dt / TAU / (2 * np.e) * 1.05
    # the step itself: u_n = h + s (1 - (1 - dt/tau)^n)
    n = np.arange(1, len(t) + 1)
    np.testing.assert_allclose(u[:, 0], H + S * (1 - (1 - dt / TAU) ** n), rtol=0, atol=1e-12)
    assert t[-1] == pytest.approx(5 * TAU)


def test_euler_error_is_first_order_in_dt():
    errors = []
    for dt in DTS:
        t, u = _relax(dt, 2 * TAU)
        errors.append(np.abs(u[:, 0] - _analytic(t)).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), ratios  # halving dt halves the error


def _noisy(dt: float, q: float, sites: int, seed: int) -> Simulator:
    sim = Simulator(dt=dt, seed=seed)
    sim.add_field("f", sites, tau=TAU, h=H, noise=q)
    return sim


@pytest.mark.parametrize("dt", DTS)
def test_one_noise_step_has_variance_dt_q2_over_tau2(dt):
    q, sites = 2.0, 40000
    sim = _noisy(dt, q, sites, seed=1)
    sim.step()  # from rest (u = h, no input): the increment is the noise alone
    du = sim.activation("f") - H
    expected = dt * q**2 / TAU**2
    assert abs(du.mean()) < 4 * np.sqrt(expected / sites)
    assert du.var() == pytest.approx(expected, rel=0.03)  # sd of the estimate: 0.7 %


@pytest.mark.parametrize("dt", DTS)
def test_stationary_noise_variance_matches_the_ornstein_uhlenbeck_limit(dt):
    q, sites = 2.0, 4000
    sim = _noisy(dt, q, sites, seed=2)
    sim.run(int(10 * TAU / dt))  # burn-in: 10 tau
    samples = []
    for _ in range(8):  # snapshots 2 tau apart: nearly independent
        sim.run(int(2 * TAU / dt))
        samples.append(sim.activation("f").copy())
    var = np.var(np.array(samples))
    assert var == pytest.approx(q**2 / (TAU * (2 - dt / TAU)), rel=0.04)
    # and it converges on the continuous-time value q^2 / (2 tau) as dt -> 0
    assert var == pytest.approx(q**2 / (2 * TAU), rel=0.04 + dt / TAU)
