"""Epipolar geometry from Python: omniEpipolarError, recoverOmniPose, findOmniEssential on synthetic data."""

import re

import numpy as np
import pytest

import cvomni

from omni_synthetic import rotation, rotation_angle_deg, skew, two_views

R_TRUE = rotation([0.2, 1.0, -0.1], 12.0)
T_TRUE = np.array([0.8, 0.1, 0.3]) / np.linalg.norm([0.8, 0.1, 0.3])
E_TRUE = skew(T_TRUE) @ R_TRUE


@pytest.fixture
def cam():
    # 183 degrees, b != 0: the lens findOmniEssential has to find
    return cvomni.OmniCamera.fromFieldOfView(center=(512.3, 500.7), radius=480.0, fov=183.0, b=-0.12)


def test_constants():
    assert (cvomni.OMNI_LEAST_SQUARES, cvomni.OMNI_LMEDS, cvomni.OMNI_RANSAC) == (0, 4, 8)
    assert (cvomni.UNDISTORT_PERSPECTIVE, cvomni.UNDISTORT_EQUIRECTANGULAR, cvomni.UNDISTORT_CUBEMAP) == (1, 2, 3)


def test_previous_constant_names_still_work(cam):
    # the unprefixed names of the first release stay for one more, equal to the prefixed ones
    assert (cvomni.LEAST_SQUARES, cvomni.LMEDS, cvomni.RANSAC) == (
        cvomni.OMNI_LEAST_SQUARES, cvomni.OMNI_LMEDS, cvomni.OMNI_RANSAC)
    assert (cvomni.PERSPECTIVE, cvomni.EQUIRECTANGULAR, cvomni.CUBEMAP) == (
        cvomni.UNDISTORT_PERSPECTIVE, cvomni.UNDISTORT_EQUIRECTANGULAR, cvomni.UNDISTORT_CUBEMAP)
    for name in ("LEAST_SQUARES", "LMEDS", "RANSAC", "PERSPECTIVE", "EQUIRECTANGULAR", "CUBEMAP"):
        assert name in cvomni.__all__
    old = cvomni.initUndistortMap(cam, cvomni.PERSPECTIVE, (16, 12))
    new = cvomni.initUndistortMap(cam, cvomni.UNDISTORT_PERSPECTIVE, (16, 12))
    assert all(np.array_equal(a, b) for a, b in zip(old, new))


def test_oliensis_error_against_formula(cam):
    _, _, r1, r2, _ = two_views(cam, 50, R_TRUE, T_TRUE, seed=1)
    err = cvomni.omniEpipolarError(r1, r2, E_TRUE)
    assert err.shape == (50,) and err.dtype == np.float64
    assert err.max() < 1e-20
    # perturb view 2 and compare with eps = A/2 - sqrt(A^2/4 - B) written here
    rng = np.random.default_rng(2)
    q = r2 + rng.normal(0, 0.01, r2.shape)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p = r1
    A = np.einsum("ij,ij->i", p @ E_TRUE.T, p @ E_TRUE.T) + np.einsum("ij,ij->i", q @ E_TRUE, q @ E_TRUE)
    B = np.einsum("ij,ij->i", q, p @ E_TRUE.T) ** 2
    expected = B / (A / 2 + np.sqrt(A * A / 4 - B))  # = A/2 - sqrt(A^2/4 - B) without the cancellation
    np.testing.assert_allclose(cvomni.omniEpipolarError(p, q, E_TRUE), expected, rtol=1e-8, atol=1e-18)
    # scale of the rays does not matter, nor float32 / (N, 1, 3)
    np.testing.assert_allclose(cvomni.omniEpipolarError(3 * p, q.reshape(-1, 1, 3), E_TRUE), expected, rtol=1e-8)
    assert cvomni.omniEpipolarError(p.astype(np.float32), q, E_TRUE).shape == (50,)


def test_oliensis_error_bad_input():
    with pytest.raises(ValueError, match=r"rays1 must have shape \(N, 3\)"):
        cvomni.omniEpipolarError(np.ones((4, 2)), np.ones((4, 3)), np.eye(3))
    with pytest.raises(ValueError, match=r"E must have shape \(3, 3\)"):
        cvomni.omniEpipolarError(np.ones((4, 3)), np.ones((4, 3)), np.eye(2))
    with pytest.raises(ValueError):
        cvomni.omniEpipolarError(np.ones((4, 3)), np.ones((5, 3)), np.eye(3))


