"""Compiled (numba) forms of the path-loss, shadowing and fading models, for the medium's per-frame pass.

A path-loss model's `compiled` is (code, params) or None: `loss_db(code, params, distance_m)` then gives
what its `loss_db` gives, bit for bit (the same float64 operations in the same order, element by
element). A shadowing model's `compiled` (code, sigma) and a fading model's (code, band bounds, shapes)
draw from a numpy Generator's own stream inside compiled code (`stream(rng)`: its bit generator's state
and functions, as numba's own Generator support uses them): `shadowing_db` and `fading_gains` give the
values and leave the stream where `sample_links_db` and `sample_gain` would (radio_models.contract checks
both). `interp` and `table_success` are the ns3_table error rate's interpolation and a frame's success
(radio_models.error_rate.Ns3TableErrorRate.compiled_tables). One compiled call instead of the dozen array
operations and rng calls of the models on a frame's 60-200 links (each ~1 us; issue 13).
"""

import ctypes

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.core.extending import intrinsic
from numba.np.random.distributions import random_exponential, random_gamma, random_normal
from numba.np.random.generator_core import next_double

leaf = numba.njit(cache=True, _nrt=False)
"""Compiles a per-element helper without reference counting: numba otherwise counts references to its
array arguments at every call (two atomic operations each; interp, the path loss and the latency bins at
every link were ~6 % of the ns-3-like road's CPU, measured with perf). `_nrt` is numba's own (private)
option. For helpers that allocate nothing and read no structref; numba refuses to compile one that
allocates, reads a structref or returns an array other than an argument."""

FREE_SPACE, LOG_DISTANCE, LOG_DISTANCE_BREAK, TWO_RAY, LOG_SLOPE, WINNER_B1 = range(6)
"""Codes of the compiled path-loss forms (their params: see each model's `compiled`)."""
MIN_DISTANCE_M = 1.0
"""Distances below 1 m are clamped to 1 m (radio_models.pathloss)."""


@leaf
def _loss_one_db(code, p, d):
    """Path loss (dB) at one horizontal distance d >= 1 m (equal antenna heights: the direct ray is d)."""
    if code == FREE_SPACE:  # p: 4 pi f / c
        return 20.0 * np.log10(d * p[0])
    if code == LOG_DISTANCE:  # p: PL(d0), 10 n, d0
        return p[0] + p[1] * np.log10(d / p[2])
    if code == LOG_DISTANCE_BREAK:  # p: PL(d0), 10 n, 10 n2, d0, breakpoint
        first = p[1] * np.log10(min(d, p[4]) / p[3])
        second = p[2] * np.log10(max(d, p[4]) / p[4])
        return p[0] + first + second
    if code == TWO_RAY:  # p: H^2, H, eps - 1, eps H^2, 2 pi / lambda, (4 pi / lambda)^2
        d2 = d * d
        d_ref = np.sqrt(d2 + p[0])
        r = np.sqrt(p[2] * d2 + p[3])
        gamma = (p[1] - r) / (p[1] + r)
        interference = (np.cos((d - d_ref) * p[4]) * 2.0 + gamma) * gamma + 1.0
        return np.log10(d2 * p[5] / interference) * 10.0
    if code == LOG_SLOPE:  # p: intercept, slope
        return p[0] + p[1] * np.log10(d)
    # WINNER_B1, p: breakpoint, near, far and floor intercepts
    log_d = np.log10(d)
    loss = 22.7 * log_d + p[1] if d <= p[0] else 40.0 * log_d + p[2]
    return max(loss, 20.0 * log_d + p[3])


@numba.njit(cache=True)
def loss_db(code, params, distance_m):
    """Path loss (dB) at each horizontal distance (1-d float64; below 1 m clamped to 1 m)."""
    out = np.empty(len(distance_m))
    for i in range(len(distance_m)):
        out[i] = _loss_one_db(code, params, max(distance_m[i], MIN_DISTANCE_M))
    return out


NO_SHADOWING, NORMAL_SHADOWING = range(2)
"""Codes of the compiled shadowing forms: none, or i.i.d. N(0, sigma) dB per link."""
NO_FADING, EXPONENTIAL_FADING, GAMMA_FADING = range(3)
"""Codes of the compiled fading forms: gain 1, Exp(1) (Rayleigh), Gamma(m, 1/m) by distance band."""
_BIT_GENERATOR = types.NumPyRandomBitGeneratorType("bit_generator")


def stream(rng: np.random.Generator) -> np.ndarray:
    """The addresses compiled code draws from `rng`'s stream with (valid while rng lives): its bit
    generator's state and next_uint64 / next_uint32 / next_double functions."""
    c = rng.bit_generator.ctypes
    address = lambda f: ctypes.cast(f, ctypes.c_void_p).value  # noqa: E731
    return np.array(
        [c.state_address, address(c.next_uint64), address(c.next_uint32), address(c.next_double)], np.uintp
    )


