"""The image functions from Python: detectViewField, matchFeatures, guidedMatchFeatures, undistortion.

The fisheye, pinhole and equirectangular images are rendered here with numpy from the lens formulas written
out again (theta = a r / (1 + b r^2), pixel centres at +0.5), so the bindings are checked against the paper's
equations, not against the library itself.
"""

import math

import numpy as np
import pytest

import cvomni

# ---------------------------------------------------------------------------------------------------------------
# Synthetic scenes and images


def lon_lat(d):
    """Longitude (0 at +z, towards +x) and latitude (towards -y, up) of directions (..., 3)."""
    n = np.linalg.norm(d, axis=-1)
    return np.arctan2(d[..., 0], d[..., 2]), np.arcsin(np.clip(-d[..., 1] / n, -1.0, 1.0))


def checker(d, cell_deg=12.0, sharpness=4.0):
    lon, lat = lon_lat(d)
    k = 180.0 / cell_deg
    return 0.5 + 0.4 * np.tanh(sharpness * np.sin(k * lon) * np.sin(k * lat + 0.3))


def block_scene(seed, shape=(90, 180)):
    """Random grey blocks on the sphere (corners and blobs for SIFT), looked up by longitude/latitude."""
    rng = np.random.default_rng(seed)
    blocks = rng.uniform(0.05, 0.95, size=shape)

    def tex(d):
        lon, lat = lon_lat(d)
        i = np.clip(((math.pi / 2 - lat) / math.pi * shape[0]).astype(int), 0, shape[0] - 1)
        j = np.clip(((lon + math.pi) / (2 * math.pi) * shape[1]).astype(int), 0, shape[1] - 1)
        return blocks[i, j]

    return tex


def lens_rays(u, v, a, b, center, radius, A=np.eye(2), scale=1000.0):
    """Rays (..., 3) of pixels and the view-field mask, from the division model."""
    dx, dy = u - center[0], v - center[1]
    x = A[0, 0] * dx + A[0, 1] * dy
    y = A[1, 0] * dx + A[1, 1] * dy
    rho = np.hypot(x, y)
    r = rho / scale
    th = a * r / (1 + b * r * r)
    s = np.where(rho > 0, np.sin(th) / np.maximum(rho, 1e-300), 0.0)
    rays = np.stack([s * x, s * y, np.cos(th)], axis=-1)
    return rays, rho <= radius


def render_fisheye(size, a, b, center, radius, tex, R_cw=np.eye(3), A=np.eye(2), ss=2):
    w, h = size
    acc = np.zeros((h, w))
    for sy in range(ss):
        for sx in range(ss):
            u, v = np.meshgrid(np.arange(w) + (sx + 0.5) / ss, np.arange(h) + (sy + 0.5) / ss)
            rays, inside = lens_rays(u, v, a, b, center, radius, A)
            world = rays @ R_cw  # R_cw' d for row vectors
            acc += np.where(inside, tex(world), 0.0)
    return acc / (ss * ss)


def render_pinhole(size, fov, R, tex, ss=2):
    w, h = size
    f = 0.5 * w / math.tan(math.radians(fov) / 2)
    acc = np.zeros((h, w))
    for sy in range(ss):
        for sx in range(ss):
            u, v = np.meshgrid(np.arange(w) + (sx + 0.5) / ss, np.arange(h) + (sy + 0.5) / ss)
            d = np.stack([u - w / 2, v - h / 2, np.full_like(u, f)], axis=-1)
            acc += tex(d @ R)  # fisheye ray R' d for row vectors
    return acc / (ss * ss)


def a_for(fov, radius, b=0.0, scale=1000.0):
    R = radius / scale
    return (1 + b * R * R) * math.radians(fov / 2) / R


def rot_y(deg):
    t = math.radians(deg)
    return np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])


def rot_x(deg):
    t = math.radians(deg)
    return np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])