def test_recover_pose_from_the_true_essential():
    cam = cvomni.OmniCamera.fromFieldOfView(center=(512.0, 512.0), radius=480.0, fov=220.0, b=-0.3)
    px1, px2, r1, r2, _ = two_views(cam, 80, R_TRUE, T_TRUE, seed=3)
    assert (r1[:, 2] < 0).sum() > 5 and (r2[:, 2] < 0).sum() > 5  # rays behind the image plane
    n, R, t, mask = cvomni.recoverOmniPose(E_TRUE, px1, px2, cam)
    assert n == 80 and mask.shape == (80,) and mask.dtype == np.uint8 and mask.all()
    assert R.shape == (3, 3) and t.shape == (3, 1)
    assert rotation_angle_deg(R, R_TRUE) < 1e-6
    np.testing.assert_allclose(t.ravel(), T_TRUE, atol=1e-8)
    # -E is the same geometry
    n2, R2, t2, _ = cvomni.recoverOmniPose(-E_TRUE, px1.astype(np.float32), px2.reshape(-1, 1, 2), cam)
    assert n2 >= 78 and rotation_angle_deg(R2, R_TRUE) < 1e-3
    # an input mask restricts the points used
    use = np.zeros(80, bool)
    use[:30] = True
    n3, _, _, mask3 = cvomni.recoverOmniPose(E_TRUE, px1, px2, cam, mask=use)
    assert n3 == 30 and mask3[:30].all() and not mask3[30:].any()


def test_every_param_field_is_a_keyword():
    # findOmniEssential's keywords must follow OmniEssentialParams when fields are added in C++
    fields = [f for f in dir(cvomni.OmniEssentialParams()) if not f.startswith("_")]
    sig = cvomni.findOmniEssential.__doc__.splitlines()[0]
    kw = set(re.findall(r"(\w+):", sig))
    missing = [f for f in fields if f not in kw]
    assert not missing, f"findOmniEssential lacks keywords for OmniEssentialParams fields {missing}"
    for name in ("points1", "points2", "camera0", "method", "prob", "threshold", "maxIters"):
        assert name in kw


def essential_close(E, E_true):
    E = E / np.linalg.norm(E)
    Et = E_true / np.linalg.norm(E_true)
    return min(np.abs(E - Et).max(), np.abs(E + Et).max())


@pytest.mark.parametrize("b", [0.0, -0.12, 0.1])
def test_noise_free_is_exact(b):
    truth = cvomni.OmniCamera.fromFieldOfView(center=(512.3, 500.7), radius=480.0, fov=183.0, b=b)
    px1, px2, *_ = two_views(truth, 120, R_TRUE, T_TRUE, seed=4)
    prior = cvomni.OmniCamera.fromViewField(center=truth.center, radius=truth.radius, fov=truth.fov)
    E, est, mask = cvomni.findOmniEssential(px1, px2, prior, seed=1)
    assert E.shape == (3, 3) and mask.shape == (120,) and mask.dtype == np.uint8
    assert mask.sum() >= 118
    assert isinstance(est, cvomni.OmniCamera) and est.center == truth.center and est.radius == truth.radius
    # rays within 0.01 degree over the view field
    grid = np.stack([truth.center[0] + np.linspace(0, truth.radius, 50), np.full(50, truth.center[1])], axis=1)
    ang = np.degrees(np.arccos(np.clip(np.sum(est.pixelsToRays(grid) * truth.pixelsToRays(grid), axis=1), -1, 1)))
    assert ang.max() < 0.01
    assert essential_close(E, E_TRUE) < 1e-4
    n, R, t, _ = cvomni.recoverOmniPose(E, px1, px2, est, mask=mask)
    assert rotation_angle_deg(R, R_TRUE) < 0.01
    assert np.degrees(np.arccos(np.clip(t.ravel() @ T_TRUE, -1, 1))) < 0.05


