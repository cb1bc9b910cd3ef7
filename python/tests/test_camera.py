"""cvomni.OmniCamera: the division model theta = a r / (1 + b r^2) from Python (formulas re-written here)."""

import copy
import math
import pickle

import numpy as np
import pytest

import cvomni

from omni_synthetic import disc_grid


def theta_formula(cam, r_px):
    r = np.asarray(r_px, dtype=float) / cam.scale
    return cam.a * r / (1.0 + cam.b * r * r)


def test_keywords_and_properties():
    cam = cvomni.OmniCamera(a=1.5, b=-0.1, center=(320.0, 240.0), radius=300.0, fov=150.0, scale=1000.0)
    assert (cam.a, cam.b, cam.center, cam.radius, cam.fov, cam.scale) == (1.5, -0.1, (320.0, 240.0), 300.0, 150.0, 1000.0)
    assert isinstance(cam.center, tuple)
    np.testing.assert_array_equal(cam.affine, np.eye(2))
    assert cam.affine.dtype == np.float64
    cam2 = cvomni.OmniCamera(1.5, -0.1, np.array([320.0, 240.0]), 300, 150)
    assert cam2 == cam and cam2.scale == 1000.0


def test_from_view_field_is_the_papers_start():
    cam = cvomni.OmniCamera.fromViewField(center=(600.0, 400.0), radius=450.0, fov=183.0)
    assert cam.b == 0.0
    assert cam.a == pytest.approx(math.radians(183.0 / 2) / 0.45, rel=1e-15)
    assert cam.theta(450.0) == pytest.approx(math.radians(91.5), rel=1e-14)
    assert cvomni.OmniCamera.from_view_field((600.0, 400.0), 450.0, 183.0) == cam
    cam_s = cvomni.OmniCamera.fromViewField((600.0, 400.0), 450.0, 183.0, scale=500.0)
    assert cam_s.a == pytest.approx(math.radians(91.5) / 0.9, rel=1e-15)


def test_from_field_of_view_hits_the_fov():
    for b in (-0.5, 0.0, 0.3):
        cam = cvomni.OmniCamera.fromFieldOfView(center=(0.0, 0.0), radius=800.0, fov=220.0, b=b)
        assert cam.b == b
        assert cam.theta(800.0) == pytest.approx(math.radians(110.0), rel=1e-13)
        assert cvomni.OmniCamera.from_field_of_view((0.0, 0.0), 800.0, 220.0, b) == cam


@pytest.mark.parametrize("fixture", ["cam183", "cam220"])
def test_round_trip_up_to_the_edge(request, fixture):
    cam = request.getfixturevalue(fixture)
    px = disc_grid(cam)
    rays, mask = cam.pixelsToRays(px, return_mask=True)
    assert rays.shape == (len(px), 3) and rays.dtype == np.float64
    assert mask.shape == (len(px),) and mask.dtype == np.uint8 and mask.all()
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0, atol=1e-15)
    # the ray's angle to the axis is theta(r) of the formula
    r = np.hypot(px[:, 0] - cam.center[0], px[:, 1] - cam.center[1])
    ang = np.arctan2(np.hypot(rays[:, 0], rays[:, 1]), rays[:, 2])
    np.testing.assert_allclose(ang, theta_formula(cam, r), atol=1e-13)
    # the rim is at fov / 2, and past 90 degrees the rays point backwards
    assert ang.max() == pytest.approx(math.radians(cam.fov / 2), abs=1e-12)
    assert (rays[:, 2] < 0).any()
    back, bmask = cam.raysToPixels(rays, return_mask=True)
    assert bmask.all()
    assert np.abs(back - px).max() < 1e-9


def test_azimuth_convention(cam183):
    cx, cy = cam183.center
    # (u, v) = (column, row), x right, y down
    rays = cam183.pixelsToRays(np.array([[cx + 100, cy], [cx, cy + 100], [cx, cy]]))
    assert rays[0, 0] > 0 and abs(rays[0, 1]) < 1e-15
    assert rays[1, 1] > 0 and abs(rays[1, 0]) < 1e-15
    np.testing.assert_array_equal(rays[2], [0.0, 0.0, 1.0])


def test_theta_and_radius_of_are_inverse(cam220):
    r = np.linspace(0.0, cam220.radius, 1001)
    th = cam220.theta(r)
    assert isinstance(th, np.ndarray) and th.shape == r.shape
    np.testing.assert_allclose(th, theta_formula(cam220, r), rtol=1e-15, atol=0)
    np.testing.assert_allclose(cam220.radiusOf(th), r, atol=1e-9)
    assert isinstance(cam220.theta(250.0), float)
    assert cam220.radiusOf(cam220.theta(250.0)) == pytest.approx(250.0, abs=1e-10)
    # closed form vs the inverse by bisection written here
    th0 = 1.7
    lo, hi = 0.0, cam220.radius
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if theta_formula(cam220, mid) < th0 else (lo, mid)
    assert cam220.radiusOf(th0) == pytest.approx(lo, abs=1e-9)


