"""Branch-free exp, log and sincos(2 pi u) for the compiled node kernels (SIMD-friendly).

libm's ``exp``, ``log``, ``cos`` and ``sin`` are scalar calls with branches, so LLVM cannot
vectorise a loop over the node vector that uses them. The functions here are straight-line
arithmetic (range reduction by bit manipulation, a fixed polynomial, clamping instead of
branches), without ``fastmath``: a scalar call and a vectorised loop evaluate the same IEEE
operations in the same order and give the same bits.

- :func:`exp`: Cody-Waite reduction x = n ln2 + r, |r| <= ln2/2, and the Cephes Pade form
  exp(r) = 1 + 2 r P(r^2) / (Q(r^2) - r P(r^2)), scaled by 2^n built in the exponent bits;
  arguments are clamped to [-708, 709] (finite, normal results). Within 2 ulp of libm (tested).
- :func:`logistic`: the logistic sigma(x) = 1 / (1 + exp(-x)) of eq. (1), x clamped to
  [-700, 700] (0 < sigma <= 1, never subnormal), with the reduction and Pade form of
  :func:`exp` merged into one division, since divisions bound the vectorised loop.
- :func:`log`: fdlibm's reduction to m in [sqrt(2)/2, sqrt(2)) and its minimax polynomial
  in s = (m - 1) / (m + 1); positive normal arguments only (the Box-Muller uniforms).
- :func:`sincos_2pi`: cos and sin of 2 pi u for u in [0, 1): the quadrant q = round(4u) and
  r = u - q/4 are exact, theta = 2 pi r in [-pi/4, pi/4] goes through fdlibm's kernel
  polynomials, and the quadrant swaps and signs are applied with integer bit operations.

Bit casts f64 <-> u64 are LLVM bitcasts (:func:`f2u`, :func:`u2f`); :func:`sqrt` is LLVM's
(correctly rounded, vectorisable) ``llvm.sqrt``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import intrinsic


@intrinsic
def f2u(typingctx, x):
    """The bits of a float64 as uint64 (an LLVM bitcast)."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.uint64))

    return types.uint64(types.float64), codegen


@intrinsic
def u2f(typingctx, x):
    """The float64 whose bits are the uint64 ``x`` (an LLVM bitcast)."""
    if x != types.uint64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))

    return types.float64(types.uint64), codegen