def ncc(x, y):
    x = x - x.mean()
    y = y - y.mean()
    return float((x * y).sum() / math.sqrt((x * x).sum() * (y * y).sum()))


CENTER = (300.4, 290.7)
RADIUS = 270.3
A183 = a_for(183.0, RADIUS)


@pytest.fixture(scope="module")
def fisheye():
    img = render_fisheye((600, 580), A183, 0.0, CENTER, RADIUS, checker)
    return (img * 255).round().astype(np.uint8)


@pytest.fixture(scope="module")
def camera():
    return cvomni.OmniCamera.fromViewField(center=CENTER, radius=RADIUS, fov=183.0)


# ---------------------------------------------------------------------------------------------------------------
# detectViewField


def test_view_field_circle(fisheye):
    center, radius = cvomni.detectViewField(fisheye)
    assert math.hypot(center[0] - CENTER[0], center[1] - CENTER[1]) < 0.5
    assert abs(radius - RADIUS) / RADIUS < 0.005
    # Other dtypes and colour give the same field.
    for img in (fisheye.astype(np.uint16) * 257, fisheye.astype(np.float32) / 255, np.dstack([fisheye] * 3)):
        c2, r2 = cvomni.detectViewField(img)
        assert math.hypot(c2[0] - center[0], c2[1] - center[1]) < 0.05
        assert abs(r2 - radius) < 0.05
    c3, r3, ellipse, affine = cvomni.detectViewField(fisheye, return_ellipse=True)
    assert c3 == center and r3 == radius
    (ex, ey), (ew, eh), angle = ellipse
    assert abs(ex - center[0]) < 1e-3 and abs(ew - 2 * radius) < 1e-3 and abs(eh - 2 * radius) < 1e-3
    np.testing.assert_array_equal(affine, np.eye(2))


def test_view_field_dark_rim_and_ellipse():
    # The scene black near the rim over 120 degrees of azimuth: the field is still the lens's circle.
    def dark_rim(d):
        th = np.degrees(np.arccos(d[..., 2] / np.linalg.norm(d, axis=-1)))
        az = np.degrees(np.arctan2(d[..., 1], d[..., 0])) % 360
        return np.where((th > 78) & (az > 30) & (az < 150), 0.0, checker(d))

    img = (render_fisheye((600, 580), A183, 0.0, CENTER, RADIUS, dark_rim) * 255).astype(np.uint8)
    center, radius = cvomni.detectViewField(img)
    assert math.hypot(center[0] - CENTER[0], center[1] - CENTER[1]) < 0.5
    assert abs(radius - RADIUS) / RADIUS < 0.005

    # An elliptic field: A symmetric, det 1, axes 1.05 and 1/1.05 at 30 degrees.
    phi, k1 = math.radians(30), 1.05
    V = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    A = V @ np.diag([k1, 1 / k1]) @ V.T
    img = (render_fisheye((600, 580), A183, 0.0, CENTER, RADIUS, checker, A=A) * 255).astype(np.uint8)
    center, radius, ellipse, affine = cvomni.detectViewField(img, return_ellipse=True)
    assert math.hypot(center[0] - CENTER[0], center[1] - CENTER[1]) < 0.5
    assert abs(radius - RADIUS) / RADIUS < 0.005
    np.testing.assert_allclose(affine, A, atol=0.003)
    cam = cvomni.OmniCamera.fromViewField(center=center, radius=radius, fov=183.0)
    cam.affine = affine
    np.testing.assert_allclose(cam.affine, affine)
    # Circles only when asked.
    _, _, _, identity = cvomni.detectViewField(img, allowEllipse=False, return_ellipse=True)
    np.testing.assert_array_equal(identity, np.eye(2))


