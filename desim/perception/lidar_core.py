"""The LIDAR's beams traced compiled (numba): desim.perception.lidar's slab test per (sensor, box, beam).

The array form made some fifteen temporaries per triple (~10,700 triples a frame on the dense road) in
chunks; this loop does the same float64 operations per triple in the same order (the beam's direction
as beam 0's rotated by beam k's, no fused multiply-adds; numpy's minimum and maximum, NaN propagating;
IEEE division by zero) and keeps the nearest hit per beam as the array form's occlusion pass does (of
equal ranges the later triple's box), so the results are identical.
"""

import numba

from desim import fused
from desim.fused import maximum, minimum
from desim.numba_cache import depends_on

depends_on(__file__, fused.__file__)


@numba.njit(cache=True, error_model="numpy")
def trace(sensor, box, first, count, x_lo_m, x_hi_m, y_lo_m, y_hi_m, cos0, sin0, cos_k, sin_k, beams,
          max_range_m, ranges_m, hit_index):  # fmt: skip
    """For each candidate pair p (sensor[p], box[p]) the count[p] beams from first[p] (mod beams): the
    distance along the beam to the box (slab method in the box frame, faces x_lo_m... from the sensor;
    beam 0's direction cos0, sin0 there, beam k's rotation cos_k, sin_k), kept where within max_range_m
    and nearest so far in ranges_m (n * beams,), the box in hit_index."""
    for p in range(len(count)):
        base = sensor[p] * beams
        c0, s0 = cos0[p], sin0[p]
        for j in range(count[p]):
            beam = (first[p] + j) % beams
            dx = c0 * cos_k[beam] - s0 * sin_k[beam]
            dy = s0 * cos_k[beam] + c0 * sin_k[beam]
            tx1, tx2 = x_lo_m[p] / dx, x_hi_m[p] / dx
            ty1, ty2 = y_lo_m[p] / dy, y_hi_m[p] / dy
            t_near = maximum(minimum(tx1, tx2), minimum(ty1, ty2))
            t_far = minimum(maximum(tx1, tx2), maximum(ty1, ty2))
            if not (t_near <= t_far and t_far >= 0):
                continue
            t_m = t_near if t_near >= 0 else t_far
            cell = base + beam
            if t_m <= max_range_m and t_m <= ranges_m[cell]:
                ranges_m[cell] = t_m
                hit_index[cell] = box[p]