def test_max_theta_and_beyond_the_valid_range():
    cam = cvomni.OmniCamera.fromFieldOfView(center=(0.0, 0.0), radius=400.0, fov=160.0, b=2.0)
    rmax = cam.maxRadius()
    assert cam.maxTheta() == pytest.approx(cam.a / (2 * math.sqrt(2.0)), rel=1e-14)
    # radiusOf(maxTheta) takes sqrt of a discriminant that is 0 up to rounding: ~1e-8 relative at best
    assert rmax == pytest.approx(1000.0 / math.sqrt(2.0), rel=1e-7)
    assert cam.radiusOf(cam.maxTheta() + 0.01) < 0
    rays, mask = cam.pixelsToRays([[100.0, 0.0], [rmax * 1.01, 0.0]], return_mask=True)
    np.testing.assert_array_equal(mask, [1, 0])
    np.testing.assert_array_equal(rays[1], [0.0, 0.0, 0.0])
    px, pmask = cam.raysToPixels([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]], return_mask=True)
    np.testing.assert_array_equal(pmask, [1, 0])
    np.testing.assert_array_equal(px[1], [-1.0, -1.0])
    assert cvomni.OmniCamera.fromViewField((0.0, 0.0), 100.0, 90.0).maxTheta() == pytest.approx(math.pi)


def test_dtypes_shapes_and_layouts(cam183):
    px = disc_grid(cam183, step=40.0)
    ref = cam183.pixelsToRays(px)
    f32 = px.astype(np.float32)
    np.testing.assert_array_equal(cam183.pixelsToRays(f32), cam183.pixelsToRays(f32.astype(np.float64)))
    np.testing.assert_array_equal(cam183.pixelsToRays(px.reshape(-1, 1, 2)), ref)
    np.testing.assert_array_equal(cam183.pixelsToRays(px.reshape(1, -1, 2)), ref)
    np.testing.assert_array_equal(cam183.pixelsToRays(np.asfortranarray(px)), ref)
    wide = np.zeros((len(px), 5))
    wide[:, 1] = px[:, 0]
    wide[:, 3] = px[:, 1]
    np.testing.assert_array_equal(cam183.pixelsToRays(wide[:, 1::2]), ref)  # non-contiguous view
    np.testing.assert_array_equal(cam183.pixelsToRays(px[::-1])[::-1], ref)  # negative strides
    np.testing.assert_array_equal(cam183.pixelsToRays(px.tolist()), ref)
    np.testing.assert_array_equal(cam183.pixelsToRays(px[0]), ref[:1])  # one point
    assert cam183.pixelsToRays(np.zeros((0, 2))).shape == (0, 3)
    rays = ref.astype(np.float32)
    np.testing.assert_array_equal(cam183.raysToPixels(rays.reshape(-1, 1, 3)),
                                  cam183.raysToPixels(rays.astype(np.float64)))
    assert cam183.raysToPixels(np.zeros((0, 3))).shape == (0, 2)


def test_outputs_own_their_memory(cam183):
    rays = cam183.pixelsToRays([[10.0, 20.0]])
    assert rays.flags.owndata or rays.base is not None and rays.flags.writeable
    a = cam183.affine
    a[0, 0] = 5.0
    assert cam183.affine[0, 0] == 1.0


def test_large_input_releases_the_gil(cam183):
    # above the GIL threshold the same numbers come back
    px = np.random.default_rng(1).uniform(200, 1000, size=(20000, 2))
    rays = cam183.pixelsToRays(px)
    np.testing.assert_array_equal(rays[:10], cam183.pixelsToRays(px[:10]))


def test_repr_pickle_copy(cam220):
    cam220.affine = [[1.0, 0.01], [0.0, 0.98]]
    text = repr(cam220)
    assert text.startswith("OmniCamera(a=") and "fov=220.0" in text and "affine=" in text
    for other in (pickle.loads(pickle.dumps(cam220)), copy.copy(cam220), copy.deepcopy(cam220)):
        assert other == cam220 and other is not cam220
        np.testing.assert_array_equal(other.affine, cam220.affine)
    clone = copy.copy(cam220)
    clone.b = 0.0
    assert cam220.b == -0.4
    plain = cvomni.OmniCamera(a=1.25, b=0.0, center=(1.5, 2.5), radius=100.0, fov=14.32)
    assert eval(repr(plain), {"OmniCamera": cvomni.OmniCamera}) == plain


