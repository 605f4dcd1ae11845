"""Typed records that fusion hands to the parts that use its results."""

from typing import NamedTuple

import numpy as np


class Correction(NamedTuple):
    """What an AV took from the fused map at one evaluation (its detected FNs: fused-only objects and the
    diverged estimates it accepted), with the mean velocity their senders reported."""

    t_s: float
    xy_m: np.ndarray  # (n, 2)
    vel_mps: np.ndarray  # (n, 2)
