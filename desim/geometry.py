"""Plane geometry shared by perception, radio, fusion and truth: angles, oriented boxes, covariances and
motion between SUMO steps. A leaf module: it imports nothing of desim but its compiled loops (geometry_core).

Conventions: network metres (x east, y north); headings counter-clockwise from +x (east) in radians.
"""

import numpy as np

from desim import geometry_core


def wrap_rad(angle_rad: np.ndarray) -> np.ndarray:
    """Angle wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle_rad, 2.0 * np.pi)


def heading_from_sumo_angle(angle_deg: np.ndarray) -> np.ndarray:
    """SUMO angle (deg, clockwise from north) -> heading (rad, counter-clockwise from east) in (-pi, pi]."""
    return np.radians(180.0 - np.mod(90.0 + np.asarray(angle_deg, dtype=float), 360.0))


def box_distance_m(points_xy, centers_xy, headings_rad, lengths_m, widths_m) -> np.ndarray:
    """(p, b) distance from each point (p, 2) to each of b oriented rectangles (0 inside)."""
    return framed_distance_m(points_xy, box_frames(centers_xy, headings_rad, lengths_m, widths_m))


def box_frames(centers_xy, headings_rad, lengths_m, widths_m) -> tuple:
    """b oriented rectangles as the distances measure them: centres (b, 2), the cosine and sine of each
    heading, half lengths and half widths (made once for boxes measured against several point sets)."""
    centres = np.asarray(centers_xy, float).reshape(-1, 2)
    h = np.asarray(headings_rad, float).reshape(-1)
    half_length, half_width = (np.asarray(a, float).reshape(-1) / 2 for a in (lengths_m, widths_m))
    return centres, np.cos(h), np.sin(h), half_length, half_width


def framed_distance_m(points_xy, frames: tuple) -> np.ndarray:
    """box_distance_m to rectangles given as `box_frames`."""
    return geometry_core.all_pairs(np.asarray(points_xy, float).reshape(-1, 2), *frames)


def box_distance_pairs_m(points_xy, centers_xy, headings_rad, lengths_m, widths_m) -> np.ndarray:
    """Distance from points (..., 2) to oriented rectangles, broadcast pair by pair (0 inside)."""
    points, centres = np.asarray(points_xy, float), np.asarray(centers_xy, float)
    h = np.asarray(headings_rad, float)
    c, s = np.cos(h), np.sin(h)
    half_length, half_width = np.asarray(lengths_m, float) / 2, np.asarray(widths_m, float) / 2
    shape = points.shape[:-1]
    if not (centres.shape[:-1] == h.shape == half_length.shape == half_width.shape == shape):
        shape = np.broadcast_shapes(shape, centres.shape[:-1], h.shape, half_length.shape, half_width.shape)
        points, centres = (np.broadcast_to(a, (*shape, 2)) for a in (points, centres))
        c, s, half_length, half_width = (np.broadcast_to(a, shape) for a in (c, s, half_length, half_width))
    flat = [a.reshape(-1, 2) for a in (points, centres)] + [
        a.reshape(-1) for a in (c, s, half_length, half_width)
    ]
    return geometry_core.pairwise(*flat).reshape(shape)


_ADJUGATE, _ADJUGATE_SIGN = np.array([3, 1, 2, 0]), np.array([1.0, -1.0, -1.0, 1.0])  # of a flattened 2x2


def inv2(m: np.ndarray) -> np.ndarray:
    """Inverses of 2x2 matrices (..., 2, 2) by the adjugate (LAPACK's per-matrix call costs more); singular
    ones come out inf/nan."""
    s = m.reshape(-1, 4)  # [m00, m01, m10, m11]
    with np.errstate(divide="ignore", invalid="ignore"):
        return (s[:, _ADJUGATE] * _ADJUGATE_SIGN / (s[:, 0] * s[:, 3] - s[:, 1] * s[:, 2])[:, None]).reshape(
            m.shape
        )


def largest_sigma_m(cov_m2) -> np.ndarray:
    """Square root of the largest eigenvalue of each 2x2 covariance (n, 2, 2) -> (n,)."""
    return geometry_core.largest_sigma(np.ascontiguousarray(cov_m2, float).reshape(-1, 2, 2))


def as_xy(z: np.ndarray) -> np.ndarray:
    """(k, 2) x, y view of complex positions x + iy."""
    return np.ascontiguousarray(z).view(np.float64).reshape(-1, 2)


class Motion:
    """Positions z(t) = z0 + v tau + a tau^2 / 2 along the heading (complex x + iy), tau = min(t - t0,
    stop time): constant acceleration from the last SUMO step, and a braking vehicle stops rather than
    reversing (DESIGN step 4: positions between SUMO steps are extrapolated from the last step)."""

    __slots__ = ("t0_s", "z0_m", "v", "half_a", "stop_s", "first_stop_s")

    def __init__(self, t0_s: float, z0_m: np.ndarray, speed_mps, accel_mps2, heading_rad):
        direction = np.cos(heading_rad) + 1j * np.sin(heading_rad)
        self.t0_s, self.z0_m = t0_s, z0_m
        self.v = direction * speed_mps
        self.half_a = direction * (0.5 * accel_mps2) if np.any(accel_mps2) else None
        braking = accel_mps2 < 0.0
        self.stop_s = np.full(len(speed_mps), np.inf)
        self.stop_s[braking] = np.maximum(speed_mps[braking], 0.0) / -accel_mps2[braking]
        self.first_stop_s = float(self.stop_s.min(initial=np.inf))

    def at(self, t_s: float) -> np.ndarray:
        """(k,) complex positions x + iy at t_s (not before t0)."""
        return self._at(t_s, slice(None))

    def at_rows(self, t_s: float, rows) -> np.ndarray:
        """Positions at t_s of some of the k (an index array or an int): the same values as at(t_s)[rows]
        for the work of those rows only."""
        return self._at(t_s, rows)

    def at_each(self, t_s: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Position of row rows[i] at t_s[i], for every i: the values at_rows(t_s[i], rows[i]) gives."""
        dt_s = np.maximum(np.asarray(t_s, dtype=float) - self.t0_s, 0.0)
        v, z0 = self.v[rows], self.z0_m[rows]
        if self.half_a is None:
            return v * dt_s + z0
        tau_s = np.minimum(dt_s, self.stop_s[rows])
        return (self.half_a[rows] * tau_s + v) * tau_s + z0

    def _at(self, t_s: float, rows) -> np.ndarray:
        dt_s = max(t_s - self.t0_s, 0.0)
        v, z0 = self.v[rows], self.z0_m[rows]
        if self.half_a is None:  # constant speeds
            return v * dt_s + z0
        if dt_s <= self.first_stop_s:  # nobody has stopped yet: one scalar time for all
            return (self.half_a[rows] * dt_s + v) * dt_s + z0
        tau_s = np.minimum(dt_s, self.stop_s[rows])
        return (self.half_a[rows] * tau_s + v) * tau_s + z0
