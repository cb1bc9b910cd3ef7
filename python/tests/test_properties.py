"""Property tests (hypothesis) of the Python API: any input reaches a clear exception or a valid result.

1. Arrays of any shape, dtype, memory order and value (NaN, inf, huge, empty, non-contiguous, Fortran order,
   integer, bool, complex, object, strings) given to every array-taking function raise ValueError/TypeError or
   return a result that keeps the documented contract; never a crash, a hang or a silent NaN.
2. pixel -> ray -> pixel round trips for random valid cameras (division model with b, scale, elliptic affine).
3. findOmniEssential is invariant to permuting the correspondences, exactly: it sorts them into a canonical order
   (match score, then coordinates) before sampling, so a permutation gives the same bits of E, a, b and the
   permuted mask.

Examples are derandomized (a fixed sequence), so CI runs are reproducible.
"""

import math

import numpy as np
import pytest

import cvomni
from omni_synthetic import rotation, two_views

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

PROPS = settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
CLEAR = (ValueError, TypeError)

CAM = cvomni.OmniCamera.fromFieldOfView(center=(320.0, 240.0), radius=230.0, fov=190.0, b=-1.0)

# ---------------------------------------------------------------------------------------------------------------
# 1. Any array.

SPECIAL = [0.0, -0.0, 1.0, -1.0, 1e-300, 1e300, np.inf, -np.inf, np.nan, 320.0, 240.0, 5e-324]
DTYPES = st.sampled_from([np.float64, np.float32, np.float16, np.int8, np.uint8, np.int32, np.int64, np.uint16,
                          np.bool_, np.complex128])
SHAPES = st.one_of(
    hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=5),
    st.sampled_from([(0, 2), (1, 2), (9, 2), (20, 2), (20, 1, 2), (1, 20, 2), (2, 20), (20, 3), (20, 1, 3),
                     (3, 3), (20, 2, 1)]),
)


@st.composite
def any_array(draw, shapes=SHAPES):
    dtype = draw(DTYPES)
    shape = draw(shapes)
    if np.dtype(dtype).kind == "f":
        elements = st.one_of(st.sampled_from(SPECIAL), st.floats(-2000, 2000, width=16 if dtype == np.float16 else 64))
        with np.errstate(over="ignore"):  # 1e300 -> inf in float16/32 is one more special value
            a = draw(hnp.arrays(np.float64, shape, elements=elements)).astype(dtype)
    elif np.dtype(dtype).kind == "c":
        a = draw(hnp.arrays(np.complex128, shape, elements=st.one_of(st.complex_numbers(max_magnitude=1e3), st.just(complex(np.nan, 1.0)))))
    else:
        a = draw(hnp.arrays(dtype, shape))
    layout = draw(st.sampled_from(["C", "F", "strided", "readonly", "list"]))
    if layout == "F":
        a = np.asfortranarray(a)
    elif layout == "strided" and a.ndim >= 1 and a.shape[0] > 0:
        a = np.repeat(a, 2, axis=0)[::2]  # same values, non-contiguous
    elif layout == "readonly":
        a = a.copy()
        a.flags.writeable = False
    elif layout == "list":
        return a.tolist()
    return a


WEIRD = st.one_of(any_array(), st.sampled_from([None, "points", object(), [[1, 2], [3]], 3.5, [], {}]))


def check_points(out, n, cols):
    assert isinstance(out, np.ndarray) and out.shape == (n, cols) and out.dtype == np.float64


@PROPS
@given(WEIRD)
def test_pixelsToRays_any_array(points):
    try:
        rays, mask = CAM.pixelsToRays(points, return_mask=True)
    except CLEAR:
        return
    n = rays.shape[0]
    check_points(rays, n, 3)
    assert mask.shape[0] == n and set(np.unique(mask)) <= {0, 1}
    assert np.all(np.isfinite(rays))
    ok = mask.ravel().astype(bool)
    np.testing.assert_allclose(np.linalg.norm(rays[ok], axis=1), 1.0, atol=1e-12)
    assert np.all(rays[~ok] == 0)


@PROPS
@given(WEIRD)
def test_raysToPixels_any_array(rays):
    try:
        px, mask = CAM.raysToPixels(rays, return_mask=True)
    except CLEAR:
        return
    n = px.shape[0]
    check_points(px, n, 2)
    assert np.all(np.isfinite(px))
    ok = mask.ravel().astype(bool)
    assert np.all(px[~ok] == -1)


