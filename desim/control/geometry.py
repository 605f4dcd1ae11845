"""Perceived objects in each AV's own frame, all AVs at once: lane corridors, nearest objects, conflicts."""

from typing import NamedTuple

import numpy as np


class VehicleFrame(NamedTuple):
    """Objects seen from the AV that perceives each, (n,) each."""

    dx_m: np.ndarray
    """Ahead of the AV's centre along its heading (negative: behind)."""
    dy_m: np.ndarray
    """To its left (negative: to its right)."""
    v_along_mps: np.ndarray
    """The object's speed along the AV's heading."""


def to_vehicle_frame(owner, xy_m, vel_mps, own_xy_m, own_heading_rad) -> VehicleFrame:
    """Objects at xy_m (n, 2) moving at vel_mps (n, 2), world frame, each perceived by the AV of index
    owner (n,) at own_xy_m (k, 2) heading own_heading_rad (k,) -> each in its AV's frame."""
    d = xy_m - own_xy_m[owner]
    heading = own_heading_rad[owner]
    c, s = np.cos(heading), np.sin(heading)
    dx = d[:, 0] * c + d[:, 1] * s
    dy = -d[:, 0] * s + d[:, 1] * c
    return VehicleFrame(dx, dy, vel_mps[:, 0] * c + vel_mps[:, 1] * s)


def nearest_per_owner(owner, key, mask, n_owners) -> np.ndarray:
    """Index of the object with the smallest key per owner among `mask`, -1 where an owner has none.

    A mask of shape (m, n) gives (m, n_owners): one answer per mask row, from one sort.
    """
    masks = mask if mask.ndim == 2 else mask[None]
    out = np.empty(len(masks) * n_owners, dtype=int)
    out.fill(-1)
    layer, idx = masks.nonzero()
    if idx.size:
        group = layer * n_owners + owner[idx]
        order = np.lexsort((key[idx], group))
        group, idx = group[order], idx[order]
        first = np.empty(len(group), dtype=bool)  # each group's first in the order
        first[0] = True
        np.not_equal(group[1:], group[:-1], out=first[1:])
        out[group[first]] = idx[first]
    return out.reshape(mask.shape[:-1] + (n_owners,))


def approaching_conflict(
    xy_m, vel_mps, centre_xy_m, conflict_radius_m, *, search_radius_m, window_s, min_speed_mps
) -> np.ndarray:
    """Objects that are in the conflict area or will reach it within window_s (element-wise).

    The conflict area is a disc of conflict_radius_m around the junction centre; an object within
    search_radius_m counts if it is inside it, or closes in faster than min_speed_mps and its time to
    reach the disc, (r - conflict radius) / closing speed, is at most window_s.
    """
    d = xy_m - centre_xy_m
    r = np.hypot(d[:, 0], d[:, 1])
    closing = -(vel_mps[:, 0] * d[:, 0] + vel_mps[:, 1] * d[:, 1]) / np.maximum(r, 1e-9)
    inside = r <= conflict_radius_m
    with np.errstate(divide="ignore", invalid="ignore"):
        soon = (closing > min_speed_mps) & ((r - conflict_radius_m) / closing <= window_s)
    return (r <= search_radius_m) & (inside | soon)
