"""The shared option structs (RobustOptions, RefineOptions, OmniEssentialParams, BundleOptions): the same result as the
keyword arguments they stand for, in every function that takes them, and clear errors where the two disagree.
Synthetic data made here with numpy and cvomni.OmniCamera only (fixed seeds)."""

import numpy as np
import pytest

import cvomni
from omni_synthetic import rotation, two_views
from test_sequence import _sequence as _room_sequence


def _camera():
    return cvomni.OmniCamera.fromFieldOfView(center=(512.0, 512.0), radius=480.0, fov=183.0, b=-0.15 / 0.48**2)


def _pair(seed=3):
    cam = _camera()
    R = rotation([0.2, 1.0, 0.1], 12.0)
    p1, p2, _, _, inl = two_views(cam, 300, R, [0.9, 0.1, 0.3], seed=seed, noise=0.5, outliers=0.2)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    return cam, prior, p1, p2, inl


def _same_estimate(a, b):
    (E1, c1, m1), (E2, c2, m2) = a[:3], b[:3]
    assert E1 is not None and E2 is not None
    np.testing.assert_array_equal(E1, E2)
    assert (c1.a, c1.b) == (c2.a, c2.b)
    np.testing.assert_array_equal(m1, m2)


def test_defaults_are_the_keyword_defaults():
    r = cvomni.RobustOptions()
    assert (r.method, r.threshold, r.confidence, r.maxIterations, r.seed) == (cvomni.OMNI_RANSAC, 0.0, 0.999, 10000, 0)
    f = cvomni.RefineOptions()
    assert (f.refine, f.localOptimization, f.fovPriorSigma, f.fovPriorCheck) == (True, True, 0.0, 0.0)
    p = cvomni.OmniEssentialParams()
    assert isinstance(p, cvomni.RefineOptions)
    assert (p.seed, p.pretest9, p.relinearizeIters, p.fovTolerance) == (0, True, 5, 0.25)
    b = cvomni.BundleOptions()
    assert (b.loss, b.threshold, b.maxIterations, b.minTrackLength, b.fovPriorCheck) == (cvomni.BA_LOSS_HUBER, 3.0, 100, 3, 3.0)
    # threshold None is THRESHOLD_AUTO, in the constructor and the field
    assert cvomni.RobustOptions(threshold=None).threshold == cvomni.THRESHOLD_AUTO
    r.threshold = 2.5
    r.threshold = None
    assert r.threshold == cvomni.THRESHOLD_AUTO


def test_robust_options_validate_names_the_field():
    with pytest.raises(ValueError, match=r"RobustOptions.confidence \(prob\) must be in"):
        cvomni.RobustOptions(confidence=1.0)
    with pytest.raises(ValueError, match=r"RobustOptions.maxIterations \(maxIters\) must be >= 1"):
        cvomni.RobustOptions(maxIterations=0)
    with pytest.raises(ValueError, match="RobustOptions.threshold must be a positive"):
        cvomni.RobustOptions(threshold=float("nan"))
    with pytest.raises(ValueError, match="RobustOptions.method must be"):
        cvomni.RobustOptions(method=3)
    r = cvomni.RobustOptions()
    r.confidence = -1
    with pytest.raises(ValueError, match="RobustOptions.confidence"):
        r.validate()


def test_find_omni_essential_objects_equal_keywords():
    _, prior, p1, p2, _ = _pair()
    kw = cvomni.findOmniEssential(p1, p2, prior, threshold=1.5, seed=7, maxIters=2000, prob=0.99, fovPriorSigma=2.0,
                                  return_info=True)
    obj = cvomni.findOmniEssential(p1, p2, prior, robust=cvomni.RobustOptions(threshold=1.5, seed=7, maxIterations=2000,
                                                                              confidence=0.99),
                                   params=cvomni.RefineOptions(fovPriorSigma=2.0), return_info=True)
    _same_estimate(kw, obj)
    assert kw[3].threshold == obj[3].threshold == 1.5
    # an OmniEssentialParams carries the stages too, and its seed when robust is not given
    kw = cvomni.findOmniEssential(p1, p2, prior, seed=5, pretest9=False, refine=False)
    obj = cvomni.findOmniEssential(p1, p2, prior, params=cvomni.OmniEssentialParams(seed=5, pretest9=False, refine=False))
    _same_estimate(kw, obj)
    # robust.seed wins over params.seed
    a = cvomni.findOmniEssential(p1, p2, prior, robust=cvomni.RobustOptions(seed=5),
                                 params=cvomni.OmniEssentialParams(seed=9, refine=False))
    b = cvomni.findOmniEssential(p1, p2, prior, seed=5, refine=False)
    _same_estimate(a, b)


