"""Bad input from Python: a ValueError / TypeError whose message names the problem, never a crash."""

import math

import numpy as np
import pytest

import cvomni



@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(radius=0.0), r"radius must be positive and finite \(got 0\)"),
        (dict(radius=-5.0), r"radius must be positive and finite \(got -5\)"),
        (dict(radius=math.inf), r"radius must be positive and finite"),
        (dict(fov=0.0), r"fov must be in \(0, 360\) degrees \(got 0\)"),
        (dict(fov=360.0), r"fov must be in \(0, 360\) degrees \(got 360\)"),
        (dict(fov=-10.0), r"fov must be in \(0, 360\) degrees"),
        (dict(fov=math.nan), r"fov must be in \(0, 360\) degrees \(got nan\)"),
        (dict(a=0.0), r"a must be positive and finite"),
        (dict(a=math.nan), r"a must be positive and finite"),
        (dict(b=math.inf), r"b must be finite"),
        (dict(b=5.0), r"b = 5 makes theta\(r\) non-monotonic"),
        (dict(scale=0.0), r"scale must be positive and finite"),
        (dict(center=(math.nan, 1.0)), r"center must be finite"),
        # Numbers no lens has, on which the model's arithmetic overflowed or lost its precision (found by
        # fuzz_camera): they are refused, not computed with.
        (dict(center=(-7.9e307, 1.0)), r"center \(-7.9e\+307, 1\) must lie within 2\^31 px"),
        (dict(radius=9.7e307, scale=9.7e307), r"radius 9.7e\+307 px must be below 2\^31 px"),
        (dict(radius=1e9, scale=1e-3, a=1e-12), r"radius / scale = 1e\+12 must be in \[1e-6, 1e6\]"),
        (dict(radius=1e-4, scale=1e3), r"radius / scale = 1e-07 must be in \[1e-6, 1e6\]"),
        (dict(a=1e-301), r"the lens a = 1e-301, b = 0 sees only 5e-302 rad at the view field's radius"),
        (dict(a=1e308), r"the lens a = 1e\+308, b = 0 reaches theta = 5e\+307 rad at the view field's radius, past pi"),
    ],
)
def test_bad_camera_parameters(kwargs, message):
    args = dict(a=1.5, b=0.0, center=(100.0, 100.0), radius=500.0, fov=180.0, scale=1000.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        cvomni.OmniCamera(**args)


@pytest.mark.parametrize("radius, fov, message", [
    (0.0, 183.0, r"radius must be positive"),
    (-1.0, 183.0, r"radius must be positive"),
    (400.0, 0.0, r"fov must be in \(0, 360\)"),
    (400.0, 400.0, r"fov must be in \(0, 360\)"),
])
def test_bad_view_field(radius, fov, message):
    with pytest.raises(ValueError, match=message):
        cvomni.OmniCamera.fromViewField(center=(0.0, 0.0), radius=radius, fov=fov)


def test_error_text_is_opencvs_message_only():
    with pytest.raises(ValueError) as info:
        cvomni.OmniCamera.fromViewField((0.0, 0.0), -1.0, 183.0)
    text = str(info.value)
    assert text == "radius must be positive and finite (got -1)"
    assert "OpenCV(" not in text and "error:" not in text


def test_bad_center():
    with pytest.raises(ValueError, match=r"center must have shape \(N, 2\)"):
        cvomni.OmniCamera.fromViewField((1.0, 2.0, 3.0), 100.0, 183.0)
    with pytest.raises(ValueError, match=r"center must be one point"):
        cvomni.OmniCamera.fromViewField([[1.0, 2.0], [3.0, 4.0]], 100.0, 183.0)
    with pytest.raises(TypeError, match=r"center must be"):
        cvomni.OmniCamera.fromViewField(None, 100.0, 183.0)


@pytest.fixture
def cam():
    return cvomni.OmniCamera.fromViewField(center=(500.0, 500.0), radius=480.0, fov=183.0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_points(cam, bad):
    pts = np.array([[10.0, 20.0], [bad, 3.0]])
    with pytest.raises(ValueError, match=r"points contains NaN or infinite values"):
        cam.pixelsToRays(pts)
    with pytest.raises(ValueError, match=r"rays contains NaN or infinite values"):
        cam.raysToPixels(np.array([[0.0, 0.0, 1.0], [bad, 0.0, 1.0]]))


@pytest.mark.parametrize("shape", [(5, 3), (5,), (5, 2, 2), (2, 5), (5, 1, 3), (0,), (3, 2, 1, 2)])
def test_wrong_point_shapes(cam, shape):
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\) or \(N, 1, 2\) \(got shape"):
        cam.pixelsToRays(np.ones(shape))


def test_wrong_ray_shapes(cam):
    with pytest.raises(ValueError, match=r"rays must have shape \(N, 3\) or \(N, 1, 3\) \(got shape \(4, 2\)\)"):
        cam.raysToPixels(np.ones((4, 2)))


@pytest.mark.parametrize("dtype", [np.int32, np.int64, np.uint8, np.complex128, np.float16, bool, object])
def test_wrong_point_dtypes(cam, dtype):
    pts = np.ones((4, 2)).astype(dtype)
    with pytest.raises(TypeError, match=r"points must be a float32 or float64 array \(got dtype"):
        cam.pixelsToRays(pts)


def test_non_numeric_points(cam):
    with pytest.raises(TypeError, match=r"points must be"):
        cam.pixelsToRays([["a", "b"]])
    with pytest.raises(TypeError, match=r"points must be an array, got None"):
        cam.pixelsToRays(None)


def test_non_native_byte_order(cam):
    with pytest.raises(TypeError, match=r"native byte order"):
        cam.pixelsToRays(np.ones((3, 2), dtype=">f8"))


def test_theta_rejects_non_finite(cam):
    with pytest.raises(ValueError, match=r"r must be finite \(got nan\)"):
        cam.theta(math.nan)
    with pytest.raises(ValueError, match=r"theta must be finite"):
        cam.radiusOf(np.array([0.1, math.inf]))


def synthetic_pair(n=40, seed=0):
    cam = cvomni.OmniCamera.fromViewField(center=(500.0, 500.0), radius=480.0, fov=183.0)
    rng = np.random.default_rng(seed)
    px1 = rng.uniform(100, 900, size=(n, 2))
    return cam, px1, px1 + rng.normal(0, 1, size=(n, 2))


@pytest.mark.parametrize("n", [0, 5, 8])
def test_too_few_points(n):
    cam, p1, p2 = synthetic_pair(n)
    with pytest.raises(ValueError, match=r"(?i)points|correspondences"):
        cvomni.findOmniEssential(p1, p2, cam)


def test_mismatched_lengths():
    cam, p1, p2 = synthetic_pair(40)
    with pytest.raises(ValueError, match=r"points1|points2|same number"):
        cvomni.findOmniEssential(p1, p2[:30], cam)


def test_estimator_non_finite_and_dtypes():
    cam, p1, p2 = synthetic_pair(40)
    p2[7, 1] = np.nan
    with pytest.raises(ValueError, match=r"NaN or infinite"):
        cvomni.findOmniEssential(p1, p2, cam)
    with pytest.raises(TypeError, match=r"points1 must be a float32 or float64 array"):
        cvomni.findOmniEssential(p1.astype(np.int64), p2, cam)
    with pytest.raises(ValueError, match=r"points2 must have shape"):
        cvomni.findOmniEssential(p1, p2[:, :1], cam)
    with pytest.raises(TypeError):
        cvomni.findOmniEssential(p1, p2, "not a camera")


@pytest.mark.parametrize("kwargs", [dict(prob=0.0), dict(prob=1.5), dict(threshold=float("nan")), dict(threshold=-1.0),
                                    dict(threshold=float("inf")),
                                    dict(maxIters=0), dict(method=3), dict(fovPriorSigma=float("nan")),
                                    dict(fovPriorSigma=float("inf")), dict(fovPriorSigma=1e-300),
                                    dict(fovPriorCheck=-1.0), dict(fovPriorCheck=float("nan"))])
def test_estimator_bad_parameters(kwargs):
    cam, p1, p2 = synthetic_pair(40)
    with pytest.raises(ValueError,
                       match=r"prob|threshold|maxIters|method|fovPriorSigma must be finite|too small|fovPriorCheck must"):
        cvomni.findOmniEssential(p1, p2, cam, **kwargs)


def test_recover_pose_bad_input():
    cam, p1, p2 = synthetic_pair(40)
    with pytest.raises(ValueError, match=r"E must have shape \(3, 3\)"):
        cvomni.recoverOmniPose(np.eye(4), p1, p2, cam)
    with pytest.raises(ValueError, match=r"mask must have one entry per point"):
        cvomni.recoverOmniPose(np.eye(3), p1, p2, cam, mask=np.ones(3, np.uint8))
    with pytest.raises(TypeError, match=r"mask must be a bool or integer array"):
        cvomni.recoverOmniPose(np.eye(3), p1, p2, cam, mask=np.array(["x"] * 40))


def test_polyeig_bad_input():
    a = np.eye(3)
    with pytest.raises(ValueError, match=r"A1 must have shape a 2-D array"):
        cvomni.polyeig(a, np.ones(3), a)
    with pytest.raises(ValueError):
        cvomni.polyeig(a, np.eye(2), a)
    with pytest.raises(ValueError):
        cvomni.polyeig(np.ones((2, 3)), np.ones((2, 3)), np.ones((2, 3)))
    with pytest.raises(ValueError):
        cvomni.polyeig(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)))
    bad = np.eye(3)
    bad[1, 1] = np.nan
    with pytest.raises(ValueError):
        cvomni.polyeig(a, bad, a)
    with pytest.raises(TypeError, match=r"A2 must be a float32 or float64 array"):
        cvomni.polyeig(a, a, np.eye(3, dtype=np.complex128))


