"""Arithmetic for compiled code that repeats numpy's: a * b + c rounded once (LLVM's fma), the 2x2 inverse,
np.minimum / np.maximum of two floats.

numpy's stacked 2x2 matmul runs OpenBLAS's dgemm, whose kernel accumulates with fused multiply-adds on
this machine class: c_ij = fma(a_i1, b_1j, a_i0 b_0j) (checked bit for bit against exact arithmetic, see
desim.perception.ekf_core and desim.messages.superframe_core). Compiled code that must give numpy's
values uses `fma` there.
"""

import numba
from numba.core import types
from numba.extending import intrinsic


@intrinsic
def fma(typingctx, a, b, c):
    """a * b + c, one rounding (float64)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


@numba.njit(cache=True, inline="always", error_model="numpy")
def inv2(s00, s01, s10, s11):
    """The inverse of [[s00, s01], [s10, s11]] by the adjugate, rounded as desim.geometry.inv2 rounds it."""
    det = s00 * s11 - s01 * s10
    return s11 / det, (s01 * -1.0) / det, (s10 * -1.0) / det, s00 / det


@numba.njit(cache=True, inline="always")
def minimum(a, b):
    """np.minimum(a, b) of two floats: NaN if either is, b when they are equal."""
    return a if (a < b or a != a) else b


@numba.njit(cache=True, inline="always")
def maximum(a, b):
    """np.maximum(a, b) of two floats: NaN if either is, b when they are equal."""
    return a if (a > b or a != a) else b