def test_a_keyword_given_with_its_object_must_keep_its_default():
    _, prior, p1, p2, _ = _pair()
    with pytest.raises(ValueError, match=r"findOmniEssential: prob=0\.99 and robust= were both given: set "
                                         r"robust\.confidence"):
        cvomni.findOmniEssential(p1, p2, prior, prob=0.99, robust=cvomni.RobustOptions())
    with pytest.raises(ValueError, match=r"threshold=1\.0 and robust= .*robust\.threshold"):
        cvomni.findOmniEssential(p1, p2, prior, threshold=1.0, robust=cvomni.RobustOptions())
    with pytest.raises(ValueError, match=r"fovPriorSigma=2\.0 and params= .*params\.fovPriorSigma"):
        cvomni.findOmniEssential(p1, p2, prior, fovPriorSigma=2.0, params=cvomni.RefineOptions())
    # a keyword at its default is no conflict
    cvomni.findOmniEssential(p1, p2, prior, prob=0.999, robust=cvomni.RobustOptions(seed=1))
    with pytest.raises(TypeError, match="robust must be a RobustOptions or None"):
        cvomni.findOmniEssential(p1, p2, prior, robust={"threshold": 1.0})
    with pytest.raises(TypeError, match="params must be a OmniEssentialParams or None"):
        cvomni.findOmniEssential(p1, p2, prior, params=cvomni.RobustOptions())
    # an out-of-range field of the object is named
    r = cvomni.RobustOptions()
    r.maxIterations = 0
    with pytest.raises(ValueError, match="RobustOptions.maxIterations"):
        cvomni.findOmniEssential(p1, p2, prior, robust=r)


def test_find_essential_with_lens_takes_robust_options():
    cam, _, p1, p2, _ = _pair()
    kw = cvomni.findEssentialWithLens(p1, p2, cam, threshold=1.5, seed=4)
    obj = cvomni.findEssentialWithLens(p1, p2, cam, robust=cvomni.RobustOptions(threshold=1.5, seed=4))
    np.testing.assert_array_equal(kw[0], obj[0])
    np.testing.assert_array_equal(kw[1], obj[1])
    with pytest.raises(ValueError, match="RobustOptions.threshold must be given"):
        cvomni.findEssentialWithLens(p1, p2, cam, robust=cvomni.RobustOptions())
    with pytest.raises(ValueError, match="must be OMNI_RANSAC or OMNI_LEAST_SQUARES"):
        cvomni.findEssentialWithLens(p1, p2, cam, robust=cvomni.RobustOptions(threshold=1.0, method=cvomni.OMNI_LMEDS))


def _sequence_points(seed=2):
    cam = _camera()
    P1, P2 = [], []
    for k in range(3):
        R = rotation([0.1, 1.0, 0.2 * k], 8.0 + 2 * k)
        a, b, _, _, _ = two_views(cam, 200, R, [1.0, 0.2 * k, 0.3], seed=seed + k, noise=0.3, outliers=0.1)
        P1.append(a)
        P2.append(b)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    return prior, P1, P2