@intrinsic
def _bit_generator(typingctx, addresses):
    """numba's bit generator record over `stream`'s addresses (what unboxing a Generator builds)."""

    def codegen(context, builder, sig, args):
        data = context.make_array(sig.args[0])(context, builder, args[0]).data
        at = lambda i: builder.load(builder.gep(data, [context.get_constant(types.intp, i)]))  # noqa: E731
        bits = cgutils.create_struct_proxy(_BIT_GENERATOR)(context, builder)
        bits.parent = cgutils.get_null_value(bits.parent.type)
        bits.state_address = bits.state = at(0)
        bits.fnptr_next_uint64, bits.fnptr_next_uint32, bits.fnptr_next_double = at(1), at(2), at(3)
        bits.bit_generator = context.get_constant(types.uintp, 0)
        return bits._getvalue()

    return _BIT_GENERATOR(addresses), codegen


@numba.njit(cache=True)
def shadowing_db(code, sigma_db, n, addresses):
    """n links' shadowing (dB) drawn from the stream at `addresses` (Lognormal.sample_links_db's draws)."""
    out = np.zeros(n)
    if code == NORMAL_SHADOWING:
        bits = _bit_generator(addresses)
        for i in range(n):
            out[i] = random_normal(bits, 0.0, sigma_db)
    return out


@numba.njit(cache=True)
def fading_gains(code, bounds, shapes, distance_m, addresses):
    """Power gains at each distance drawn from the stream at `addresses`, as the model's sample_gain: one
    law per distance band (the number of bounds a distance is not below; NaN in the last), the bands
    drawn nearest first and each band's elements in order."""
    n = len(distance_m)
    gain = np.ones(n)
    if code == NO_FADING:
        return gain
    bits = _bit_generator(addresses)
    if code == EXPONENTIAL_FADING:
        for i in range(n):
            gain[i] = random_exponential(bits, 1.0)
        return gain
    band = np.empty(n, np.int64)
    for i in range(n):
        b = 0
        for bound in bounds:
            b += not distance_m[i] < bound
        band[i] = b
    for b in range(len(shapes)):
        m = shapes[b]
        for i in range(n):
            if band[i] == b:
                gain[i] = random_gamma(bits, m, 1.0 / m)
    return gain


@leaf
def interp(x, xp, fp, left, right):
    """np.interp(x, xp, fp, left, right) for one x (xp strictly ascending, 2 points or more), as numpy
    computes it (its arr_interp: the interval holding x, an exact grid point's own value, slope
    (fp1 - fp0) / (xp1 - xp0) times the offset plus fp0)."""
    n = len(xp)
    if x != x:
        return x
    if x < xp[0]:
        return left
    if x > xp[n - 1]:
        return right
    if x == xp[n - 1]:
        return fp[n - 1]
    # the interval xp[lo] <= x < xp[lo + 1] (the one bisection finds): guessed as if xp were evenly spaced
    # (the tables are), then moved to it
    lo = min(max(int((x - xp[0]) * ((n - 1) / (xp[n - 1] - xp[0]))), 0), n - 2)
    while lo > 0 and xp[lo] > x:
        lo -= 1
    while lo < n - 2 and xp[lo + 1] <= x:
        lo += 1
    if xp[lo] == x:
        return fp[lo]
    slope = (fp[lo + 1] - fp[lo]) / (xp[lo + 1] - xp[lo])
    value = slope * (x - xp[lo]) + fp[lo]
    if value != value:
        value = slope * (x - xp[lo + 1]) + fp[lo + 1]
        if value != value and fp[lo] == fp[lo + 1]:
            value = fp[lo]
    return value


@leaf
def table_success(sinr_db, header_bits, payload_bits, xp0, fp0, xp1, fp1, floor):
    """exp(header_bits g0(s)) x exp(payload_bits g1(s)) at one SINR s (g0: the base rate's table, g1: the
    data rate's; ErrorRateModel.frame_success of Ns3TableErrorRate)."""
    header = np.exp(header_bits * interp(sinr_db, xp0, fp0, floor, 0.0))
    return header * np.exp(payload_bits * interp(sinr_db, xp1, fp1, floor, 0.0))


@numba.njit(cache=True)
def table_frame_success(sinr_db, header_bits, payload_bits, xp0, fp0, xp1, fp1, floor):
    """`table_success` at each SINR of a 1-d array."""
    out = np.empty(len(sinr_db))
    for i in range(len(sinr_db)):
        out[i] = table_success(sinr_db[i], header_bits, payload_bits, xp0, fp0, xp1, fp1, floor)
    return out


@numba.njit(cache=True)
def uniform(addresses):
    """One uniform [0, 1) draw from the stream at `addresses` (Generator.random's)."""
    return next_double(_bit_generator(addresses))