def test_int64_image_error_names_the_numpy_dtype():
    img = np.zeros((64, 64, 3), np.int64)
    cam = cvomni.OmniCamera.fromViewField((32.0, 32.0), 30.0, 183.0)
    E = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 0]])
    for call in (lambda: cvomni.detectViewField(img), lambda: cvomni.matchFeatures(img, img),
                 lambda: cvomni.guidedMatchFeatures(img, img, cam, E, 0.5)):
        with pytest.raises(TypeError, match=r"must be an array of dtype uint8, uint16, float32 or float64 "
                                            r"\(got dtype int64\)") as e:
            call()
        assert "CV_32S" not in str(e.value)
    disc = np.zeros((64, 64), np.uint16)
    yy, xx = np.mgrid[0:64, 0:64]
    disc[(xx - 31.5) ** 2 + (yy - 31.5) ** 2 < 28 ** 2] = 40000
    assert abs(cvomni.detectViewField(disc)[1] - 28) < 1.5  # a control: an accepted dtype


@pytest.mark.parametrize("kwargs, message", [(dict(fov=-10.0), r"fov must be positive, or 0"),
                                             (dict(borderMode=99), r"borderMode must be BORDER_CONSTANT")])
def test_undistortion_refuses_a_negative_fov_and_an_unknown_border_mode(kwargs, message):
    cam = cvomni.OmniCamera.fromFieldOfView(np.array([32.0, 32.0]), 30, 183.0, 0.0)
    img = np.full((64, 64, 3), 100, np.uint8)
    with pytest.raises(ValueError, match=message):
        cvomni.undistortImage(img, cam, cvomni.UNDISTORT_PERSPECTIVE, (32, 32), **kwargs)
    if "fov" in kwargs:
        with pytest.raises(ValueError, match=message):
            cvomni.initUndistortMap(cam, cvomni.UNDISTORT_PERSPECTIVE, (32, 32), **kwargs)
    # Controls: the default (fov 0) and a border mode of cv2.remap are accepted.
    assert cvomni.undistortImage(img, cam, cvomni.UNDISTORT_PERSPECTIVE, (32, 32), fov=0.0).shape == (32, 32, 3)
    assert cvomni.undistortImage(img, cam, cvomni.UNDISTORT_PERSPECTIVE, (32, 32), borderMode=1).shape == (32, 32, 3)


def test_a_mask_with_nan_is_refused():
    cam, p1, p2 = synthetic_pair(40)
    mask = np.ones(40)
    mask[3] = np.nan
    with pytest.raises(ValueError, match=r"mask has NaN entries"):
        cvomni.recoverOmniPose(np.eye(3), p1, p2, cam, mask=mask)
    with pytest.raises(ValueError, match=r"mask has NaN entries"):
        cvomni.recoverOmniPose(np.eye(3), p1, p2, cam, mask=np.full(40, np.nan))