def test_calibrate_sequence_objects_equal_keywords():
    prior, P1, P2 = _sequence_points()
    pf = np.array([[0, 1], [2, 3], [4, 5]], np.int32)
    kw = cvomni.calibrateSequence(P1, P2, prior, pairFrames=pf, threshold=1.2, seed=3, maxIters=3000, fovPriorSigma=1.0)
    obj = cvomni.calibrateSequence(P1, P2, prior, pairFrames=pf,
                                   robust=cvomni.RobustOptions(threshold=1.2, seed=3, maxIterations=3000),
                                   params=cvomni.RefineOptions(fovPriorSigma=1.0))
    assert (kw.camera.a, kw.camera.b) == (obj.camera.a, obj.camera.b)
    for x, y in zip(kw.pairs, obj.pairs):
        np.testing.assert_array_equal(x.E, y.E)
    assert kw.threshold == obj.threshold == 1.2
    with pytest.raises(ValueError, match="SequenceParams.robust.method must be OMNI_RANSAC"):
        cvomni.calibrateSequence(P1, P2, prior, pairFrames=pf, robust=cvomni.RobustOptions(method=cvomni.OMNI_LMEDS))
    with pytest.raises(ValueError, match=r"calibrateSequence: refine=False and params= "):
        cvomni.calibrateSequence(P1, P2, prior, pairFrames=pf, refine=False, params=cvomni.RefineOptions())


def test_bundle_adjust_sequence_takes_bundle_options():
    cam, _, _, p1, p2, _ = _room_sequence(frames=4, sigma=0.3, seed=1)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    seq = cvomni.calibrateSequence(p1, p2, prior, threshold=1.0)
    kw = cvomni.bundleAdjustSequence(p1, p2, seq, threshold=2.0, maxIterations=20, fovPrior=183.0, fovPriorSigma=1.0)
    obj = cvomni.bundleAdjustSequence(p1, p2, seq, options=cvomni.BundleOptions(threshold=2.0, maxIterations=20,
                                                                               fovPrior=183.0, fovPriorSigma=1.0))
    assert (kw.camera.a, kw.camera.b, kw.finalRms) == (obj.camera.a, obj.camera.b, obj.finalRms)
    with pytest.raises(ValueError, match=r"bundleAdjustSequence: threshold=2\.0 and options= .*options\.threshold"):
        cvomni.bundleAdjustSequence(p1, p2, seq, threshold=2.0, options=cvomni.BundleOptions())


def test_calibrate_rig_checks_its_objects_before_the_work():
    cam = _camera()
    pairs = [(0, 0, 0, 1, np.zeros((20, 2)), np.zeros((20, 2)))]
    with pytest.raises(ValueError, match=r"calibrateRig: seed=4 and robust= .*robust\.seed"):
        cvomni.calibrateRig([cam], pairs, seed=4, robust=cvomni.RobustOptions())
    with pytest.raises(ValueError, match=r"calibrateRig: threshold=2\.0 and bundle= .*bundle\.threshold"):
        cvomni.calibrateRig([cam], pairs, threshold=2.0, bundle=cvomni.BundleOptions())
    with pytest.raises(TypeError, match="bundle must be a BundleOptions or None"):
        cvomni.calibrateRig([cam], pairs, bundle=cvomni.RefineOptions())
    with pytest.raises(ValueError, match="RigCalibrationParams.robust.method must be OMNI_RANSAC"):
        cvomni.calibrateRig([cam, cam], pairs, robust=cvomni.RobustOptions(method=cvomni.OMNI_LEAST_SQUARES))


def test_calibrate_images_takes_robust_options(tmp_path):
    with pytest.raises(ValueError, match=r"calibrateImages: seed=2 and robust= .*robust\.seed"):
        cvomni.calibrateImages(tmp_path, 183.0, seed=2, robust=cvomni.RobustOptions())
    with pytest.raises(ValueError, match="robust.method must be OMNI_RANSAC"):
        cvomni.calibrateImages(tmp_path, 183.0, robust=cvomni.RobustOptions(method=cvomni.OMNI_LMEDS))
    with pytest.raises(ValueError, match=r"calibrateRigImages: threshold=1\.0 and robust="):
        cvomni.calibrateRigImages(tmp_path, 183.0, threshold=1.0, robust=cvomni.RobustOptions())