@pytest.mark.parametrize("image, error, message", [
    (np.zeros((200, 200), np.uint8), ValueError, "no contrast"),
    (np.full((200, 200, 3), 255, np.uint8), ValueError, "no contrast"),
    (np.full((120, 160), 0.7), ValueError, "no contrast"),
    (np.zeros((200, 200, 2), np.uint8), ValueError, r"shape \(H, W\) or \(H, W, C\)"),
    (np.zeros((200, 200), np.complex64), TypeError, "dtype"),
    (np.zeros((0, 10), np.uint8), ValueError, "empty"),
])
def test_view_field_errors(image, error, message):
    with pytest.raises(error, match=message):
        cvomni.detectViewField(image)


def test_view_field_no_dark_border():
    img = (render_pinhole((320, 240), 70.0, np.eye(3), checker) * 255).astype(np.uint8)
    with pytest.raises(ValueError, match="no view field found"):
        cvomni.detectViewField(img)
    with pytest.raises(ValueError, match="rays must be >= 0"):
        cvomni.detectViewField(img, rays=-1)


def test_view_field_rays_bound_and_mask(fisheye):
    with pytest.raises(ValueError, match=r"rays must be in \[0, 65536\]"):
        cvomni.detectViewField(fisheye, rays=10**7)
    # A bright block over the rim at the right, masked out: the rest of the rim gives the field.
    img = fisheye.copy()
    img[200:380, 540:] = 255
    mask = np.full(img.shape, 255, np.uint8)
    mask[190:390, 530:] = 0
    center, radius = cvomni.detectViewField(img, mask=mask)
    assert math.hypot(center[0] - CENTER[0], center[1] - CENTER[1]) < 0.5
    assert abs(radius - RADIUS) / RADIUS < 0.005
    # Control: a mask that leaves only the block's corner gives no field.
    wrong = np.zeros(img.shape, np.uint8)
    wrong[150:430, 480:] = 255
    with pytest.raises(ValueError):
        cvomni.detectViewField(img, mask=wrong)
    with pytest.raises(ValueError, match="mask must be a 2-d array"):
        cvomni.detectViewField(img, mask=np.ones((10, 10), np.uint8))


# ---------------------------------------------------------------------------------------------------------------
# matchFeatures


@pytest.fixture(scope="module")
def rotated_pair():
    tex = block_scene(11)
    R2 = rot_y(15.0) @ rot_x(-5.0)
    a = A183
    img1 = render_fisheye((600, 600), a, 0.0, (300.0, 300.0), 285.0, tex)
    img2 = render_fisheye((600, 600), a, 0.0, (300.0, 300.0), 285.0, tex, R_cw=R2)
    return (img1 * 255).astype(np.uint8), (img2 * 255).astype(np.uint8), R2


def rotation_errors_deg(p1, p2, R2):
    a = A183
    d1, in1 = lens_rays(p1[:, 0], p1[:, 1], a, 0.0, (300.0, 300.0), 285.0)
    d2, in2 = lens_rays(p2[:, 0], p2[:, 1], a, 0.0, (300.0, 300.0), 285.0)
    cosang = np.clip(np.sum((d1 @ R2.T) * d2, axis=1), -1, 1)
    return np.where(in1 & in2, np.degrees(np.arccos(cosang)), 180.0)


def test_match_features_follow_the_rotation(rotated_pair):
    img1, img2, R2 = rotated_pair
    p1, p2, scores = cvomni.matchFeatures(img1, img2, return_scores=True)
    assert p1.dtype == np.float64 and p1.shape == p2.shape and p1.shape[1] == 2
    assert scores.shape == (p1.shape[0],)
    assert p1.shape[0] > 80
    err = rotation_errors_deg(p1, p2, R2)
    assert np.mean(err < 0.4) > 0.85  # a pixel is about 0.32 degrees here
    assert np.all(np.diff(scores) <= 0) and np.all((scores > 0.2 - 1e-12) & (scores < 1))
    # The same with the known view field, fewer keypoints, and float images.
    q1, q2 = cvomni.matchFeatures(img1, img2, center=(300.0, 300.0), radius=285.0, maxFeatures=300)
    assert 20 < q1.shape[0] <= 300
    assert np.mean(rotation_errors_deg(q1, q2, R2) < 0.4) > 0.85
    f1, f2 = cvomni.matchFeatures(img1.astype(np.float32) / 255, img2.astype(np.float32) / 255)
    assert f1.shape[0] > 80


