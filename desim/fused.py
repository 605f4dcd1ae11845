"""a * b + c rounded once (LLVM's fma), for compiled code that repeats numpy's 2x2 matrix products.

numpy's stacked 2x2 matmul runs OpenBLAS's dgemm, whose kernel accumulates with fused multiply-adds on
this machine class: c_ij = fma(a_i1, b_1j, a_i0 b_0j) (checked bit for bit against exact arithmetic, see
desim.perception.ekf_core and desim.messages.superframe_core). Compiled code that must give numpy's
values uses `fma` there.
"""

from numba.core import types
from numba.extending import intrinsic


@intrinsic
def fma(typingctx, a, b, c):
    """a * b + c, one rounding (float64)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen
