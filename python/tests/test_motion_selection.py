"""selectOmniMotion from Python: GRIC tells a general motion, a pure rotation and a planar scene apart on the
estimate of findOmniEssential; calibrateSequence reports the motion of every pair; bad input raises ValueError."""

import numpy as np
import pytest

import cvomni

from omni_synthetic import rotation, rotation_angle_deg

R_TRUE = rotation([0.3, 1.0, 0.1], 8.0)


@pytest.fixture
def cam():
    return cvomni.OmniCamera.fromFieldOfView(center=(512.3, 500.7), radius=480.0, fov=183.0, b=-0.12)


def pair(cam, t, seed, planar=False, n=300, noise=1.0, outliers=0.3):
    """n correspondences X2 = R X1 + t (t of any length, 0: a pure rotation), depths 2..8 or the plane z = 2."""
    rng = np.random.default_rng(seed)
    half = np.radians(cam.fov / 2)
    z = rng.uniform(np.cos(half), 1.0, 20 * n)
    phi = rng.uniform(0, 2 * np.pi, 20 * n)
    d1 = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], axis=1)
    if planar:
        d1 = d1[d1[:, 2] > 0.3]
        X1 = d1 * (2.0 / d1[:, 2:3])
    else:
        X1 = d1 * rng.uniform(2, 8, (len(d1), 1))
    X2 = X1 @ R_TRUE.T + np.asarray(t, float)
    d2 = X2 / np.linalg.norm(X2, axis=1, keepdims=True)
    ok = np.arccos(np.clip(d2[:, 2], -1, 1)) < half * 0.995
    p1, m1 = cam.raysToPixels(d1[ok][:n], return_mask=True)
    p2, m2 = cam.raysToPixels(d2[ok][:n], return_mask=True)
    assert m1.all() and m2.all() and len(p1) == n
    p1 = p1 + rng.normal(0, noise, p1.shape)
    p2 = p2 + rng.normal(0, noise, p2.shape)
    k = int(round(outliers * n))
    idx = rng.choice(n, k, replace=False)
    rr = cam.radius * np.sqrt(rng.uniform(0, 0.98, k))
    ph = rng.uniform(0, 2 * np.pi, k)
    p2[idx] = np.stack([cam.center[0] + rr * np.cos(ph), cam.center[1] + rr * np.sin(ph)], axis=1)
    return p1, p2


def select(cam, p1, p2, threshold=3.0):
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    E, c, mask = cvomni.findOmniEssential(p1, p2, prior, threshold=threshold, seed=2)
    return cvomni.selectOmniMotion(E, p1, p2, c, threshold=threshold, mask=mask)


def test_constants():
    assert (cvomni.OMNI_MOTION_GENERAL, cvomni.OMNI_MOTION_ROTATION, cvomni.OMNI_MOTION_PLANAR) == (0, 1, 2)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_general_rotation_planar(cam, seed):
    s = select(cam, *pair(cam, [0.2, 0.0, 0.1], seed))
    assert s.motion == cvomni.OMNI_MOTION_GENERAL, s
    assert s.gricE < min(s.gricH, s.gricR)
    assert 0.8 < s.sigma < 1.2  # the 1 px noise, not the 3 px threshold

    s = select(cam, *pair(cam, [0.0, 0.0, 0.0], seed))
    assert s.motion == cvomni.OMNI_MOTION_ROTATION, s
    assert rotation_angle_deg(s.R, R_TRUE) < 0.2
    assert s.R.shape == (3, 3) and abs(np.linalg.det(s.R) - 1) < 1e-9
    # the lens the rotation was refined with: within a few tenths of a degree of the truth over the view field
    r = np.linspace(0, cam.radius, 50)  # pixels
    err = np.degrees(np.abs(s.cameraR.theta(r) - cam.theta(r)))
    assert isinstance(s.cameraR, cvomni.OmniCamera) and err.max() < 0.6, err.max()
    assert s.cameraH.center == s.cameraR.center == cam.center

    s = select(cam, *pair(cam, [0.2, 0.0, 0.1], seed, planar=True))
    assert s.motion == cvomni.OMNI_MOTION_PLANAR, s
    H = R_TRUE + np.outer([0.2, 0.0, 0.1], [0, 0, 1]) / 2.0
    H /= np.linalg.norm(H)
    assert np.linalg.norm(s.H - H) < 0.02
    assert s.inliersH > 0.95 * s.numPoints
    assert "planar" in repr(s)


