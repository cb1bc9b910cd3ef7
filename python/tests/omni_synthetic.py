"""Synthetic two-view data for the estimator tests, generated with the camera model in the test."""

import numpy as np


def rotation(axis, angle_deg):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = np.radians(angle_deg)
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def skew(t):
    return np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])


def rotation_angle_deg(R1, R2):
    c = (np.trace(R1.T @ R2) - 1) / 2
    return np.degrees(np.arccos(np.clip(c, -1, 1)))


def two_views(camera, n, R, t, seed=0, noise=0.0, outliers=0.0, depth=(2.0, 8.0)):
    """n correspondences of points seen by `camera` in both views (X2 = R X1 + t, |t| = 1).

    Returns px1, px2 (pixels), rays1, rays2 (true rays), inlier (bool: not replaced by an outlier)."""
    rng = np.random.default_rng(seed)
    t = np.asarray(t, dtype=float)
    t = t / np.linalg.norm(t)
    half = np.radians(camera.fov / 2)
    rays1, rays2 = [], []
    while len(rays1) < n:
        # uniform directions in the view field of view 1
        z = rng.uniform(np.cos(half), 1.0, size=4 * n)
        phi = rng.uniform(0, 2 * np.pi, size=4 * n)
        s = np.sqrt(1 - z * z)
        d1 = np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)
        X1 = d1 * rng.uniform(*depth, size=(4 * n, 1))
        X2 = X1 @ R.T + t
        d2 = X2 / np.linalg.norm(X2, axis=1, keepdims=True)
        ok = np.arccos(np.clip(d2[:, 2], -1, 1)) < half * 0.995
        rays1.extend(d1[ok])
        rays2.extend(d2[ok])
    rays1, rays2 = np.array(rays1[:n]), np.array(rays2[:n])
    px1, m1 = camera.raysToPixels(rays1, return_mask=True)
    px2, m2 = camera.raysToPixels(rays2, return_mask=True)
    assert m1.all() and m2.all()
    if noise > 0:
        px1 = px1 + rng.normal(0, noise, px1.shape)
        px2 = px2 + rng.normal(0, noise, px2.shape)
    inlier = np.ones(n, bool)
    k = int(round(outliers * n))
    if k:
        idx = rng.choice(n, k, replace=False)
        cx, cy = camera.center
        rr = camera.radius * np.sqrt(rng.uniform(0, 0.98, k))
        ph = rng.uniform(0, 2 * np.pi, k)
        px2[idx] = np.stack([cx + rr * np.cos(ph), cy + rr * np.sin(ph)], axis=1)
        inlier[idx] = False
    return px1, px2, rays1, rays2, inlier


def disc_grid(camera, step=7.0, inside=1.0):
    """Pixels on a square grid inside the view field up to `inside` * radius, plus points on the rim."""
    cx, cy = camera.center
    r = camera.radius * inside
    xs = np.arange(-r, r + step, step)
    u, v = np.meshgrid(xs, xs)
    keep = u**2 + v**2 <= r**2
    grid = np.stack([u[keep] + cx, v[keep] + cy], axis=1)
    phi = np.linspace(0, 2 * np.pi, 360, endpoint=False)
    rim = np.stack([cx + r * np.cos(phi), cy + r * np.sin(phi)], axis=1)
    return np.concatenate([grid, rim])
