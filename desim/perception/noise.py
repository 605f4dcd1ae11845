"""LIDAR noise: Gaussian range and angle error, beam dropout, and whole vehicles missed by bad sensors.

Thesis 4.1 adds Gaussian noise to the ranges and "very low" noise to the angles; thesis 4.2 gives
bad sensors four times the variance of regular ones. Thesis 4.1.1 counts a missed obstacle as a
reading of infinite variance: here a bad sensor drops every beam of a missed vehicle.
"""

import numpy as np

from desim.config import PerceptionSection
from desim.perception.lidar import MAX_RANGE_M

_DEFAULT = PerceptionSection()
"""Defaults for direct callers are the scenario's (desim.config.PerceptionSection, with their sources)."""
SIGMA_M = _DEFAULT.sigma_m
BAD_VARIANCE_FACTOR = _DEFAULT.bad_variance_factor
ANGLE_SIGMA_RAD = _DEFAULT.angle_sigma_rad
BEAM_DROPOUT = _DEFAULT.beam_dropout
BAD_BEAM_DROPOUT = _DEFAULT.bad_beam_dropout
BAD_OBJECT_MISS = _DEFAULT.bad_object_miss


def sensor_sigmas(
    bad_sensor,
    sigma_m=SIGMA_M,
    bad_variance_factor=BAD_VARIANCE_FACTOR,
    angle_sigma_rad=ANGLE_SIGMA_RAD,
):
    """(range sigma m, angle sigma rad) per sensor: bad sensors have bad_variance_factor x the variance."""
    scale = np.where(np.asarray(bad_sensor, dtype=bool), np.sqrt(bad_variance_factor), 1.0)
    return sigma_m * scale, angle_sigma_rad * scale


def apply_noise(
    ranges_m,
    bad_sensor,
    rng: np.random.Generator,
    *,
    sigma_m=SIGMA_M,
    bad_variance_factor=BAD_VARIANCE_FACTOR,
    angle_sigma_rad=ANGLE_SIGMA_RAD,
    beam_dropout=BEAM_DROPOUT,
    bad_beam_dropout=BAD_BEAM_DROPOUT,
    bad_object_miss=BAD_OBJECT_MISS,
    hit_labels=None,
    max_range_m=MAX_RANGE_M,
):
    """(noisy ranges m, beam angle offsets rad), both (n, beams), from a scan's ranges (n, beams).

    Only hits (finite ranges) get noise; a dropped beam becomes inf, its angle offset 0. Noisy
    ranges are clipped at 0, and those beyond max_range_m dropped. Object misses need hit_labels,
    the (n, beams) box index from `scan(..., return_index=True)` (-1: no hit). All randomness comes
    from rng, so a seed fixes the result.
    """
    ranges_m = np.asarray(ranges_m, dtype=float)
    bad = np.asarray(bad_sensor, dtype=bool).reshape(-1)
    n, beams = ranges_m.shape
    range_sigma_m, beam_sigma_rad = sensor_sigmas(bad, sigma_m, bad_variance_factor, angle_sigma_rad)
    object_misses = bad_object_miss > 0 and bad.any()
    if object_misses and hit_labels is None:
        raise ValueError("bad_object_miss needs hit_labels (scan(..., return_index=True)); or pass 0")
    cell = np.isfinite(ranges_m).ravel().nonzero()[0]  # draws for hits only: most beams hit nothing
    sensor, k = cell // beams, len(cell)
    r_m = np.maximum(ranges_m.ravel()[cell] + rng.standard_normal(k) * range_sigma_m[sensor], 0.0)
    offset_rad = rng.standard_normal(k) * beam_sigma_rad[sensor]
    lost = rng.random(k) < np.where(bad, bad_beam_dropout, beam_dropout)[sensor]
    if object_misses:
        labels = np.asarray(hit_labels).ravel()[cell]
        missed = (rng.random((n, max(int(labels.max(initial=-1)) + 1, 1))) < bad_object_miss) & bad[:, None]
        lost |= (labels >= 0) & missed[sensor, np.maximum(labels, 0)]
    keep = ~lost & (r_m <= max_range_m)
    noisy_m, offsets_rad = np.full(n * beams, np.inf), np.zeros(n * beams)
    cell = cell[keep]
    noisy_m[cell], offsets_rad[cell] = r_m[keep], offset_rad[keep]
    return noisy_m.reshape(n, beams), offsets_rad.reshape(n, beams)
