"""Point-to-box distances compiled (numba): desim.geometry's box distances without numpy temporaries.

Grading, the fusion self gate and the simulated BSMs measure a few dozen points against a few dozen boxes
many times a second; the broadcast numpy form made eight (p, b) temporaries per call. These loops do the
same float64 operations per pair in the same order (the headings' cosines and sines come from numpy, as
before; hypot is the C library's, as numpy's), so the distances are identical.
"""

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _positive(x):
    """np.maximum(x, 0.0): NaN stays NaN."""
    return 0.0 if x < 0.0 else x


@numba.njit(cache=True, inline="always")
def point_to_box(px, py, cx, cy, c, s, half_length, half_width):
    """Distance of point (px, py) to the box centred at (cx, cy) (cos and sin of its heading, half length
    and half width), 0 inside."""
    dx, dy = px - cx, py - cy
    along = np.abs(dx * c + dy * s) - half_length
    across = np.abs(-dx * s + dy * c) - half_width
    return np.hypot(_positive(along), _positive(across))


@numba.njit(cache=True)
def all_pairs(points, centres, c, s, half_length, half_width):
    """(p, b) distance of each point (p, 2) to each box (b: centre (b, 2), cos and sin of its heading,
    half length and half width), 0 inside."""
    out = np.empty((len(points), len(centres)))
    for i in range(len(points)):
        for j in range(len(centres)):
            out[i, j] = point_to_box(
                points[i, 0],
                points[i, 1],
                centres[j, 0],
                centres[j, 1],
                c[j],
                s[j],
                half_length[j],
                half_width[j],
            )
    return out


@numba.njit(cache=True)
def pairwise(points, centres, c, s, half_length, half_width):
    """(n,) distance of point i (n, 2) to box i (arrays as all_pairs', one box per point)."""
    out = np.empty(len(points))
    for i in range(len(points)):
        out[i] = point_to_box(
            points[i, 0],
            points[i, 1],
            centres[i, 0],
            centres[i, 1],
            c[i],
            s[i],
            half_length[i],
            half_width[i],
        )
    return out


@numba.njit(cache=True)
def largest_sigma(cov):
    """desim.geometry.largest_sigma_m of (n, 2, 2) covariances: sqrt(h + sqrt(max(h^2 - det, 0))), h half
    the trace, in numpy's operations (np.maximum(d, 0.0): a NaN stays, -0.0 becomes +0.0)."""
    out = np.empty(len(cov))
    for i in range(len(cov)):
        half_trace = (cov[i, 0, 0] + cov[i, 1, 1]) / 2
        det = cov[i, 0, 0] * cov[i, 1, 1] - cov[i, 0, 1] * cov[i, 1, 0]
        d = half_trace * half_trace - det
        if not (d > 0.0 or d != d):
            d = 0.0
        out[i] = np.sqrt(half_trace + np.sqrt(d))
    return out