def test_match_features_errors(rotated_pair):
    img1, _, _ = rotated_pair
    with pytest.raises(ValueError, match="image2: detectViewField"):
        cvomni.matchFeatures(img1, np.zeros((300, 300), np.uint8))
    with pytest.raises(ValueError, match="SIFT keypoints in image2"):
        cvomni.matchFeatures(img1, np.full((300, 300), 90, np.uint8), useViewField=False)
    with pytest.raises(ValueError, match="ratio must be in"):
        cvomni.matchFeatures(img1, img1, ratio=0.0)
    with pytest.raises(ValueError, match="both center and radius"):
        cvomni.matchFeatures(img1, img1, center=(300.0, 300.0))
    with pytest.raises(ValueError, match="image1.*shape"):
        cvomni.matchFeatures(np.zeros((10, 10, 5), np.uint8), img1)


# ---------------------------------------------------------------------------------------------------------------
# RootSIFT, the rim's perspective views, guided matching


def skew(t):
    return np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]], dtype=float)


def sampson_px(p1, p2, E, h=0.25):
    """The pixel Sampson distance of each pair to y' E x = 0 through the test's lens (central differences)."""
    args = (A183, 0.0, (300.0, 300.0), 285.0)
    x, _ = lens_rays(p1[:, 0], p1[:, 1], *args)
    y, _ = lens_rays(p2[:, 0], p2[:, 1], *args)
    En = E / np.linalg.norm(E)
    f = np.sum(y * (x @ En.T), axis=1)

    def grad(p, w):
        cols = []
        for d in ((h, 0.0), (0.0, h)):
            rp, _ = lens_rays(p[:, 0] + d[0], p[:, 1] + d[1], *args)
            rm, _ = lens_rays(p[:, 0] - d[0], p[:, 1] - d[1], *args)
            cols.append(np.sum(w * (rp - rm), axis=1) / (2 * h))
        return np.column_stack(cols)

    g1, g2 = grad(p1, y @ En), grad(p2, x @ En.T)
    return np.abs(f) / np.sqrt(np.sum(g1 ** 2, axis=1) + np.sum(g2 ** 2, axis=1))


def test_root_sift_and_rim_views(rotated_pair):
    img1, img2, R2 = rotated_pair
    vf = dict(center=(300.0, 300.0), radius=285.0)
    for kw in (dict(rootSift=False), dict(rootSift=True), dict(perspectiveRim=True, fov=183.0)):
        p1, p2 = cvomni.matchFeatures(img1, img2, **vf, **kw)
        assert p1.shape[0] > 80, kw
        assert np.mean(rotation_errors_deg(p1, p2, R2) < 0.4) > 0.85, kw
    with pytest.raises(ValueError, match="perspectiveRim needs fov"):
        cvomni.matchFeatures(img1, img2, perspectiveRim=True, **vf)