@PROPS
@given(WEIRD, WEIRD, st.sampled_from([cvomni.OMNI_RANSAC, cvomni.OMNI_LMEDS, cvomni.OMNI_LEAST_SQUARES, 3, -1]),
       st.sampled_from([1.0, 0.0, -1.0, math.nan, math.inf, 1e-12]))
def test_findOmniEssential_any_arrays(p1, p2, method, threshold):
    prior = cvomni.OmniCamera.fromViewField(center=CAM.center, radius=CAM.radius, fov=CAM.fov)
    try:
        E, cam, mask = cvomni.findOmniEssential(p1, p2, prior, method=method, threshold=threshold, maxIters=50)
    except CLEAR:
        return
    n = len(np.asarray(p1).reshape(-1, 2))
    assert mask.shape[0] == n
    if E is None:
        assert not mask.any()
    else:
        assert E.shape == (3, 3) and np.all(np.isfinite(E))
        assert math.isfinite(cam.a) and math.isfinite(cam.b)
        cam.validate()


@PROPS
@given(any_array(st.sampled_from([(3, 3), (2, 2), (0, 0), (3, 2), (1, 1), (3,), (3, 3, 1)])), st.integers(0, 2))
def test_polyeig_any_matrix(A, which):
    good = np.eye(3)
    args = [good, 2 * good, good]
    args[which] = A
    try:
        lam, V = cvomni.polyeig(*args)
    except CLEAR:
        return
    n = np.asarray(A).shape[0]
    assert lam.shape == (2 * n,) and V.shape == (n, 2 * n)
    assert not np.any(np.isnan(lam))
    assert np.all(np.isfinite(V))


@PROPS
@given(WEIRD, WEIRD, st.one_of(any_array(st.just((3, 3))), st.just(np.diag([1.0, 1.0, 0.0]))))
def test_omniEpipolarError_any_arrays(r1, r2, E):
    try:
        err = cvomni.omniEpipolarError(r1, r2, E)
    except CLEAR:
        return
    err = np.asarray(err).ravel()
    assert np.all(np.isfinite(err)) and np.all(err >= -1e-12)


@PROPS
@given(st.one_of(any_array(st.just((3, 3))), WEIRD), WEIRD, WEIRD, st.one_of(st.none(), WEIRD))
def test_recoverOmniPose_any_arrays(E, p1, p2, mask):
    try:
        n, R, t, m = cvomni.recoverOmniPose(E, p1, p2, CAM, mask=mask)
    except CLEAR:
        return
    assert 0 <= n
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
    assert abs(np.linalg.norm(t) - 1) < 1e-9


IMAGE_SHAPES = st.sampled_from([(0, 0), (1, 1), (8, 8), (24, 32), (24, 32, 1), (24, 32, 3), (24, 32, 4), (24, 32, 2),
                                (24, 32, 5), (3, 24, 32), (2, 2, 2, 2), (64,)])


@PROPS
@given(any_array(IMAGE_SHAPES), st.sampled_from([cvomni.UNDISTORT_PERSPECTIVE, cvomni.UNDISTORT_EQUIRECTANGULAR, cvomni.UNDISTORT_CUBEMAP, 7]),
       st.sampled_from([(16, 12), (0, 0), (-1, 5), (12, 9)]))
def test_undistortImage_any_image(image, mode, size):
    try:
        out = cvomni.undistortImage(image, CAM, mode, size, fov=90.0)
    except CLEAR:
        return
    # the input's dtype, also those cv::remap cannot interpolate (bool, int8, int32, int64, ...); a list is float64
    assert out.dtype == (np.float64 if isinstance(image, list) else np.asarray(image).dtype)
    assert out.shape[:2] == (size[1], size[0])


SMALL_CAM = cvomni.OmniCamera.fromFieldOfView(center=(10.0, 8.0), radius=7.5, fov=183.0, b=-0.5)


@PROPS
@given(st.sampled_from([np.bool_, np.int8, np.uint8, np.int16, np.int32, np.uint32, np.int64, np.uint64]),
       st.sampled_from([1, 3, 4]), st.sampled_from([0, 1, 2, 4]), st.integers(0, 2**32 - 1))
