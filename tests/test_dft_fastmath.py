"""The branch-free exp, logistic, log and sincos(2 pi u) of dftseq.dft.fastmath."""

import numba
import numpy as np
from scipy.special import expit

from dftseq.dft import fastmath as fm

PI_LD = np.longdouble("3.14159265358979323846264338327950288")


def _ulps(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.max(np.abs(got - want) / np.spacing(np.abs(want))))


def test_exp_is_within_two_ulp_of_libm_over_its_whole_range():
    x = np.concatenate([np.linspace(-708.0, 709.0, 1_000_001),
                        np.random.default_rng(0).uniform(-1.0, 1.0, 200_000),
                        [0.0, -0.0, 1e-300, -1e-300, 0.5 * np.log(2.0), -0.5 * np.log(2.0)]])
    assert _ulps(fm.exp_array(x), np.exp(x)) <= 2.0
    assert fm.exp_array(np.array([0.0]))[0] == 1.0


def test_exp_clamps_instead_of_overflowing():
    e = fm.exp_array(np.array([-1e308, -800.0, 800.0, 1e308, -np.inf, np.inf]))
    assert np.all(np.isfinite(e)) and np.all(e > 0.0)
    assert e[0] == e[1] == fm.exp_array(np.array([fm.EXP_LO]))[0]
    assert e[2] == e[3] == fm.exp_array(np.array([fm.EXP_HI]))[0]


def test_logistic_is_accurate_bounded_and_monotonic():
    for lo, hi in [(-750.0, 750.0), (-40.0, 40.0), (20.0, 40.0), (-5.0, 5.0), (-1e-3, 1e-3)]:
        s = fm.logistic_array(np.linspace(lo, hi, 2_000_001))
        assert np.all(np.diff(s) >= 0.0), (lo, hi)
        assert np.all((s >= 0.0) & (s <= 1.0))
    x = np.random.default_rng(1).uniform(-40.0, 40.0, 500_000)
    assert _ulps(fm.logistic_array(x), expit(x)) <= 4.0
    edge = fm.logistic_array(np.array([0.0, -np.inf, np.inf, -1e308, 1e308, 40.0]))
    assert edge[0] == 0.5 and edge[2] == edge[4] == edge[5] == 1.0
    assert 0.0 < edge[1] == edge[3] < 1e-300  # clamped at -700: tiny but normal


def test_scalar_calls_give_the_bits_of_the_vectorised_loops():
    x = np.random.default_rng(2).normal(0.0, 8.0, 64)
    u = np.random.default_rng(3).random(64)
    vec_s, vec_l = fm.logistic_array(x), fm.log_array(u)
    vec_c, vec_n = fm.sincos_2pi_array(u)
    for i in range(64):  # each a separate scalar call of the compiled function
        assert fm.logistic(x[i]) == vec_s[i]
        assert fm.log(u[i]) == vec_l[i]
        assert fm.sincos_2pi(u[i]) == (vec_c[i], vec_n[i])


def test_log_is_within_one_ulp_of_libm_on_the_unit_interval():
    rng = np.random.default_rng(4)
    u = np.concatenate([rng.random(1_000_000), 2.0 ** -np.arange(1.0, 1023.0),
                        1.0 - 2.0 ** -np.arange(1.0, 53.0), [np.sqrt(0.5), 2.0 ** -52],
                        rng.uniform(1.0, 1e300, 1000)])
    assert _ulps(fm.log_array(u), np.log(u)) <= 1.0
    assert fm.log_array(np.array([1.0]))[0] == 0.0


def test_sincos_2pi_is_accurate_and_exact_at_the_quadrants():
    u = np.concatenate([np.random.default_rng(5).random(1_000_000),
                        np.arange(0, 4096) / 4096.0, [1.0 - 2.0 ** -52, 2.0 ** -52]])
    c, s = fm.sincos_2pi_array(u)
    theta = 2 * PI_LD * u.astype(np.longdouble)  # extended-precision reference
    assert np.max(np.abs(c - np.cos(theta).astype(np.float64))) <= 2.3e-16
    assert np.max(np.abs(s - np.sin(theta).astype(np.float64))) <= 2.3e-16
    assert np.max(np.abs(c * c + s * s - 1.0)) <= 5e-16
    c4, s4 = fm.sincos_2pi_array(np.array([0.0, 0.25, 0.5, 0.75]))
    assert c4.tolist() == [1.0, 0.0, -1.0, 0.0] and s4.tolist() == [0.0, 1.0, 0.0, -1.0]


@numba.njit
def _casts(x):
    bits = np.empty(x.size, np.uint64)
    back, root = np.empty_like(x), np.empty_like(x)
    for i in range(x.size):
        bits[i] = fm.f2u(x[i])
        back[i] = fm.u2f(bits[i])
        root[i] = fm.sqrt(abs(x[i]))
    return bits, back, root


def test_bit_casts_round_trip_and_sqrt_is_ieee():
    x = np.array([0.0, -0.0, 1.0, -2.5, 1e-310, np.inf, 2.0, 1e300])
    bits, back, root = _casts(x)
    assert bits.tolist() == x.view(np.uint64).tolist()
    assert back.view(np.uint64).tolist() == x.view(np.uint64).tolist()
    assert root.tolist() == np.sqrt(np.abs(x)).tolist()