def test_guided_match_features(rotated_pair):
    img1, img2, R2 = rotated_pair
    vf = dict(center=(300.0, 300.0), radius=285.0)
    camera = cvomni.OmniCamera(A183, 0.0, (300.0, 300.0), 285.0, 183.0)
    E = skew([0.6, -0.3, 0.74]) @ R2  # the scene is at infinity: any t holds for the right matches
    u1, u2 = cvomni.matchFeatures(img1, img2, **vf)
    g1, g2, s = cvomni.guidedMatchFeatures(img1, img2, camera, E, 0.3, return_scores=True, **vf)
    right_u = np.sum(rotation_errors_deg(u1, u2, R2) < 0.4)
    right_g = np.sum(rotation_errors_deg(g1, g2, R2) < 0.4)
    assert g1.shape == g2.shape and s.shape == (g1.shape[0],) and np.all(np.diff(s) <= 0)
    assert right_g > right_u
    assert np.all(sampson_px(g1, g2, E) < max(3 * 0.3, 1.0) * 1.01)
    with pytest.raises(ValueError, match="E must be a 3 x 3"):
        cvomni.guidedMatchFeatures(img1, img2, camera, np.eye(2), 0.3, **vf)
    with pytest.raises(ValueError, match="E contains NaN"):
        cvomni.guidedMatchFeatures(img1, img2, camera, np.full((3, 3), np.nan), 0.3, **vf)
    with pytest.raises(ValueError, match="noiseSigma"):
        cvomni.guidedMatchFeatures(img1, img2, camera, E, -1.0, **vf)
    with pytest.raises(ValueError, match="params.ratio"):
        cvomni.guidedMatchFeatures(img1, img2, camera, E, 0.3, ratio=1.5, **vf)
    with pytest.raises(ValueError, match="image1 is empty"):
        cvomni.guidedMatchFeatures(np.zeros((0, 0), np.uint8), img2, camera, E, 0.3, **vf)


# ---------------------------------------------------------------------------------------------------------------
# Undistortion


def test_perspective_matches_direct_render(fisheye, camera):
    for R, fov, size in [(np.eye(3), 90.0, (320, 240)), (rot_y(65.0).T, 40.0, (200, 160)),
                         ((rot_y(-60.0) @ rot_x(25.0)).T, 50.0, (200, 200))]:
        view = cvomni.undistortImage(fisheye.astype(np.float32) / 255, camera, cvomni.UNDISTORT_PERSPECTIVE, size, R=R,
                                     fov=fov)
        assert view.shape == (size[1], size[0]) and view.dtype == np.float32
        direct = render_pinhole(size, fov, R, checker)
        assert ncc(view[2:-2, 2:-2], direct[2:-2, 2:-2]) > 0.99
    # uint8 in, uint8 out; the maps and the K form agree.
    view8 = cvomni.undistortImage(fisheye, camera, cvomni.UNDISTORT_PERSPECTIVE, (320, 240), fov=90.0)
    assert view8.dtype == np.uint8 and view8.shape == (240, 320)
    K = cvomni.perspectiveCameraMatrix((320, 240), 90.0)
    np.testing.assert_allclose(K, [[160, 0, 160], [0, 160, 120], [0, 0, 1]], atol=1e-9)
    m1, m2 = cvomni.initUndistortMap(camera, cvomni.UNDISTORT_PERSPECTIVE, (320, 240), fov=90.0)
    k1, k2 = cvomni.initUndistortMap(camera, cvomni.UNDISTORT_PERSPECTIVE, (320, 240), K=K)
    assert m1.shape == (240, 320) and m1.dtype == np.float32
    np.testing.assert_allclose(m1, k1, atol=1e-3)
    # The centre of the view looks along the optical axis: the map points at the fisheye centre (remap coordinates).
    assert abs(0.5 * (m1[119, 159] + m1[120, 160]) + 0.5 - CENTER[0]) < 0.5
    both, none = cvomni.initUndistortMap(camera, cvomni.UNDISTORT_PERSPECTIVE, (32, 24), m1type=13)  # cv2.CV_32FC2
    assert both.shape == (24, 32, 2) and none is None


