"""Sequences from Python: the paper's approaches (calibrateSequence), tracks and the bundle adjustment, bad input.
Synthetic data made here with numpy and cvomni.OmniCamera only (fixed seeds)."""

import numpy as np
import pytest

import cvomni


def _rot(w):
    th = np.linalg.norm(w)
    if th < 1e-15:
        return np.eye(3)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _sequence(frames=6, sigma=0.0, outliers=0.0, seed=1):
    """General motion on a 0.5 m circle in an 8 x 3 x 8 m room, 183-degree lens; consecutive pairs."""
    rng = np.random.default_rng(seed)
    R0 = 0.48
    cam = cvomni.OmniCamera.fromFieldOfView(center=(512.0, 512.0), radius=480.0, fov=183.0, b=-0.15 / R0**2)
    X = rng.uniform([-4, -1.5, -4], [4, 1.5, 4], size=(800, 3))
    face = rng.integers(0, 6, size=800)
    lim = np.array([4.0, 1.5, 4.0])
    for i in range(800):
        if i % 4:
            X[i, face[i] // 2] = lim[face[i] // 2] * (1 if face[i] % 2 else -1)
    Rs, ts, obs = [], [], []
    for f in range(frames):
        phi = np.radians(10.0 * f)
        z = np.array([np.sin(phi), 0, np.cos(phi)])
        y = np.array([0.0, 1.0, 0.0])
        x = np.cross(y, z)
        R = np.vstack([x, y, z])
        R = _rot(np.radians([15 * np.sin(0.7 * f), 12 * np.sin(0.5 * f + 0.5), 10 * np.sin(0.4 * f + 1)])) @ R
        C = 0.5 * z
        t = -R @ C
        Rs.append(R)
        ts.append(t)
        Xc = X @ R.T + t
        px = cam.raysToPixels(Xc)  # (-1, -1) where the lens has no image: outside the disc below
        ok = np.linalg.norm(px - [512, 512], axis=1) < 479.0
        ok &= np.linalg.norm(Xc, axis=1) > 0.3
        obs.append((ok, px + rng.normal(0, sigma, px.shape)))
    p1, p2, inl = [], [], []
    for f in range(frames - 1):
        both = obs[f][0] & obs[f + 1][0]
        a, b = obs[f][1][both], obs[f + 1][1][both].copy()
        out = rng.uniform(size=len(a)) < outliers
        r = 478 * np.sqrt(rng.uniform(size=out.sum()))
        ph = rng.uniform(0, 2 * np.pi, size=out.sum())
        b[out] = np.c_[512 + r * np.cos(ph), 512 + r * np.sin(ph)]
        p1.append(a)
        p2.append(b)
        inl.append(~out)
    return cam, Rs, ts, p1, p2, inl


def _lens_error_deg(est, truth):
    r = np.linspace(1, truth.radius, 100)
    return np.degrees(np.max(np.abs([est.theta(v) - truth.theta(v) for v in r])))


def _rot_deg(A, B):
    c = (np.trace(A @ B.T) - 1) / 2
    return np.degrees(np.arccos(np.clip(c, -1, 1)))


def test_noise_free_approaches_and_trajectory():
    cam, Rs, ts, p1, p2, _ = _sequence(frames=5)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    for approach in (cvomni.SEQUENCE_PER_PAIR, cvomni.SEQUENCE_MEDIAN, cvomni.SEQUENCE_MEDIAN_RANSAC):
        sc = cvomni.calibrateSequence(p1, p2, prior, approach=approach)
        assert _lens_error_deg(sc.camera, cam) < 0.01
        assert len(sc.pairs) == 4 and all(p.valid for p in sc.pairs)
        for f in range(5):
            assert _rot_deg(sc.R_cw[f], Rs[f] @ Rs[0].T) < 0.02
        # unit steps of the chained trajectory
        C = [-R.T @ t for R, t in zip(sc.R_cw, sc.t_cw)]
        for f in range(4):
            assert abs(np.linalg.norm(C[f + 1] - C[f]) - 1.0) < 1e-9
        assert sc.pairs[0].R.shape == (3, 3) and sc.pairs[0].t.shape == (3,)
        assert sc.pairs[0].mask.dtype == np.uint8 and sc.pairs[0].mask.shape == (len(p1[0]),)


def test_bundle_adjustment_from_pairwise():
    cam, Rs, ts, p1, p2, _ = _sequence(frames=8, sigma=1.0, outliers=0.3, seed=2)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    sc = cvomni.calibrateSequence(p1, p2, prior, threshold=2.0)
    ba = cvomni.bundleAdjustSequence(p1, p2, sc)
    e0, e1 = _lens_error_deg(sc.camera, cam), _lens_error_deg(ba.camera, cam)
    # seeds 0-7 after findOmniEssential's LO/permutation changes (helper B): pairwise 0.22-1.23 deg, BA 0.06-0.18
    # (before: pairwise 0.50-3.28, BA 0.02-0.27); this seed went 0.060 -> 0.184
    assert e1 < 0.2, (e0, e1)
    assert e1 < e0
    assert 0.8 < ba.finalRms < 1.6
    assert ba.points.shape[1] == 4 and ba.inliers.dtype == np.uint8
    # the field-of-view prior: exact (sigma < 0) keeps the view angle at the radius; a sigma without the angle fails
    hard = cvomni.bundleAdjustSequence(p1, p2, sc, fovPrior=cam.fov, fovPriorSigma=-1.0)
    assert abs(hard.camera.fov - cam.fov) < 1e-6
    assert _lens_error_deg(hard.camera, cam) < 0.15
    with pytest.raises(ValueError, match="fovPrior must be"):
        cvomni.bundleAdjustSequence(p1, p2, sc, fovPriorSigma=1.0)
    # a soft prior is tested against the images: the right view angle is kept, one 6 degrees off is dropped
    right = cvomni.bundleAdjustSequence(p1, p2, sc, fovPrior=cam.fov, fovPriorSigma=1.0)
    assert not right.fovPriorDropped and 0 <= right.fovPriorConflict < 3, right.fovPriorConflict
    wrong = cvomni.bundleAdjustSequence(p1, p2, sc, fovPrior=cam.fov + 6.0, fovPriorSigma=1.0)
    assert wrong.fovPriorDropped and wrong.fovPriorConflict > 3, wrong.fovPriorConflict
    assert abs(wrong.camera.fov - cam.fov) < 0.5 and _lens_error_deg(wrong.camera, cam) < 0.2
    assert ba.fovPriorConflict == 0 and not ba.fovPriorDropped  # no prior, no test
    # the lens's standard deviations: the view angle's error is within a few of them; the prior narrows them, the
    # exact prior leaves none at the radius, and the one dropped reports those of the images alone
    assert ba.lensCovariance.shape == (2, 2) and ba.lensCovariance[0, 0] > 0
    assert 0 < ba.fovStdDev < 1.0 and 0.5 * ba.fovStdDev * (1 - 1e-9) <= ba.rayAngleStdDev < 1.0
    assert abs(ba.camera.fov - cam.fov) < 4 * ba.fovStdDev, (ba.camera.fov - cam.fov, ba.fovStdDev)
    assert right.fovStdDev < min(ba.fovStdDev, 1.0)
    assert hard.fovStdDev < 1e-6 and hard.rayAngleStdDev > 0
    assert abs(wrong.fovStdDev - ba.fovStdDev) < 0.2 * ba.fovStdDev
    held = cvomni.bundleAdjustSequence(p1, p2, sc, refineLens=False)
    assert held.fovStdDev == 0 and held.rayAngleStdDev == 0 and not held.lensCovariance.any()
    with pytest.raises(ValueError, match="fovPriorCheck must be"):
        cvomni.bundleAdjustSequence(p1, p2, sc, fovPrior=cam.fov, fovPriorSigma=1.0, fovPriorCheck=-1.0)
    # the same prior in every pair's findOmniEssential: exact puts each pair's view angle on camera0.fov
    exact = cvomni.calibrateSequence(p1, p2, prior, threshold=2.0, fovPriorSigma=-1.0)
    R = prior.radius / prior.scale
    assert sum(p.valid for p in exact.pairs) >= 5
    for p in (p for p in exact.pairs if p.valid):
        assert abs(2 * np.degrees(p.a * R / (1 + p.b * R * R)) - cam.fov) < 1e-9


def test_build_tracks():
    p1 = [np.array([[10.0, 10], [50, 50]]), np.array([[20.0, 20], [60, 60]])]
    p2 = [np.array([[20.0, 20], [60, 60]]), np.array([[30.0, 30], [70, 70]])]
    f, t, u = cvomni.buildTracks(p1, p2)
    assert len(f) == 6 and set(t.tolist()) == {0, 1}
    f, t, u = cvomni.buildTracks(p1, p2, masks=[np.array([1, 0]), np.array([1, 1])])
    assert sorted(np.bincount(t).tolist()) == [2, 3]


def test_bad_input():
    cam, Rs, ts, p1, p2, _ = _sequence(frames=3)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    with pytest.raises(ValueError, match="empty"):
        cvomni.calibrateSequence([], [], prior)
    with pytest.raises(ValueError, match="points2 has 1"):
        cvomni.calibrateSequence(p1, p2[:1], prior)
    bad = [p1[0].copy(), p1[1]]
    bad[0][3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        cvomni.calibrateSequence(bad, p2, prior)
    with pytest.raises(TypeError, match="list"):
        cvomni.calibrateSequence(p1[0], p2[0], prior)
    with pytest.raises(ValueError, match="itself"):
        cvomni.calibrateSequence(p1, p2, prior, pairFrames=np.zeros((2, 2), dtype=int))
    with pytest.raises(ValueError, match="observations"):
        cvomni.bundleAdjustOmni(np.zeros(0, int), np.zeros(0, int), np.zeros((0, 2)), cam, Rs, ts)
