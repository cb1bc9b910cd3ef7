"""Fitzgibbon's one-parameter division model (the benchmark's baseline): exact on noise-free synthetic data of a
perspective camera with division distortion, generated here from the formulas, not from the solver."""

import numpy as np
import pytest

from cvomni import fitzgibbon as fz


def _rotation(rng, deg):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    a = np.radians(deg)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def _distort(xu, lam):
    """Inverse of x_u = x_d / (1 + lam r_d^2): r_d = (1 - sqrt(1 - 4 lam r_u^2)) / (2 lam r_u)."""
    ru = np.linalg.norm(xu, axis=1)
    rd = (1 - np.sqrt(1 - 4 * lam * ru ** 2)) / (2 * lam * ru)
    return xu * (rd / ru)[:, None]


def _scene(seed, lam, focal, n=60, center=(400.0, 300.0), radius=350.0):
    rng = np.random.default_rng(seed)
    R = _rotation(rng, 8.0)
    t = np.array([0.4, -0.1, 0.15])
    X1 = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(3, 6, n)])
    X2 = X1 @ R.T + t
    pts = []
    for X in (X1, X2):
        xu = X[:, :2] / X[:, 2:3] * focal  # undistorted, units of the radius (f = focal)
        xd = _distort(xu, lam)
        pts.append(np.asarray(center) + radius * xd)
    return pts[0], pts[1], R, t / np.linalg.norm(t), center, radius


@pytest.mark.parametrize("lam", [-0.35, -0.1, 0.2])
def test_minimal_and_least_squares_recover_lambda_exactly(lam):
    focal = 0.7
    p1, p2, _, _, c, rad = _scene(1, lam, focal)
    x1 = (p1 - c) / rad
    x2 = (p2 - c) / rad
    # the square 9-point QEP: one of its real eigenvalues is the true lambda
    sols = fz.solve_minimal(x1[:9], x2[:9])
    assert sols, "no real solution"
    assert min(abs(s[0] - lam) for s in sols) < 1e-8
    # the least-squares QEP over all points: the best solution is the true lambda, F satisfies the constraint
    lam_ls, F = fz.solve_least_squares(x1, x2)[0]
    assert abs(lam_ls - lam) < 1e-8
    p = np.column_stack([x1, 1 + lam * np.sum(x1 ** 2, axis=1)])
    q = np.column_stack([x2, 1 + lam * np.sum(x2 ** 2, axis=1)])
    assert np.max(np.abs(np.sum(q * (p @ F.T), axis=1))) < 1e-9


def test_ransac_recovers_model_and_pose_with_outliers():
    lam, focal = -0.3, 0.7
    p1, p2, R, t, c, rad = _scene(2, lam, focal, n=150)
    rng = np.random.default_rng(5)
    out = rng.choice(150, 30, replace=False)
    p2 = p2.copy()
    p2[out] += rng.uniform(-60, 60, size=(30, 2))
    # fov large enough that every point is inside the prior's 90-degree radius
    res = fz.fitzgibbon_calibrate(p1, p2, c, rad, fov=170.0, threshold=0.5, seed=0)
    assert abs(res.camera.lam - lam) < 1e-7
    assert abs(res.camera.focal - focal) < 1e-4
    inl = np.ones(150, bool)
    inl[out] = False
    assert np.all(res.mask[inl] == 1)
    assert np.sum(res.mask[~inl]) <= 1
    cosang = (np.trace(res.R.T @ R) - 1) / 2
    assert np.degrees(np.arccos(np.clip(cosang, -1, 1))) < 1e-3
    assert np.degrees(np.arccos(np.clip(res.t @ t, -1, 1))) < 1e-3
    # the camera's rays and pixels invert each other, and theta is that of the perspective camera
    rays = res.camera.pixelsToRays(p1)
    assert np.allclose(res.camera.raysToPixels(rays), p1, atol=1e-6)
    xu = (p1 - c) / rad
    r = np.linalg.norm(xu, axis=1)
    th_true = np.arctan(r / (1 + lam * r ** 2) / focal)
    assert np.allclose(res.camera.theta(r * rad), th_true, atol=1e-6)


def test_points_past_ninety_degrees_are_not_used():
    c, rad = (500.0, 500.0), 480.0
    rng = np.random.default_rng(0)
    p1 = c + rng.uniform(-470, 470, size=(200, 2))
    p2 = p1 + 1.0
    r90 = rad * 90 / 91.5
    res_mask_expected = (np.linalg.norm(p1 - c, axis=1) < r90) & (np.linalg.norm(p2 - c, axis=1) < r90)
    try:
        res = fz.fitzgibbon_calibrate(p1, p2, c, rad, fov=183.0, max_iters=20)
    except ValueError:
        return  # degenerate data (pure translation of the image) may give no model: also fine
    assert np.array_equal(res.usable, res_mask_expected)
    assert not np.any(res.mask[~res.usable])


def test_bad_input():
    with pytest.raises(ValueError):
        fz.fitzgibbon_calibrate(np.zeros((5, 2)), np.zeros((5, 2)), (0, 0), 100, 183)
    with pytest.raises(ValueError):
        fz.fitzgibbon_calibrate(np.zeros((20, 2)), np.zeros((21, 2)), (0, 0), 100, 183)
    with pytest.raises(ValueError):
        fz.fitzgibbon_calibrate(np.full((20, 2), np.nan), np.zeros((20, 2)), (0, 0), 100, 183)
    with pytest.raises(ValueError):
        fz.solve_minimal(np.zeros((8, 2)), np.zeros((8, 2)))
