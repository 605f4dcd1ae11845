"""Typed records that fusion hands to the parts that use its results."""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from desim.fusion.association import Association
from desim.fusion.decisions import Decision, Decisions
from desim.perception.tracking import Gaussians


class Correction(NamedTuple):
    """What an AV took from the fused map at one evaluation (its detected FNs: fused-only objects and the
    diverged estimates it accepted), with the mean velocity their senders reported."""

    t_s: float
    xy_m: np.ndarray  # (n, 2)
    vel_mps: np.ndarray  # (n, 2)


class Contributor(NamedTuple):
    """A superframe that took part in an evaluation: its sender, its time and the sender's position then
    (a named tuple: an AV's evaluation makes one per superframe it holds)."""

    sender_id: str
    t_s: float
    ref_xy_m: tuple[float, float]


@dataclass(frozen=True, slots=True)
class Evaluation:
    """What one AV's fusion decided at one instant (thesis 3.2): the input of grading (desim.truth)."""

    t_s: float
    av: str
    row: int
    """The AV's World row at t_s."""
    own_xy_m: np.ndarray
    """(2,) the AV's position."""
    local: Gaussians
    """Its confirmed local tracks."""
    association: Association
    decisions: Decisions
    final_xy_m: np.ndarray
    """(g, 2) the AV's map after the decisions (local estimates, or the fused ones it accepted)."""
    final_cov_m2: np.ndarray
    """(g, 2, 2)."""
    fused_xy_m: np.ndarray
    """(g, 2) the received points fused per object (nan where none was received)."""
    contributors: tuple[Contributor, ...]
    """The fresh superframes it received (within fusion.window_s), whether or not they took part."""
    interaction_size: int
    """AVs whose points took part."""

    @property
    def accepted(self) -> np.ndarray:
        """Indices of the objects taken from the fused map (case a, and case c when the fused one won)."""
        code = self.decisions.code
        return np.flatnonzero(
            (code == Decision.FUSED_ONLY.value) | (code == Decision.DIVERGED_ACCEPT_FUSED.value)
        )
