"""The compiled Gaussians of an evaluation (desim.fusion.gaussian_core) against the numpy array code they
replace, bit for bit, on random groups (weights, empty groups, one point)."""

import numpy as np
import pytest

from desim.fusion import fuse_1d, fuse_2d, predict_to, to_range
from desim.geometry import inv2


def _numpy_fuse_1d(m, v, labels, count, w):
    info = w / v
    info_sum = np.bincount(labels, weights=info, minlength=count)
    info_mean_sum = np.bincount(labels, weights=np.where(info > 0, info * m, 0.0), minlength=count)
    with np.errstate(divide="ignore", invalid="ignore"):
        var_fused = 1.0 / info_sum
        return np.where(info_sum > 0, var_fused * info_mean_sum, np.nan), var_fused


def _group_sum(values, labels, n_groups):
    flat = values.reshape(len(values), -1)
    sums = [np.bincount(labels, weights=flat[:, j], minlength=n_groups) for j in range(flat.shape[1])]
    return np.stack(sums, axis=-1).reshape((n_groups, *values.shape[1:]))


def _numpy_fuse_2d(m, p, labels, count, w):
    info = w[:, None, None] * inv2(p)
    info_sum = _group_sum(info, labels, count)
    info_mean_sum = _group_sum(np.einsum("nij,nj->ni", info, m), labels, count)
    cov_fused = inv2(info_sum)
    return np.einsum("gij,gj->gi", cov_fused, info_mean_sum), cov_fused


def _numpy_to_range(xy, p, sensor):
    d = xy - sensor
    r = np.hypot(d[:, 0], d[:, 1])
    u = d / np.where(r > 0, r, 1.0)[:, None]
    return r, np.where(r > 0, np.einsum("ni,nij,nj->n", u, p, u), 0.5 * np.trace(p, axis1=1, axis2=2))


def _numpy_predict(xy, vel, cov, vel_cov, pos_vel_cov, age_s, q):
    dt = np.broadcast_to(age_s, xy.shape[:1])[:, None, None]
    p = cov + dt * (pos_vel_cov + pos_vel_cov.transpose(0, 2, 1))
    p = p + dt**2 * vel_cov + q * dt**3 / 3.0 * np.eye(2)
    return xy + vel * dt[:, :, 0], p


def _same(got, want):
    """Bit for bit: the values (NaN == NaN here) and the signs of zeros."""
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)
        np.testing.assert_array_equal(np.signbit(g), np.signbit(w))


@pytest.mark.parametrize("seed", range(200))
def test_fusion_and_range_are_the_array_codes(seed):
    rng = np.random.default_rng(seed)
    n = 1 if seed < 60 else int(rng.integers(2, 80))  # numpy's einsum sums one point in its own order
    g = int(rng.integers(1, 30))
    labels = rng.integers(0, g, n)
    w = np.where(rng.random(n) < 0.7, 1.0, rng.uniform(0.0, 1.0, n))
    mean, var = rng.normal(0, 50, n), rng.uniform(0.01, 10, n)
    _same(fuse_1d(mean, var, labels, g, w), _numpy_fuse_1d(mean, var, labels, g, w))
    xy = rng.normal(0, 50, (n, 2))
    a = rng.normal(size=(n, 2, 2))
    cov = a @ a.transpose(0, 2, 1) + 0.01 * np.eye(2)
    _same(fuse_2d(xy, cov, labels, g, w), _numpy_fuse_2d(xy, cov, labels, g, w))
    sensor = xy[0] if seed % 10 == 9 else rng.normal(0, 50, 2)  # zero range: the mean of the axes
    if seed % 20 == 19:
        cov[0] = -0.0  # a degenerate covariance at zero range: np.trace gives +0.0
    _same(to_range(xy, cov, sensor), _numpy_to_range(xy, cov, sensor))


@pytest.mark.parametrize("seed", range(40))
def test_prediction_is_the_array_codes(seed):
    rng = np.random.default_rng(500 + seed)
    n = int(rng.integers(1, 60))
    xy, vel = rng.normal(0, 50, (n, 2)), rng.normal(0, 10, (n, 2))
    a = rng.normal(size=(n, 4, 4))
    P = a @ a.transpose(0, 2, 1)
    age = rng.uniform(0, 2, n) if seed % 2 else float(rng.uniform(0, 2))
    cov, vel_cov, pos_vel = P[:, :2, :2].copy(), P[:, 2:, 2:].copy(), P[:, :2, 2:].copy()
    uncorrelated = rng.random(n) < 0.3  # off-diagonal -0.0 everywhere: the noise term's +0.0 makes it +0.0
    for m in (cov, vel_cov, pos_vel):
        m[uncorrelated, 0, 1] = m[uncorrelated, 1, 0] = -0.0
    got = predict_to(xy, vel, cov, vel_cov, pos_vel, age, 0.7)
    _same(got, _numpy_predict(xy, vel, cov, vel_cov, pos_vel, age, 0.7))
    one = predict_to(xy, vel, cov[:1], vel_cov[:1], pos_vel[:1], age, 0.7)  # one covariance for all
    _same(one, _numpy_predict(xy, vel, cov[:1], vel_cov[:1], pos_vel[:1], age, 0.7))


def test_group_labels_beyond_the_groups_are_refused():
    with pytest.raises(ValueError, match="group labels"):
        fuse_1d([1.0, 2.0], [1.0, 1.0], [0, 5], 2)
    with pytest.raises(ValueError, match="group labels"):
        fuse_2d(np.zeros((2, 2)), np.tile(np.eye(2), (2, 1, 1)), [0, 2], 2)
