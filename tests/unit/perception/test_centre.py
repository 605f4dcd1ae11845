"""The centre estimate of a LIDAR cluster (desim.perception.centre) against the ray caster: seeded Monte
Carlo on boxes of every vehicle class at random ranges, bearings and headings, scanned and segmented as
a run does, the estimate's error compared with its own covariance."""

import numpy as np
import pytest

from desim.perception import centre, lidar, segmentation

BEAMS = 720
STEP_RAD = 2 * np.pi / BEAMS
SIGMA_V_MPS = 0.5  # a tracked velocity's error


def _views(cl, row: int, vel_mps, size_m=(np.nan, np.nan)) -> centre.Views:
    s = slice(row, row + 1)
    heading, sigma = centre.heading_from_velocity(np.atleast_2d(vel_mps), np.eye(2)[None] * SIGMA_V_MPS**2)
    return centre.Views(
        cl.span_m[s], cl.range_m[s], cl.bearing_rad[s], heading, sigma, np.atleast_2d(size_m).astype(float)
    )


def _scans(rng, n: int, *, moving: bool, known_size: bool = False):
    """n scanned boxes of random classes, ranges, bearings and headings: the views of each one's largest
    cluster (one row each) and its true centre."""
    cls = np.array([(c.length_m, c.width_m) for c in centre.CLASSES])
    share = np.array([c.share for c in centre.CLASSES])
    out = []
    while len(out) < n:
        length_m, width_m = cls[rng.choice(len(cls), p=share)]
        r_m, bearing, heading = rng.uniform(5, 110), rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi)
        c = np.array([[0.0, 0.0], [r_m * np.cos(bearing), r_m * np.sin(bearing)]])
        ranges = lidar.scan(
            c[:1], np.zeros(1), c, np.array([0.0, heading]), np.array([4.5, length_m]),
            np.array([1.8, width_m]), beams=BEAMS, max_range_m=120.0, self_index=np.array([0]),
        )  # fmt: skip
        cl = segmentation.segment(ranges + rng.normal(0.0, 0.02, ranges.shape))
        if not len(cl.range_m):
            continue
        row = int(np.argmax(cl.n_points))
        speed = 15.0 if moving else 0.0
        vel = speed * np.array([np.cos(heading), np.sin(heading)]) + rng.normal(0, SIGMA_V_MPS, 2)
        out.append((_views(cl, row, vel, (length_m, width_m) if known_size else (np.nan, np.nan)), c[1]))
    return out


def _scene(rng, n: int, *, moving: bool, known_size: bool = False):
    """n scanned boxes: along-sight error, its sigma, 95 % ellipse hit, range (one row per scene)."""
    out = []
    for views, truth in _scans(rng, n, moving=moving, known_size=known_size):
        u = np.array([np.cos(views.los_rad[0]), np.sin(views.los_rad[0])])
        xy, cov = centre.centre_estimates(
            views.range_m[0] * u[None],
            np.eye(2)[None] * 1e-4,
            views.los_rad,
            centre.centre_offsets(views, STEP_RAD),
        )
        err = xy[0] - truth
        out.append(
            (err @ u, np.sqrt(u @ cov[0] @ u), err @ np.linalg.solve(cov[0], err) <= 5.991, np.hypot(*truth))
        )
    return np.array(out)


@pytest.mark.parametrize("moving", [True, False])
def test_ellipses_hold_the_true_centre_about_95_percent(moving):
    # 1,500 scenes each; 95 % +- 0.6 % binomial sd for an honest covariance. Measured 98.4 % (moving,
    # the aspect from the velocity) and 94.9 % (stopped: any aspect); error / sigma rms 1.06 and 0.95.
    err, sigma, inside, _ = _scene(np.random.default_rng(3 + moving), 1500, moving=moving).T
    assert 0.92 <= inside.mean() <= 0.99
    assert np.sqrt(np.mean((err / sigma) ** 2)) < 1.5