def test_sequence_reports_the_motion_of_every_pair(cam):
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    ts = [[0.3, 0, 0.1], [0, 0, 0], [0.1, 0.05, 0.3]]
    P = [pair(cam, t, 20 + k, noise=0.5, outliers=0.2) for k, t in enumerate(ts)]
    seq = cvomni.calibrateSequence([p[0] for p in P], [p[1] for p in P], prior, threshold=1.5)
    assert [p.motion for p in seq.pairs] == [cvomni.OMNI_MOTION_GENERAL, cvomni.OMNI_MOTION_ROTATION,
                                             cvomni.OMNI_MOTION_GENERAL]
    assert all(abs(np.linalg.norm(p.t) - 1) < 1e-12 for p in seq.pairs)  # the contract's unit t
    centres = [-(R.T @ t) for R, t in zip(seq.R_cw, seq.t_cw)]
    assert np.linalg.norm(centres[2] - centres[1]) < 1e-12  # the rotation pair does not move the centre
    assert abs(np.linalg.norm(centres[1]) - 1) < 1e-9


def test_bad_input(cam):
    p1, p2 = pair(cam, [0.2, 0, 0.1], 5, n=40, outliers=0.0)
    E = np.array([[0, -0.1, 0], [0.1, 0, -0.2], [0, 0.2, 0]]) @ R_TRUE
    cases = [
        (dict(E=np.eye(2)), "3"),
        (dict(E=np.full((3, 3), np.nan)), "NaN"),
        (dict(E=np.zeros((3, 3))), "zero"),
        (dict(threshold=0.0), "threshold"),
        (dict(threshold=-1.0), "threshold"),
        (dict(points2=p2[:-1]), "same number"),
        (dict(mask=np.ones(3, np.uint8)), "mask"),
        (dict(mask=np.r_[np.ones(7, np.uint8), np.zeros(33, np.uint8)]), "at least 8"),
    ]
    for kw, text in cases:
        args = dict(E=E, points1=p1, points2=p2, camera=cam, threshold=1.0)
        args.update(kw)
        with pytest.raises(ValueError, match=text):
            cvomni.selectOmniMotion(**args)
    with pytest.raises(TypeError):
        cvomni.selectOmniMotion(E, p1, p2, "not a camera")
    assert cvomni.selectOmniMotion(E, p1, p2, cam).numPoints == 40


def test_random_input_gives_a_finite_result_or_a_clear_error(cam):
    """Degenerate and random input (identical points, no parallax, rank-1 or tiny E, any threshold, with and without
    a mask): a finite selection or a ValueError that says what is wrong, never NaN or a crash."""
    rng = np.random.default_rng(0)
    finite = 0
    for k in range(600):
        n = int(rng.integers(1, 60))
        p1, p2 = rng.uniform(0, 1024, (n, 2)), rng.uniform(0, 1024, (n, 2))
        kind = k % 6
        if kind == 1:
            p2 = p1.copy()
        elif kind == 2:
            p1[:], p2[:] = p1[0], p2[0]
        elif kind == 3:
            p1, p2 = p1 * 1e-9, p2 * 1e9
        E = rng.normal(size=(3, 3))
        if kind == 4:
            E = np.outer(rng.normal(size=3), rng.normal(size=3))
        elif kind == 5:
            E = np.eye(3) * 1e-300
        mask = None if k % 2 else (rng.random(n) < 0.7).astype(np.uint8)
        try:
            s = cvomni.selectOmniMotion(E, p1, p2, cam, threshold=float(10 ** rng.uniform(-3, 3)), mask=mask)
        except ValueError as e:
            assert "at least 8" in str(e) or "must not be zero" in str(e), e
            continue
        assert all(np.isfinite([s.gricE, s.gricH, s.gricR, s.sigma])) and s.motion in (0, 1, 2)
        assert np.isfinite(s.H).all() and np.isfinite(s.R).all()
        finite += 1
    assert finite > 200


def test_huge_threshold_keeps_the_scores_finite(cam):
    """Found by fuzz_find_omni_essential: under a threshold of 1e307 px sigma^2 is inf, and an outlier that H or R
    sends more than 90 degrees away from its ray (e^2 = inf) made GRIC NaN; it is capped as every outlier is."""
    p1, p2 = pair(cam, [0.2, 0, 0.1], 6, n=60, outliers=0.5)
    E = np.array([[0, -0.1, 0], [0.1, 0, -0.2], [0, 0.2, 0]]) @ R_TRUE
    s = cvomni.selectOmniMotion(E, p1, p2, cam, threshold=2.5e307)
    assert np.isfinite([s.gricE, s.gricH, s.gricR]).all() and s.motion in (0, 1, 2)