def test_undistortImage_keeps_the_dtype_and_the_values(dtype, channels, interpolation, seed):
    """Any integer or bool image comes back in its dtype, with the values of the same image interpolated in
    float64, rounded and clipped to the dtype's range (exact for INTER_NEAREST, within 1 otherwise: remap rounds
    at float precision)."""
    rng = np.random.default_rng(seed)
    info = np.iinfo(np.int32) if dtype in (np.uint32, np.int64, np.uint64) else None  # values must fit int32
    if dtype == np.bool_:
        img = rng.integers(0, 2, (16, 20, channels)).astype(bool)
    else:
        lo, hi = np.iinfo(dtype).min, np.iinfo(dtype).max
        if info is not None:
            lo, hi = max(lo, info.min), min(hi, info.max)
        img = rng.integers(lo, hi, (16, 20, channels), endpoint=True, dtype=np.int64).astype(dtype)
    if channels == 1:
        img = img[:, :, 0]
    args = dict(camera=SMALL_CAM, mode=cvomni.UNDISTORT_PERSPECTIVE, size=(12, 9), fov=100.0, interpolation=interpolation)
    out = cvomni.undistortImage(img, **args)
    assert out.dtype == img.dtype and out.shape == (9, 12) + img.shape[2:]
    ref = cvomni.undistortImage(img.astype(np.float64), **args)
    if dtype == np.bool_:
        expected = np.rint(ref) >= 1
        diff = (out != expected) & (np.abs(ref - 0.5) > 1e-6)  # at exactly 0.5 either rounding is right
        assert not diff.any()
        return
    lo, hi = np.iinfo(dtype).min, np.iinfo(dtype).max
    expected = np.clip(np.rint(ref), max(lo, -2**31), min(hi, 2**31 - 1))
    err = np.abs(out.astype(np.float64) - expected)
    assert err.max() <= (0 if interpolation == 0 else 1), (err.max(), dtype, interpolation)


@PROPS
@given(any_array(IMAGE_SHAPES))
def test_detectViewField_any_image(image):
    try:
        res = cvomni.detectViewField(image)
    except CLEAR:
        return
    center, radius = res[0], res[1]
    assert np.all(np.isfinite(center)) and math.isfinite(radius) and radius > 0


# ---------------------------------------------------------------------------------------------------------------
# 2. Round trips for random valid cameras.

@st.composite
def valid_camera(draw):
    radius = draw(st.floats(20.0, 3000.0))
    fov = draw(st.floats(20.0, 340.0))
    scale = draw(st.sampled_from([1000.0, radius, 250.0]))
    R = radius / scale
    # b R^2 in a range where theta(r) stays increasing over the view field (the constructor checks it)
    bR2 = draw(st.floats(-0.9, 0.9))
    center = (draw(st.floats(-500.0, 5000.0)), draw(st.floats(-500.0, 5000.0)))
    try:
        cam = cvomni.OmniCamera.fromFieldOfView(center=center, radius=radius, fov=fov, b=bR2 / R**2, scale=scale)
    except ValueError:
        hypothesis.assume(False)
    if draw(st.booleans()):  # an elliptic view field: A symmetric positive definite, det A = 1
        s = draw(st.floats(0.8, 1.25))
        phi = draw(st.floats(0, math.pi))
        Q = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
        cam.affine = Q @ np.diag([s, 1 / s]) @ Q.T
    return cam


@PROPS
@given(valid_camera(), st.integers(0, 2**32 - 1), st.sampled_from([np.float64, np.float32]))
def test_pixel_ray_pixel_round_trip(cam, seed, dtype):
    rng = np.random.default_rng(seed)
    n = 200
    rr = cam.radius * np.sqrt(rng.uniform(0, 1, n))
    rr[:4] = [0.0, cam.radius, cam.radius * 0.5, 1e-9]
    ph = rng.uniform(0, 2 * np.pi, n)
    # points of the circle |A (u - c)| <= radius
    Ainv = np.linalg.inv(np.asarray(cam.affine))
    px = np.asarray(cam.center) + (np.stack([rr * np.cos(ph), rr * np.sin(ph)], axis=1) @ Ainv.T)
    px = px.astype(dtype)
    rays, m1 = cam.pixelsToRays(px, return_mask=True)
    assert m1.all()
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0, atol=1e-12)
    # the angle to the axis grows with the distance from the centre and reaches fov / 2 at the rim
    theta = np.arccos(np.clip(rays[:, 2], -1, 1))
    if dtype == np.float64:  # float32 moves the rim point off the rim
        assert abs(theta[1] - math.radians(cam.fov) / 2) < 1e-9
    back, m2 = cam.raysToPixels(rays, return_mask=True)
    assert m2.all()
    tol = 1e-9 * max(1.0, float(np.max(np.abs(px))) / 1000)
    np.testing.assert_allclose(back, px.astype(np.float64), atol=tol, rtol=0)