def test_noise_and_outliers(cam):
    px1, px2, _, _, inlier = two_views(cam, 300, R_TRUE, T_TRUE, seed=5, noise=0.5, outliers=0.3)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    E, est, mask = cvomni.findOmniEssential(px1, px2, prior, threshold=1.5, seed=2)
    m = mask.astype(bool)
    precision = (m & inlier).sum() / max(m.sum(), 1)
    recall = (m & inlier).sum() / inlier.sum()
    assert precision > 0.97 and recall > 0.8, (precision, recall)
    grid = np.stack([cam.center[0] + np.linspace(0, cam.radius, 50), np.full(50, cam.center[1])], axis=1)
    ang = np.degrees(np.arccos(np.clip(np.sum(est.pixelsToRays(grid) * cam.pixelsToRays(grid), axis=1), -1, 1)))
    assert np.median(ang) < 2.0
    _, R, _, _ = cvomni.recoverOmniPose(E, px1, px2, est, mask=mask)
    assert rotation_angle_deg(R, R_TRUE) < 0.5


def test_lens_uncertainty(cam):
    # the first-order standard deviations of the two-view lens: the error is within a few of them, a prior narrows
    # them, and bad input is refused clearly
    px1, px2, *_ = two_views(cam, 300, R_TRUE, T_TRUE, seed=5, noise=1.0, outliers=0.3)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    E, est, mask = cvomni.findOmniEssential(px1, px2, prior, threshold=3.0, seed=2)
    _, R, t, _ = cvomni.recoverOmniPose(E, px1, px2, est, mask=mask)
    u = cvomni.omniLensUncertainty(px1, px2, est, R, t, mask)
    assert u.lensCovariance.shape == (2, 2) and u.lensCovariance[0, 0] > 0
    assert 0 < u.fovStdDev < 5 and u.rayAngleStdDev >= 0.5 * u.fovStdDev * (1 - 1e-9)
    assert abs(est.fov - cam.fov) < 4 * u.fovStdDev, (est.fov - cam.fov, u.fovStdDev)
    soft = cvomni.omniLensUncertainty(px1, px2, est, R, t, mask, fovPriorSigma=0.5)
    assert soft.fovStdDev < min(u.fovStdDev, 0.5)
    # exact: none at the radius, up to rounding (the root of a variance that cancels: about sqrt(eps) of the deviation)
    assert cvomni.omniLensUncertainty(px1, px2, est, R, t, mask, fovPriorSigma=-1).fovStdDev < 1e-7 * u.fovStdDev
    with pytest.raises(ValueError, match="rotation"):
        cvomni.omniLensUncertainty(px1, px2, est, 2 * R, t, mask)
    with pytest.raises(ValueError, match="at least 8"):
        cvomni.omniLensUncertainty(px1, px2, est, R, t, np.zeros(len(px1), np.uint8))
    with pytest.raises(ValueError, match="one entry per point"):
        cvomni.omniLensUncertainty(px1, px2, est, R, t, mask[:-1])


def test_fov_prior(cam):
    # camera0.fov as a prior of the final refinement: exact (< 0) puts theta(radius) on it, a tight one near it,
    # 0 (the default) leaves the lens to the correspondences.
    px1, px2, *_ = two_views(cam, 300, R_TRUE, T_TRUE, seed=5, noise=1.0, outliers=0.3)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov + 3.0)
    fov = {(s, c): cvomni.findOmniEssential(px1, px2, prior, threshold=3.0, seed=2, fovPriorSigma=s,
                                            fovPriorCheck=c)[1].fov
           for s, c in ((0.0, 3.0), (0.05, 0.0), (0.05, 3.0), (-1.0, 3.0))}
    assert abs(fov[0.0, 3.0] - prior.fov) > 1.0, fov  # the correspondences alone say about 184.7
    assert abs(fov[0.05, 0.0] - prior.fov) < 0.2, fov  # untested, the tight prior holds the lens 3 degrees off
    # tested against the correspondences (fovPriorCheck=3), it is kept: they hardly tell 186 from their own 184.7
    assert abs(fov[0.05, 3.0] - prior.fov) < 0.2, fov
    assert abs(fov[-1.0, 3.0] - prior.fov) < 1e-9, fov
    # 12 degrees off, the prior contradicts them and is dropped: the lens is the correspondences' own
    far = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov + 12.0)
    checked = cvomni.findOmniEssential(px1, px2, far, threshold=3.0, seed=2, fovPriorSigma=1.0,
                                       fovPriorCheck=3.0)[1].fov
    unchecked = cvomni.findOmniEssential(px1, px2, far, threshold=3.0, seed=2, fovPriorSigma=1.0,
                                         fovPriorCheck=0.0)[1].fov
    assert abs(checked - fov[0.0, 3.0]) < 0.1 and abs(unchecked - cam.fov) > 5.0, (checked, unchecked)
    assert cvomni.OmniEssentialParams().fovPriorSigma == 0.0
    assert cvomni.OmniEssentialParams().fovPriorCheck == 0.0  # off by default for two views


