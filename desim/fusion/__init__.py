"""Fusion: received superframes into the local frame, associated (kNN), fused (precision-weighted
Gaussians), compared with the local map (MDT, KS, KL) and decided (thesis §3.2 cases a/b/c, §7)."""

from desim.fusion.association import Association, associate, common_region
from desim.fusion.decisions import Combination, Decision, Decisions, Readings, combinatorial_compare, decide
from desim.fusion.gaussian import fuse_1d, fuse_2d
from desim.fusion.mdt import compare, kl_divergence, ks_test, max_deviation_test
from desim.fusion.transform import predict_to, to_local, to_range, vectors_to_local

__all__ = [
    "Association",
    "Combination",
    "Decision",
    "Decisions",
    "Readings",
    "associate",
    "combinatorial_compare",
    "common_region",
    "compare",
    "decide",
    "fuse_1d",
    "fuse_2d",
    "kl_divergence",
    "ks_test",
    "max_deviation_test",
    "predict_to",
    "to_local",
    "to_range",
    "vectors_to_local",
]