def test_the_bsm_size_leaves_only_the_span_error():
    err, sigma, inside, _ = _scene(np.random.default_rng(5), 800, moving=True, known_size=True).T
    assert np.sqrt(np.mean(err**2)) < 0.3  # measured 0.16 m rms; the class unknown: 0.40 m
    assert 0.90 <= inside.mean() <= 0.995


def test_near_sigmas_are_a_few_decimetres():
    # what lets the thesis's 5 %-of-range MDT tolerance hold honest readings (README)
    err, sigma, _, r_m = _scene(np.random.default_rng(7), 1000, moving=True).T
    assert np.median(sigma[r_m < 30]) < 0.3  # measured 0.17 m, as at every range
    assert np.median(sigma) < 0.3


def test_a_point_target_is_its_own_centre():
    views = centre.Views(np.array([np.nan]), np.array([10.0]), *np.zeros((3, 1)), np.full((1, 2), np.nan))
    xy, cov = centre.centre_estimates(
        np.array([[10.0, 0.0]]), np.zeros((1, 2, 2)), views.los_rad, centre.centre_offsets(views, STEP_RAD)
    )
    np.testing.assert_allclose(xy, [[10.0, 0.0]])
    np.testing.assert_allclose(cov, 0.0)


def test_an_end_face_of_a_known_car_puts_the_centre_half_a_length_behind():
    # a car 5 m x 1.8 m seen end-on 20 m ahead, driving away: the centroid is on its rear face
    views = centre.Views(*np.array([[1.8], [20.0], [0.0], [0.0], [0.02]]), np.array([[5.0, 1.8]]))
    mean, sigma, across, _ = centre.centre_offsets(views, STEP_RAD)[0]
    assert mean == pytest.approx(2.5, abs=0.05) and across == pytest.approx(0.0, abs=0.05)
    assert sigma < 0.25


def test_no_tracks_give_no_estimates():
    empty = centre.Views(*np.zeros((5, 0)), np.zeros((0, 2)))
    offsets = centre.centre_offsets(empty, STEP_RAD)
    xy, cov = centre.centre_estimates(np.zeros((0, 2)), np.zeros((0, 2, 2)), empty.los_rad, offsets)
    assert xy.shape == (0, 2) and cov.shape == (0, 2, 2)


def test_a_bsm_size_of_zero_is_unknown():
    # desim encodes an unknown size (a simulated BSM's) as J2735's 0
    spans = (*np.array([[2.3], [30.0], [0.0], [0.0], [0.02]]),)
    unknown = centre.centre_offsets(centre.Views(*spans, np.full((1, 2), np.nan)), STEP_RAD)
    zero = centre.centre_offsets(centre.Views(*spans, np.zeros((1, 2))), STEP_RAD)
    np.testing.assert_array_equal(zero, unknown)
    assert np.isfinite(zero).all()


def _direct(theta, range_m, beam_step_rad):
    """What centre._tabulated interpolates: centre._shown of every class, computed."""
    length = np.array([[c.length_m for c in centre.CLASSES]])[:, :, None]
    width = np.array([[c.width_m for c in centre.CLASSES]])[:, :, None]
    return centre._shown(length, width, theta[:, None, :], range_m, beam_step_rad)


@pytest.mark.parametrize("moving", [True, False])
def test_the_tabulated_geometry_moves_the_offsets_by_millimetres(moving, monkeypatch):
    scans = _scans(np.random.default_rng(11 + moving), 600, moving=moving)
    views = centre.Views(*(np.concatenate(field) for field in zip(*(v for v, _ in scans), strict=True)))
    tabulated = centre.centre_offsets(views, STEP_RAD)
    monkeypatch.setattr(centre, "_tabulated", _direct)
    err = np.abs(tabulated - centre.centre_offsets(views, STEP_RAD))  # along, its sigma, across, its sigma
    assert err.mean(axis=0).max() < 0.02 and err.max() < 0.05  # measured 0.3 mm mean, 2.7 cm max (moving)


