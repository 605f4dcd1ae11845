"""Fixed-layout UPER bit packing compiled (numba): rows of constrained integers, most significant bit
first, as X.691 lays out a message whose every element has a fixed width (desim.messages.bsm_uper,
superframe_uper)."""

import numba
import numpy as np


@numba.njit(cache=True)
def pack(values, widths, lead_bits, n_octets):
    """(n, n_octets) octets: per row of `values` (n, f) int64, lead_bits 0 bits, then each value (its
    element's `value - lo`, 0 <= value < 2**width, width <= 32) in its width, most significant bit first,
    then 0 bits to the end. The bits go through an accumulator a whole value at a time, out an octet at
    a time."""
    n, n_fields = values.shape
    out = np.zeros((n, n_octets), np.uint8)
    for i in range(n):
        at, acc, held = 0, 0, lead_bits  # held: bits in acc not yet out
        while held >= 8:
            held -= 8
            at += 1
        for f in range(n_fields):
            acc = (acc << widths[f]) | values[i, f]
            held += widths[f]
            while held >= 8:
                held -= 8
                out[i, at] = (acc >> held) & 0xFF
                at += 1
            acc &= (1 << held) - 1
        if held:
            out[i, at] = (acc << (8 - held)) & 0xFF
    return out