# ---------------------------------------------------------------------------------------------------------------
# 3. Permutation invariance of findOmniEssential.

CAM_P = cvomni.OmniCamera.fromFieldOfView(center=(500.0, 500.0), radius=480.0, fov=200.0, b=-0.5)
PRIOR_P = cvomni.OmniCamera.fromViewField(center=CAM_P.center, radius=CAM_P.radius, fov=CAM_P.fov)
R_P = rotation([0.2, 1.0, -0.1], 12.0)
T_P = np.array([0.6, -0.1, 0.2])


def essential_distance(E1, E2):
    E1 = E1 / np.linalg.norm(E1)
    E2 = E2 / np.linalg.norm(E2)
    return min(np.linalg.norm(E1 - E2), np.linalg.norm(E1 + E2))


@settings(max_examples=8, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1), st.sampled_from([cvomni.OMNI_RANSAC, cvomni.OMNI_LMEDS, cvomni.OMNI_LEAST_SQUARES]),
       st.booleans())
def test_findOmniEssential_permutation_invariant(seed, method, scores):
    outliers = 0.0 if method == cvomni.OMNI_LEAST_SQUARES else 0.25
    px1, px2, _, _, inlier = two_views(CAM_P, 150, R_P, T_P, seed=seed % 1000, noise=0.3, outliers=outliers)
    perm = np.random.default_rng(seed).permutation(len(px1))
    # PROSAC scores with ties: the canonical order breaks them by the coordinates
    s = np.round(np.random.default_rng(seed + 1).uniform(0, 1, len(px1)), 1) if scores else None
    E1, c1, m1 = cvomni.findOmniEssential(px1, px2, PRIOR_P, method=method, seed=7, matchScores=s)
    E2, c2, m2 = cvomni.findOmniEssential(px1[perm], px2[perm], PRIOR_P, method=method, seed=7,
                                          matchScores=None if s is None else s[perm])
    assert E1 is not None and E2 is not None
    np.testing.assert_array_equal(E1, E2)
    assert c1.a == c2.a and c1.b == c2.b and c1.fov == c2.fov
    np.testing.assert_array_equal(m1[perm], m2)
    if method == cvomni.OMNI_LMEDS:
        return  # exactness only: LMEDS on 150 points with 25 % outliers is often far off (a by 20-110 %, any order)
    m1 = m1.ravel().astype(bool)
    assert abs(c1.a - CAM_P.a) < 0.05 * CAM_P.a
    if method == cvomni.OMNI_RANSAC:
        assert np.count_nonzero(m1 & ~inlier) <= 2 and np.count_nonzero(m1) >= 0.8 * np.count_nonzero(inlier)


def test_findOmniEssential_permuted_drift_case():
    # Regression: data seed 385 permuted by default_rng(42385), seed 7 ended 4.0 % off in a (fov 205 vs 200): the
    # local optimisation ran only on models beating the best optimised score, and the model near the truth never
    # did before its optimisation. Now within 0.5 %.
    px1, px2, _, _, inlier = two_views(CAM_P, 150, R_P, T_P, seed=385, noise=0.3, outliers=0.25)
    perm = np.random.default_rng(42385).permutation(len(px1))
    E, c, m = cvomni.findOmniEssential(px1[perm], px2[perm], PRIOR_P, seed=7)
    assert abs(c.a / CAM_P.a - 1) < 0.005
    assert abs(c.fov - CAM_P.fov) < 1.0
    m = m.ravel().astype(bool)
    assert np.count_nonzero(m & ~inlier[perm]) == 0


def test_findOmniEssential_same_order_same_seed_is_exact():
    # the exact part of the property: the same input and seed give bit-identical results
    px1, px2, *_ = two_views(CAM_P, 120, R_P, T_P, seed=3, noise=0.3, outliers=0.2)
    a = cvomni.findOmniEssential(px1, px2, PRIOR_P, seed=11)
    b = cvomni.findOmniEssential(px1.copy(), px2.copy(), PRIOR_P, seed=11)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[2], b[2])
    assert a[1] == b[1]