@intrinsic
def sqrt(typingctx, x):
    """Correctly rounded IEEE sqrt as the ``llvm.sqrt`` intrinsic (numba calls libm's
    ``sqrt``, which LLVM does not vectorise)."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.sqrt", [args[0].type])
        return builder.call(fn, [args[0]])

    return types.float64(types.float64), codegen


# rounding to an integer by the 1.5 * 2**52 shifter: (x + SHIFT) - SHIFT = round(x),
# and the low bits of x + SHIFT hold round(x) (two's complement) for |x| < 2**51
SHIFT = 6755399441055744.0
_U52 = np.uint64(52)
_U63 = np.uint64(63)
_U1 = np.uint64(1)
_U3 = np.uint64(3)
_BIAS = np.uint64(1023)
_ONE_BITS = np.uint64(0x3FF0000000000000)
_MANT = np.uint64(0x000FFFFFFFFFFFFF)
_EXP_MAGIC_BITS = np.uint64(0x4330000000000000)  # 2**52: its mantissa bits hold an integer
_TWO52 = 4503599627370496.0

# exp (Cephes): ln 2 = C1 + C2 with C1 exact in few bits, so n * C1 is exact for |n| < 2**11
LOG2E = 1.4426950408889634
_C1 = 6.93145751953125e-1
_C2 = 1.42860682030941723212e-6
_P0, _P1, _P2 = 1.26177193074810590878e-4, 3.02994407707441961300e-2, 9.99999999999999999910e-1
_Q0, _Q1, _Q2, _Q3 = (3.00198505138664455042e-6, 2.52448340349684104192e-3,
                      2.27265548208155028766e-1, 2.00000000000000000009e0)
EXP_LO, EXP_HI = -708.0, 709.0
LOGISTIC_MAX = 700.0

# log (fdlibm e_log.c)
_LN2_HI, _LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10
_LG1, _LG2, _LG3, _LG4 = (6.666666666666735130e-01, 3.999999999940941908e-01,
                          2.857142874366239149e-01, 2.222219843214978396e-01)
_LG5, _LG6, _LG7 = 1.818357216161805012e-01, 1.531383769920937332e-01, 1.479819860511658591e-01
_SQRT2 = 1.4142135623730951

# sin / cos kernels on [-pi/4, pi/4] (fdlibm k_sin.c, k_cos.c)
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_K1, _K2, _K3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_K4, _K5, _K6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
TWO_PI = 6.283185307179586


@njit(cache=True, inline="always")
def exp(x: float) -> float:
    """exp(x) for x clamped to [-708, 709], branch-free (see module docstring)."""
    x = min(max(x, EXP_LO), EXP_HI)
    t = x * LOG2E + SHIFT
    n = t - SHIFT  # round(x / ln 2)
    r = x - n * _C1
    r = r - n * _C2
    rr = r * r
    p = r * ((_P0 * rr + _P1) * rr + _P2)
    q = ((_Q0 * rr + _Q1) * rr + _Q2) * rr + _Q3
    e = 1.0 + 2.0 * (p / (q - p))
    scale = u2f((f2u(t) + _BIAS) << _U52)  # 2**n: n + 1023 in the exponent field
    return e * scale


@njit(cache=True, inline="always")
def logistic(x: float) -> float:
    """The logistic sigmoid 1 / (1 + exp(-x)) of eq. (1), x clamped to [-700, 700], with a
    single division: exp(-x) = m / d with m = 2^n (Q + P), d = Q - P (the Pade form of
    :func:`exp`) and i = 1 / (d + m), sigma = d i for x <= 0 and 1 - m i for x > 0 (the
    form that keeps sigma monotonic near 1: tested on dense grids)."""
    x = min(max(x, -LOGISTIC_MAX), LOGISTIC_MAX)
    y = -x
    t = y * LOG2E + SHIFT
    n = t - SHIFT
    r = y - n * _C1
    r = r - n * _C2
    rr = r * r
    p = r * ((_P0 * rr + _P1) * rr + _P2)
    q = ((_Q0 * rr + _Q1) * rr + _Q2) * rr + _Q3
    d = q - p
    m = u2f((f2u(t) + _BIAS) << _U52) * (q + p)
    i = 1.0 / (d + m)
    return 1.0 - m * i if x > 0.0 else d * i  # a select once compiled


@njit(cache=True, inline="always")
def log(x: float) -> float:
    """Natural log of a positive normal float64, branch-free (fdlibm's polynomial)."""
    b = f2u(x)
    k = u2f((b >> _U52) | _EXP_MAGIC_BITS) - (_TWO52 + 1023.0)  # unbiased exponent (exact)
    m = u2f((b & _MANT) | _ONE_BITS)  # mantissa in [1, 2)
    big = 1.0 if m > _SQRT2 else 0.0  # a select, not a branch, once compiled
    m = m * (1.0 - 0.5 * big)  # to [sqrt(2)/2, sqrt(2)): exact halving or * 1
    k = k + big
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    R = t2 + t1
    hfsq = 0.5 * f * f
    return k * _LN2_HI - ((hfsq - (s * (hfsq + R) + k * _LN2_LO)) - f)


@njit(cache=True, inline="always")
def _pick(a: float, b: float, mask: np.uint64) -> float:
    """``b`` where ``mask`` is all ones, ``a`` where it is zero (bitwise select)."""
    return u2f((f2u(a) & ~mask) | (f2u(b) & mask))


@njit(cache=True, inline="always")
def sincos_2pi(u: float) -> tuple[float, float]:
    """(cos(2 pi u), sin(2 pi u)) for u in [0, 1) with at most 53 significant bits."""
    t = 4.0 * u + SHIFT
    q = f2u(t) & _U3  # quadrant, round(4u) mod 4
    r = u - (t - SHIFT) * 0.25  # exact: |r| <= 1/8
    x = r * TWO_PI
    z = x * x
    v = z * x
    s = x + v * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * z * (_K1 + z * (_K2 + z * (_K3 + z * (_K4 + z * (
        _K5 + z * _K6))))))
    odd = np.uint64(0) - (q & _U1)  # all ones in quadrants 1 and 3: swap cos and sin
    cos_neg = ((q + _U1) >> _U1) & _U1  # quadrants 1, 2
    sin_neg = q >> _U1  # quadrants 2, 3
    co = u2f(f2u(_pick(c, s, odd)) ^ (cos_neg << _U63))
    si = u2f(f2u(_pick(s, c, odd)) ^ (sin_neg << _U63))
    return co, si


@njit(cache=True, error_model="numpy")
def exp_array(x: np.ndarray) -> np.ndarray:
    """:func:`exp` over an array (tests, benchmarks)."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = exp(x[i])
    return out


@njit(cache=True, error_model="numpy")
def logistic_array(x: np.ndarray) -> np.ndarray:
    """:func:`logistic` over an array (tests, benchmarks)."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = logistic(x[i])
    return out


@njit(cache=True, error_model="numpy")
def log_array(x: np.ndarray) -> np.ndarray:
    """:func:`log` over an array (tests, benchmarks)."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = log(x[i])
    return out


@njit(cache=True, error_model="numpy")
def sincos_2pi_array(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`sincos_2pi` over an array (tests, benchmarks)."""
    c, s = np.empty_like(u), np.empty_like(u)
    for i in range(u.shape[0]):
        c[i], s[i] = sincos_2pi(u[i])
    return c, s