def test_seed_reproducible_and_float32(cam):
    px1, px2, *_ = two_views(cam, 100, R_TRUE, T_TRUE, seed=6, noise=0.3, outliers=0.2)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    E1, c1, m1 = cvomni.findOmniEssential(px1, px2, prior, seed=9)
    E2, c2, m2 = cvomni.findOmniEssential(px1, px2, prior, seed=9)
    np.testing.assert_array_equal(E1, E2)
    np.testing.assert_array_equal(m1, m2)
    assert c1 == c2
    E3, c3, _ = cvomni.findOmniEssential(px1.astype(np.float32).reshape(-1, 1, 2), px2.astype(np.float32), prior,
                                         seed=9)
    assert abs(c3.a - c1.a) < 1e-3 * c1.a


@pytest.mark.parametrize("method", ["LMEDS", "LEAST_SQUARES"])
def test_other_methods(cam, method):
    outliers = 0.25 if method == "LMEDS" else 0.0
    px1, px2, _, _, inlier = two_views(cam, 150, R_TRUE, T_TRUE, seed=8, noise=0.2, outliers=outliers)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    E, est, mask = cvomni.findOmniEssential(px1, px2, prior, method=getattr(cvomni, method), seed=3)
    _, R, _, _ = cvomni.recoverOmniPose(E, px1, px2, est, mask=mask)
    assert rotation_angle_deg(R, R_TRUE) < 1.0


def test_match_scores_follow_prosac(cam):
    px1, px2, _, _, inlier = two_views(cam, 200, R_TRUE, T_TRUE, seed=10, noise=0.3, outliers=0.4)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    scores = np.where(inlier, 1.0, 0.0) + np.random.default_rng(1).uniform(0, 0.5, 200)
    E, est, mask = cvomni.findOmniEssential(px1, px2, prior, threshold=1.5, seed=4, matchScores=scores)
    m = mask.astype(bool)
    assert (m & inlier).sum() / m.sum() > 0.97 and (m & inlier).sum() / inlier.sum() > 0.8
    _, R, _, _ = cvomni.recoverOmniPose(E, px1, px2, est, mask=mask)
    assert rotation_angle_deg(R, R_TRUE) < 0.5
    with pytest.raises(ValueError, match=r"matchScores must have one score per correspondence \(got 5 for 200"):
        cvomni.findOmniEssential(px1, px2, prior, matchScores=np.ones(5))
    with pytest.raises(ValueError, match=r"matchScores must have shape \(N,\)"):
        cvomni.findOmniEssential(px1, px2, prior, matchScores=np.ones((200, 2)))


def test_no_model_gives_none(cam):
    # unrelated points and a tiny threshold: no model, E is None (cv2's convention for an empty Mat)
    rng = np.random.default_rng(0)
    prior = cvomni.OmniCamera.fromViewField(center=(500.0, 500.0), radius=480.0, fov=183.0)
    p1, p2 = rng.uniform(100, 900, (40, 2)), rng.uniform(100, 900, (40, 2))
    E, est, mask = cvomni.findOmniEssential(p1, p2, prior, threshold=0.1)
    assert E is None and not mask.any() and mask.shape == (40,) and est == prior


def test_params_class_lists_the_defaults():
    p = cvomni.OmniEssentialParams()
    assert (p.seed, p.pretest9, p.refine, p.localOptimization, list(p.matchScores)) == (0, True, True, True, [])
    assert repr(p).startswith("OmniEssentialParams(seed=0")


def test_concurrent_calls_give_the_single_thread_results(cam):
    # the GIL is released inside findOmniEssential: concurrent calls must not interfere
    from concurrent.futures import ThreadPoolExecutor

    data = [two_views(cam, 120, R_TRUE, T_TRUE, seed=20 + k, noise=0.3, outliers=0.2) for k in range(4)]
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)

    def run(d):
        return cvomni.findOmniEssential(d[0], d[1], prior, seed=5)

    serial = [run(d) for d in data]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(run, data))
    for (E1, c1, m1), (E2, c2, m2) in zip(serial, parallel):
        np.testing.assert_array_equal(E1, E2)
        np.testing.assert_array_equal(m1, m2)
        assert c1 == c2
