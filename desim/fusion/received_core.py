"""Received objects compiled (numba): desim.fusion.received's prediction and self gate in one pass.

An AV's evaluation reads some thirty superframes (~400 objects on the dense road); as arrays that took
some thirty numpy calls (~260 us an evaluation). These loops do the same float64 operations per object in
the same order (desim.fusion.transform.predict_to's prediction; np.interp's interpolation as
radio_models.compiled.interp; desim.geometry's point-to-box distance), with the powers, cosines and
sines numpy computes passed in (numpy's SIMD forms differ in the last bits from the C library's), so the
results are identical.
"""

import numba
import numpy as np

from desim import geometry_core
from desim.geometry_core import point_to_box
from desim.numba_cache import depends_on
from radio_models import compiled

depends_on(__file__, compiled.__file__, geometry_core.__file__)

XY, VEL, COV, VEL_COV, POS_VEL_COV, AGE = 0, 2, 4, 8, 12, 16
"""Columns of a packed object row (17: desim.messages.Superframe.packed): position (2), velocity (2), the
three covariances (4 each, row-major) and the age."""


@compiled.leaf  # its seven arrays reference-counted at each of ~800 calls took the pass from 33 to 77 us
def _box_at(t, x, y, cos_h, sin_h, half_length, half_width, s):
    """The receiver's box at instant s from its pose table's columns (times t ascending, the last now):
    centre x, y (np.interp), cos and sin of the heading and half length and width of the first row not
    earlier (the last after it), and whether it is known (from the first row to now)."""
    last = len(t) - 1
    later = 0
    while later < last and t[later] < s:  # np.searchsorted(t, s), at most the last row (a few rows)
        later += 1
    if last == 0:  # np.interp on one point: its value everywhere
        cx, cy = x[0], y[0]
    else:
        cx = compiled.interp(s, t, x, x[0], x[last])
        cy = compiled.interp(s, t, y, y[0], y[last])
    known = s >= t[0] and s <= t[last]
    return cx, cy, cos_h[later], sin_h[later], half_length[later], half_width[later], known


@numba.njit(cache=True)
def objects(packed, t_sent_s, dt_s, dt3_s3, q_m2ps3, table, cos_h, sin_h, own_now, self_gate_m):
    """Objects (m, 17) sent at t_sent_s (m,), predicted over dt_s (m,; dt3_s3 its cubes): positions
    (m, 2), covariances (m, 2, 2) and whether each is the receiver itself (desim.fusion.received_objects):
    within self_gate_m of its box (`_box_at` in its pose `table`; cos_h, sin_h: of its headings) at
    the sent instant or the measurement (t_s - age, the sent position taken back at the sent velocity),
    or, known at neither, of its box now (own_now: x, y, cos, sin, half length, half width) at the
    predicted position."""
    m = len(packed)
    xy, cov = np.empty((m, 2)), np.empty((m, 2, 2))
    itself = np.empty(m, np.bool_)
    t, x, y = table[:, 0].copy(), table[:, 1].copy(), table[:, 2].copy()
    half_length, half_width = table[:, 4] / 2, table[:, 5] / 2
    for i in range(m):
        dt = dt_s[i]
        noise = q_m2ps3 * dt3_s3[i] / 3.0
        for a in range(2):
            xy[i, a] = packed[i, XY + a] + packed[i, VEL + a] * dt
            for b in range(2):
                c = packed[i, COV + 2 * a + b] + dt * (
                    packed[i, POS_VEL_COV + 2 * a + b] + packed[i, POS_VEL_COV + 2 * b + a]
                )
                cov[i, a, b] = (c + dt * dt * packed[i, VEL_COV + 2 * a + b]) + noise * (
                    1.0 if a == b else 0.0
                )
        age, sent_x, sent_y = packed[i, AGE], packed[i, XY], packed[i, XY + 1]
        bx, by, bc, bs, bl, bw, known = _box_at(t, x, y, cos_h, sin_h, half_length, half_width, t_sent_s[i])
        near = known and point_to_box(sent_x, sent_y, bx, by, bc, bs, bl, bw) <= self_gate_m
        known_either = known
        if not near:
            bx, by, bc, bs, bl, bw, known = _box_at(
                t, x, y, cos_h, sin_h, half_length, half_width, t_sent_s[i] - age
            )
            px, py = sent_x - packed[i, VEL] * age, sent_y - packed[i, VEL + 1] * age
            near = known and point_to_box(px, py, bx, by, bc, bs, bl, bw) <= self_gate_m
            known_either |= known
        if not near and not known_either:
            o = own_now
            near = point_to_box(xy[i, 0], xy[i, 1], o[0], o[1], o[2], o[3], o[4], o[5]) <= self_gate_m
        itself[i] = near
    return xy, cov, itself
