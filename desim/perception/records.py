"""Typed records perception hands to other parts of the run."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class LidarFrame:
    """One LIDAR frame of every sensing AV: noisy ranges and, per beam, the World row it hit (-1: none)."""

    sensors: list[str]
    """Vehicle id of each sensing AV (row i of the arrays)."""
    ranges_m: np.ndarray
    """(k, beams) ranges after noise; not finite where the beam returned nothing."""
    hit_rows: np.ndarray
    """(k, beams) World row of the box each beam hit (-1: none)."""
    row_ids: list[str]
    """Vehicle id of each World row at the frame."""