def test_straight_lines_and_backwards(camera):
    # Points of a 3D line seen by the fisheye -> undistorted sideways view: on a straight line.
    t = np.linspace(-6, 6, 400)
    X = np.array([2.0, -0.5, 0.4]) + t[:, None] * np.array([0.1, 0.3, 1.0])
    th = np.arccos(X[:, 2] / np.linalg.norm(X, axis=1))
    rho = th / A183 * 1000.0
    az = np.arctan2(X[:, 1], X[:, 0])
    fish = np.stack([CENTER[0] + rho * np.cos(az), CENTER[1] + rho * np.sin(az)], axis=1)
    fish = fish[rho < RADIUS]
    R = rot_y(70.0).T
    und, mask = cvomni.undistortPoints(fish, camera, cvomni.UNDISTORT_PERSPECTIVE, (640, 480), R=R, fov=100.0,
                                       return_mask=True)
    pts = und[mask]
    assert len(pts) > 50
    centred = pts - pts.mean(axis=0)
    residual = np.linalg.svd(centred, compute_uv=False)[1] / math.sqrt(len(pts))
    assert residual < 0.5
    # A 270-degree lens looking 120 degrees back: the view is seen and matches the direct render.
    a = a_for(270.0, 290.0)
    img = render_fisheye((600, 600), a, 0.0, (300.0, 300.0), 290.0, checker).astype(np.float32)
    cam = cvomni.OmniCamera.fromViewField(center=(300.0, 300.0), radius=290.0, fov=270.0)
    R = rot_y(120.0).T
    view = cvomni.undistortImage(img, cam, cvomni.UNDISTORT_PERSPECTIVE, (160, 120), R=R, fov=30.0, borderValue=-1.0)
    assert np.all(view >= 0)
    assert ncc(view[2:-2, 2:-2], render_pinhole((160, 120), 30.0, R, checker)[2:-2, 2:-2]) > 0.99


def test_equirectangular_and_cubemap(fisheye, camera):
    img = fisheye.astype(np.float32) / 255
    eq = cvomni.undistortImage(img, camera, cvomni.UNDISTORT_EQUIRECTANGULAR, (360, 180), borderValue=-1.0)
    assert eq.shape == (180, 360)
    lat = ((np.arange(180) + 0.5) / 180 - 0.5) * math.pi
    w = np.cos(lat)[:, None] * np.ones((1, 360))
    seen = (w * (eq >= 0)).sum() / w.sum()
    assert abs(seen - 0.5 * (1 - math.cos(math.radians(91.5)))) < 0.01
    assert eq[90, 0] == -1.0 and eq[90, 180] >= 0  # behind / in front

    s = 64
    cube = cvomni.undistortImage(img, camera, cvomni.UNDISTORT_CUBEMAP, (4 * s, 3 * s), R=rot_y(10.0).T)
    for face in range(6):
        x, y, fw, fh = cvomni.cubemapFaceRect(face, (4 * s, 3 * s))
        view = cvomni.undistortImage(img, camera, cvomni.UNDISTORT_PERSPECTIVE, (s, s),
                                     R=cvomni.cubemapFaceRotation(face) @ rot_y(10.0).T, fov=90.0)
        np.testing.assert_allclose(cube[y:y + fh, x:x + fw], view, atol=1e-5)
    assert cvomni.cubemapFaceRect(cvomni.CUBEMAP_UP, (4 * s, 3 * s)) == (s, 0, s, s)


@pytest.mark.parametrize("kwargs, error, message", [
    (dict(mode=9), ValueError, "unknown mode 9"),
    (dict(size=(0, 10)), ValueError, "positive integers"),
    (dict(size=(10.5, 10)), ValueError, "positive integers"),
    (dict(R=np.eye(2)), ValueError, r"R must have shape \(3, 3\)"),
    (dict(R=2 * np.eye(3)), ValueError, "must be a rotation"),
    (dict(fov=200.0), ValueError, r"fov in \(0, 180\)"),
    (dict(mode=cvomni.UNDISTORT_CUBEMAP, size=(100, 100)), ValueError, r"\(4 s, 3 s\)"),
    (dict(interpolation=42), ValueError, "interpolation"),
])
def test_undistort_errors(fisheye, camera, kwargs, error, message):
    args = dict(mode=cvomni.UNDISTORT_PERSPECTIVE, size=(64, 48))
    args.update(kwargs)
    with pytest.raises(error, match=message):
        cvomni.undistortImage(fisheye, camera, **args)
