"""The track-consistency grading's candidate pairs: every pair at once for small sizes, k-d trees beyond,
the same pairs (desim.truth.consistency.near_pairs)."""

import numpy as np
import pytest

from desim.truth import consistency


@pytest.mark.parametrize("n, m", [(30, 18), (400, 200)])
def test_near_pairs_by_all_pairs_and_by_trees_agree(n, m, monkeypatch):
    g = np.random.default_rng(n)
    xy, centres = g.uniform(0, 300, (n, 2)), g.uniform(0, 300, (m, 2))
    monkeypatch.setattr(consistency, "BRUTE_FORCE_PAIRS", 10**9)
    brute = set(zip(*consistency.near_pairs(xy, centres, 25.0), strict=True))
    monkeypatch.setattr(consistency, "BRUTE_FORCE_PAIRS", -1)
    trees = set(zip(*consistency.near_pairs(xy, centres, 25.0), strict=True))
    assert brute == trees and len(trees) > 10
