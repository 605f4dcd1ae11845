"""The Maximum Deviation Test's scores compiled (numba): one pass over the pairs and their percentiles
instead of (n, 100) arrays (75-100 us of numpy calls per AV evaluation on the dense road); the same
float64 operations as desim.fusion.mdt's array form, element by element."""

import numba
import numpy as np

BAD_PAIRS = "means must be finite and sigmas finite and > 0"
"""The error every comparison of desim.fusion.mdt gives for such inputs."""


@numba.njit(cache=True)
def scores(m1, s1, m2, s2, z, tolerance, tolerance_sigmas):
    """Per pair (n,): how many percentiles (standard normal quantiles z) agree, |(m1 - m2) + z (s1 - s2)|
    <= tolerance |m2 + z s2|, the allowance at least tolerance_sigmas hypot(s1, s2) if that is > 0; a
    ValueError if a mean is not finite or a sigma not finite and > 0 (checked here: numpy's checks cost
    more than the scores)."""
    n = len(m1)
    for i in range(n):
        if not (
            np.isfinite(m1[i])
            and np.isfinite(m2[i])
            and s1[i] > 0
            and s2[i] > 0
            and np.isfinite(s1[i] + s2[i])
        ):
            raise ValueError(BAD_PAIRS)
    out = np.zeros(n, np.int64)
    for i in range(n):
        shift, spread = m1[i] - m2[i], s1[i] - s2[i]
        floor = tolerance_sigmas * np.hypot(s1[i], s2[i])
        count = 0
        for k in range(len(z)):
            allowed = tolerance * abs(m2[i] + z[k] * s2[i])
            if tolerance_sigmas:
                allowed = max(allowed, floor)
            if abs(shift + z[k] * spread) <= allowed:
                count += 1
        out[i] = count
    return out
