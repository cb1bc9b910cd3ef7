"""findOmniEssential(..., lensModel=) from Python: on two views through TUM-VI's double-sphere curve (scaled to 1024 px,
195 degrees), which the division model misses by 0.6 degrees, the refinement in eucm and "auto" recover the lens well
below the division estimate's error; RefineOptions / OmniEssentialParams carry lensModel; a keyword given with params=
and bad models raise ValueError. Synthetic correspondences made here with numpy and cvomni.OmniCamera (fixed seeds)."""

import numpy as np
import pytest

import cvomni


def _rot(w):
    th = np.linalg.norm(w)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


@pytest.fixture(scope="module")
def tumvi_pair():
    cam = cvomni.OmniCamera.fromModel("ds", [316.572, 316.548, 510.422, 514.278, -0.17213, 0.59312], 1024, 1024,
                                      fov=195.0)
    rng = np.random.default_rng(4)
    R = _rot(np.radians([10.0, 20.0, -6.0]))
    t = np.array([0.4, 0.1, 0.2])
    # Points of view 1 uniform over the view field, at depths 2-8, seen by view 2 inside its view field.
    r = cam.radius * np.sqrt(rng.uniform(0, 1, 4000))
    phi = rng.uniform(0, 2 * np.pi, 4000)
    u1 = np.asarray(cam.center) + np.c_[r * np.cos(phi), r * np.sin(phi)]
    rays, ok1 = cam.pixelsToRays(u1, return_mask=True)
    X2 = (rays * rng.uniform(2, 8, (4000, 1))) @ R.T + t
    u2, ok2 = cam.raysToPixels(X2, return_mask=True)
    ok = ok1.ravel().astype(bool) & ok2.ravel().astype(bool)
    ok &= np.linalg.norm(u2 - np.asarray(cam.center), axis=1) < cam.radius - 1
    idx = np.flatnonzero(ok)[:500]
    p1 = u1[idx] + rng.normal(0, 0.5, (idx.size, 2))
    p2 = u2[idx] + rng.normal(0, 0.5, (idx.size, 2))
    m = 100  # outliers
    p1[:m] = np.asarray(cam.center) + rng.uniform(-0.65, 0.65, (m, 2)) * cam.radius
    prior = cvomni.OmniCamera.fromViewField(cam.center, cam.radius, cam.fov)
    return cam, prior, p1, p2, m


def test_a_richer_model_recovers_the_lens_the_division_model_misses(tumvi_pair):
    cam, prior, p1, p2, m = tumvi_pair
    E0, div, mask0 = cvomni.findOmniEssential(p1, p2, prior, seed=1)
    E1, eucm, mask1, info = cvomni.findOmniEssential(p1, p2, prior, seed=1, lensModel="eucm", return_info=True)
    assert div.model == "division" and eucm.model == "eucm"
    div_err = cvomni.maxRayAngleBetween(cam, div)
    eucm_err = cvomni.maxRayAngleBetween(cam, eucm)
    assert div_err > 0.4
    assert eucm_err < 0.5 * div_err
    assert E1.shape == (3, 3)
    assert info.numInliers == int(mask1.sum())
    assert mask1[m:].mean() > 0.97 and mask1[:m].mean() < 0.05
    # The same through the options object.
    E2, eucm2, mask2 = cvomni.findOmniEssential(p1, p2, prior, seed=1,
                                                params=cvomni.RefineOptions(lensModel="eucm"))
    assert list(eucm2.params) == list(eucm.params)
    np.testing.assert_array_equal(mask2, mask1)
    _, chosen, _ = cvomni.findOmniEssential(p1, p2, prior, seed=1, lensModel="auto")
    assert chosen.model != "division"
    assert cvomni.maxRayAngleBetween(cam, chosen) < 0.5 * div_err


def test_lens_model_options_and_their_errors(tumvi_pair):
    cam, prior, p1, p2, m = tumvi_pair
    o = cvomni.OmniEssentialParams(lensModel="kb")
    assert o.lensModel == "kb" and "lensModel='kb'" in repr(o)
    assert cvomni.RefineOptions().lensModel == "division"
    with pytest.raises(ValueError, match="lensModel='kb' and params= were both given"):
        cvomni.findOmniEssential(p1, p2, prior, lensModel="kb", params=cvomni.RefineOptions())
    with pytest.raises(ValueError, match='params.lensModel must be "division", "auto" or one of'):
        cvomni.findOmniEssential(p1, p2, prior, lensModel="fisheye")
    with pytest.raises(ValueError, match="needs params.refine = true"):
        cvomni.findOmniEssential(p1, p2, prior, lensModel="kb", refine=False)
    with pytest.raises(ValueError, match="SequenceParams.essential.lensModel must be"):
        cvomni.calibrateSequence([p1], [p2], prior, params=cvomni.RefineOptions(lensModel="kb"))
    with pytest.raises(ValueError, match="RigCalibrationParams.essential.lensModel must be"):
        cvomni.calibrateRig([prior], [{"points1": p1, "points2": p2, "camera1": 0, "frame1": 0, "camera2": 0,
                                       "frame2": 1}], params=cvomni.RefineOptions(lensModel="kb"))