def test_the_class_table_is_kept_on_disk_and_rebuilt_when_unreadable(tmp_path, monkeypatch):
    monkeypatch.setattr(centre, "TABLE_CACHE", tmp_path / "cache")
    step = STEP_RAD * 1.5  # a step no other test builds
    centre._class_table.cache_clear()
    built = centre._class_table(step)
    (kept,) = (tmp_path / "cache").glob("centre_table_*.npy")
    centre._class_table.cache_clear()
    np.testing.assert_array_equal(centre._class_table(step), built)
    kept.write_bytes(kept.read_bytes()[:1000])  # a partial file
    centre._class_table.cache_clear()
    np.testing.assert_array_equal(centre._class_table(step), built)
    centre._class_table.cache_clear()


def _numpy_arrays(views, beam_step_rad):
    """The compiled per-hypothesis arrays (desim.perception.centre_core) written as numpy array code."""
    span_m = np.where(np.isnan(views.span_m), 1.0, views.span_m)
    sigma = np.hypot(views.range_m * beam_step_rad / np.sqrt(6.0), centre.SPAN_FLOOR_M)
    length, width, prior, _ = centre._class_sizes(views)
    length, width, prior = length[:, :, None], width[:, :, None], prior[:, :, None]
    theta, aspect_weight = centre._aspects(views)
    n_r, n_a = len(centre.RANGE_NODES_M), centre.ASPECT_NODES
    folded = theta - np.pi * np.rint(theta / np.pi)
    x = np.abs(folded) * ((n_a - 1) / (np.pi / 2))
    i = np.minimum(x.astype(np.intp), n_a - 2)
    r0, r1 = centre.RANGE_NODES_M[0], centre.RANGE_NODES_M[-1]
    y = np.log(np.clip(views.range_m, r0, r1) / r0) * ((n_r - 1) / np.log(r1 / r0))
    j = np.minimum(y.astype(np.intp), n_r - 2)
    fx, fy = (x - i)[:, None, :], (y - j)[:, None, None]
    node = (((np.arange(len(centre.CLASSES)) * n_r)[None, :] + j[:, None]) * n_a)[:, :, None] + i[:, None, :]
    shown = []
    for t in centre._class_table(beam_step_rad).T:
        near, far = np.take(t, node), np.take(t, node + n_a)
        near += (np.take(t, node + 1) - near) * fx
        far += (np.take(t, node + n_a + 1) - far) * fx
        shown.append(near + (far - near) * fy)
    shown[2] *= np.where(folded < 0, -1.0, 1.0)[:, None, :]
    s, f = span_m[:, None, None], shown[0]
    sig = np.sqrt(np.gradient(f, axis=2) ** 2 / 12.0 + (sigma**2)[:, None, None])
    full = np.exp(-0.5 * ((s - f) / sig) ** 2) / sig * ((1 - centre.OCCLUDED_SHARE) / np.sqrt(2 * np.pi))
    partial = np.where(s < f, centre.OCCLUDED_SHARE / np.maximum(f, 1e-9), 0.0)
    hypothesis = prior * aspect_weight[:, None, :]
    a = length * (np.abs(np.cos(theta[:, None, :])) / 2)
    b = width * (np.abs(np.sin(theta[:, None, :])) / 2)
    seen = np.clip(s / np.maximum(f, 1e-9), 0.0, 1.0)
    p_along = (shown[1] - np.minimum(a, b)) * seen + np.minimum(a, b)
    along_var = (np.maximum(a, b) * (1.0 - seen)) ** 2 / 3.0
    across_var = ((1.0 - seen) * f) ** 2 / 12.0
    w_full, w_part = full * hypothesis, partial * hypothesis
    return shown, (w_full, w_part, w_full + w_part, p_along, along_var, across_var)


