"""The threshold estimated from the data (findOmniEssential's default, THRESHOLD_AUTO) through Python: the keywords
threshold=None / 0 / THRESHOLD_AUTO, return_info=True and OmniEssentialInfo, an explicit threshold used as given,
refused values, and calibrateSequence's default. Fixed seeds."""

import numpy as np
import pytest

import cvomni
from omni_synthetic import rotation, two_views


def _camera():
    return cvomni.OmniCamera.fromFieldOfView(center=(640.0, 480.0), radius=480.0, fov=183.0, b=-0.15 / 0.48 ** 2)


def _pair(noise, seed=3):
    cam = _camera()
    p1, p2, _, _, inl = two_views(cam, 300, rotation([1, 2, 0.5], 15), [1, 0.2, 0.1], seed=seed, noise=noise,
                                  outliers=0.3)
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    return prior, p1, p2, inl


def _recall_precision(mask, inl):
    m = mask.astype(bool)
    return (m & inl).sum() / inl.sum(), (m & inl).sum() / max(m.sum(), 1)


def test_default_is_auto_and_keeps_the_inliers():
    prior, p1, p2, inl = _pair(2.0)
    out = cvomni.findOmniEssential(p1, p2, prior)
    assert len(out) == 3  # (E, camera, mask) unless return_info=True
    E, cam, mask = out
    for same in (None, 0.0, cvomni.THRESHOLD_AUTO):
        E2, _, m2 = cvomni.findOmniEssential(p1, p2, prior, threshold=same)
        assert np.array_equal(E, E2) and np.array_equal(mask, m2)
    recall, precision = _recall_precision(mask, inl)
    assert recall >= 0.95 and precision >= 0.99
    # Control: the old default of 1 px cuts most of the inliers at 2 px of noise.
    _, _, fixed = cvomni.findOmniEssential(p1, p2, prior, threshold=1.0)
    assert _recall_precision(fixed, inl)[0] < 0.7


def test_return_info_reports_the_noise_and_the_threshold():
    prior, p1, p2, _ = _pair(2.0)
    E, cam, mask, info = cvomni.findOmniEssential(p1, p2, prior, return_info=True)
    E0, _, m0 = cvomni.findOmniEssential(p1, p2, prior)
    assert np.array_equal(E, E0) and np.array_equal(mask, m0)
    assert isinstance(info, cvomni.OmniEssentialInfo)
    assert info.thresholdEstimated
    assert abs(info.noiseSigma / 2.0 - 1) < 0.15  # one pair: the scale scatters by about 8 % over seeds
    assert abs(info.threshold - 3 * info.noiseSigma) < 0.06 * info.threshold
    assert info.numInliers == int(mask.sum())
    assert "noiseSigma=" in repr(info)
    # An explicit threshold is used as given (and the noise still measured).
    E1, _, m1 = cvomni.findOmniEssential(p1, p2, prior, threshold=4.5)
    E2, _, m2, info2 = cvomni.findOmniEssential(p1, p2, prior, threshold=4.5, return_info=True)
    assert np.array_equal(E1, E2) and np.array_equal(m1, m2)
    assert info2.threshold == 4.5 and not info2.thresholdEstimated
    assert abs(info2.noiseSigma / 2.0 - 1) < 0.15


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), -1.0, -1e-9])
def test_bad_thresholds_are_refused(bad):
    prior, p1, p2, _ = _pair(0.5)
    with pytest.raises(ValueError, match="threshold must be a positive, finite number of pixels, or THRESHOLD_AUTO"):
        cvomni.findOmniEssential(p1, p2, prior, threshold=bad)
    with pytest.raises(TypeError):
        cvomni.findOmniEssential(p1, p2, prior, threshold="auto")


def test_sequence_default_estimates_the_noise():
    cam = _camera()
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    P1, P2 = [], []
    for k in range(3):
        p1, p2, _, _, _ = two_views(cam, 200, rotation([0.3, 1, 0.2], 10 + 5 * k), [1, 0.1, 0.3], seed=20 + k,
                                    noise=1.5, outliers=0.2)
        P1.append(p1)
        P2.append(p2)
    sc = cvomni.calibrateSequence(P1, P2, prior)
    assert abs(sc.noiseSigma - 1.5) < 0.2
    assert abs(sc.threshold - 3 * sc.noiseSigma) < 1e-9
    fixed = cvomni.calibrateSequence(P1, P2, prior, threshold=2.0)
    assert fixed.threshold == 2.0
    with pytest.raises(ValueError, match="threshold"):
        cvomni.calibrateSequence(P1, P2, prior, threshold=-2.0)