def test_setters_validate_and_keep_the_old_value(cam183):
    with pytest.raises(ValueError, match="radius must be positive"):
        cam183.radius = 0.0
    assert cam183.radius == 470.0
    with pytest.raises(ValueError, match="non-monotonic"):
        cam183.b = 10.0
    assert cam183.b == 0.0
    with pytest.raises(ValueError, match="affine must be a finite, invertible"):
        cam183.affine = np.zeros((2, 2))
    with pytest.raises(ValueError, match=r"affine must have shape \(2, 2\)"):
        cam183.affine = np.eye(3)
    # an ellipse 1e308 times longer than wide is no lens's (its inverse overflowed; found by fuzz_camera)
    with pytest.raises(ValueError, match=r"affine's singular values \(.*\) must lie in \[1e-3, 1e3\]"):
        cam183.affine = [[0.66, 1.5e308], [0.0, 0.55]]
    with pytest.raises(ValueError, match=r"affine's singular values"):
        cam183.affine = [[1e-4, 0.0], [0.0, 1e4]]
    np.testing.assert_array_equal(cam183.affine, np.eye(2))
    cam183.affine = [[1.2, 0.1], [0.0, 0.9]]  # a real view-field ellipse is fine
    cam183.center = [10.0, 20.0]
    assert cam183.center == (10.0, 20.0)


def test_extreme_rays_and_lenses_stay_finite():
    """Found by fuzz_camera: a ray with a component of 1e308 overflowed its pixel to inf; a lens whose a^2
    underflowed got twice the radius from radiusOf; a centre or a radius at 1e308 px overflowed the maps."""
    cam = cvomni.OmniCamera.fromFieldOfView((640.0, 480.0), 480.0, 183.0, -0.4)
    px, mask = cam.raysToPixels(np.array([[-0.49, -1.7976931348623133e308, 0.23], [1e300, 1e300, -1e300]]),
                                return_mask=True)
    assert np.isfinite(px).all() and mask.tolist() == [1, 1]
    # the direction of each ray, at the radius of its angle
    for p, th in zip(px, [math.atan2(1.7976931348623133e308, 0.23), math.atan2(math.hypot(1e300, 1e300), -1e300)]):
        assert np.linalg.norm(p - (640.0, 480.0)) == pytest.approx(cam.radiusOf(th), rel=1e-12)
    # the widest and narrowest R = radius / scale accepted: theta and its inverse stay exact to rounding
    for radius, scale in [(1e6, 1.0), (1.0, 1e6)]:
        c = cvomni.OmniCamera.fromFieldOfView((0.0, 0.0), radius, 190.0, 0.3 / (radius / scale) ** 2, scale)
        for r in np.linspace(0.0, radius, 7):
            assert c.radiusOf(c.theta(r)) == pytest.approx(r, rel=1e-12, abs=1e-12 * radius)
    # undistortion maps of a valid camera are finite everywhere (unseen pixels far outside the source)
    m1, m2 = cvomni.initUndistortMap(cam, cvomni.UNDISTORT_PERSPECTIVE, (32, 24), fov=170.0)
    assert np.isfinite(m1).all() and np.isfinite(m2).all()


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=150, deadline=None, derandomize=True)
@given(fov=st.floats(10.0, 350.0), radius=st.floats(50.0, 2000.0), bR2=st.floats(-0.9, 0.9),
       frac=st.floats(0.0, 1.0), phi=st.floats(0.0, 2 * math.pi))
def test_round_trip_property(fov, radius, bR2, frac, phi):
    R = radius / 1000.0
    try:
        cam = cvomni.OmniCamera.fromFieldOfView(center=(radius, radius), radius=radius, fov=fov, b=bR2 / (R * R))
    except ValueError as e:  # some (fov, b) make theta(r) non-monotonic: the message says so
        assert "non-monotonic" in str(e) or "a must be positive" in str(e)
        return
    r = frac * radius
    px = np.array([[radius + r * math.cos(phi), radius + r * math.sin(phi)]])
    rays, mask = cam.pixelsToRays(px, return_mask=True)
    assert mask[0] == 1
    assert abs(np.linalg.norm(rays[0]) - 1) < 1e-14
    assert math.acos(max(-1.0, min(1.0, rays[0, 2]))) == pytest.approx(cam.theta(r), abs=1e-7)
    back = cam.raysToPixels(rays)
    assert np.abs(back - px).max() < 1e-9