def _numpy_moments(shown, weights) -> np.ndarray:
    """The (k, 4) offsets as the weighted moments of the hypothesis arrays, numpy's reductions."""
    w_full, w_part, w_all, p_along, along_var, across_var = weights
    along, across = shown[1], shown[2]
    total = np.maximum(np.einsum("kca->k", w_full) + np.einsum("kca->k", w_part), 1e-300)
    along_mean = (np.einsum("kca,kca->k", w_full, along) + np.einsum("kca,kca->k", w_part, p_along)) / total
    along_ms = np.einsum("kca,kca,kca->k", w_full, along, along)
    along_ms += np.einsum("kca,kca,kca->k", w_part, p_along, p_along) + np.einsum(
        "kca,kca->k", w_part, along_var
    )
    across_mean = np.einsum("kca,kca->k", w_all, across) / total
    across_ms = np.einsum("kca,kca,kca->k", w_all, across, across) + np.einsum(
        "kca,kca->k", w_part, across_var
    )
    along_sigma = np.sqrt(np.maximum(along_ms / total - along_mean**2, 0.0) + centre.OFFSET_FLOOR_M**2)
    across_sigma = np.sqrt(np.maximum(across_ms / total - across_mean**2, 0.0) + centre.ACROSS_FLOOR_M**2)
    return np.column_stack((along_mean, along_sigma, across_mean, across_sigma))


@pytest.mark.parametrize("moving", [True, False])
def test_the_compiled_centre_model_equals_the_array_code(moving):
    """centre_core's tabulated offsets are those of numpy array code; its centre offsets are the
    weighted moments of numpy's hypothesis arrays (the same element operations, sums in another order:
    within 1e-9 m), on scanned views."""
    scans = _scans(np.random.default_rng(21 + moving), 300, moving=moving)
    views = centre.Views(*(np.concatenate(field) for field in zip(*(v for v, _ in scans), strict=True)))
    shown, weights = _numpy_arrays(views, STEP_RAD)
    theta, aspect_weight = centre._aspects(views)
    compiled_shown = centre._tabulated(theta, views.range_m, STEP_RAD)
    for got, want in zip(compiled_shown, shown, strict=True):
        np.testing.assert_array_equal(got, want)
    length, width, prior, _ = centre._class_sizes(views)
    span_m = np.where(np.isnan(views.span_m), 1.0, views.span_m)
    sigma = np.hypot(views.range_m * STEP_RAD / np.sqrt(6.0), centre.SPAN_FLOOR_M)
    got = centre.centre_core.offsets(
        span_m, sigma, *compiled_shown, length, width, theta, prior, aspect_weight, centre.OCCLUDED_SHARE,
        (1 - centre.OCCLUDED_SHARE) / np.sqrt(2 * np.pi), centre.OFFSET_FLOOR_M, centre.ACROSS_FLOOR_M,
    )  # fmt: skip
    want = _numpy_moments(shown, weights)
    assert np.isfinite(want).all() and np.ptp(want[:, 0]) > 0.5  # real spread of centres, not one value
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_centre_estimates_move_the_centroids_by_the_offsets_and_add_their_covariance():
    """The compiled estimates against the array form (u the line of sight, n across it) on random tracks,
    given as the strided views of a state table the track table passes."""
    rng = np.random.default_rng(8)
    x, P = rng.normal(size=(50, 4)) * 30.0, rng.normal(size=(50, 4, 4))
    los, offsets = rng.uniform(-np.pi, np.pi, 50), np.abs(rng.normal(size=(50, 4)))
    xy, cov = centre.centre_estimates(x[:, :2], P[:, :2, :2], los, offsets)
    u = np.column_stack((np.cos(los), np.sin(los)))
    n = np.column_stack((-u[:, 1], u[:, 0]))
    want_cov = P[:, :2, :2] + offsets[:, 1, None, None] ** 2 * np.einsum("ki,kj->kij", u, u)
    want_cov += offsets[:, 3, None, None] ** 2 * np.einsum("ki,kj->kij", n, n)
    np.testing.assert_allclose(
        xy, x[:, :2] + offsets[:, :1] * u + offsets[:, 2:3] * n, rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(cov, want_cov, rtol=1e-12, atol=1e-12)
