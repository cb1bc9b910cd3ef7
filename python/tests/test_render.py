"""cvomni.render: omni_render driven from Python. The geometry is checked with the division model written here
again in numpy (theta = a r / (1 + b r^2)), not with the renderer's code."""

import os

import numpy as np
import pytest

import cvomni.render as cr

try:
    cr.find_renderer()
    HAVE_RENDERER = True
except FileNotFoundError:  # built with CVOMNI_BUILD_RENDER=OFF
    HAVE_RENDERER = False

pytestmark = pytest.mark.skipif(not HAVE_RENDERER, reason="omni_render is not built")


def project(cam, Xc):
    """Pixels of camera-frame points: r = 2 theta / (a + sqrt(a^2 - 4 b theta^2)) (the inverse of eq. 3)."""
    a, b, s = cam["a"], cam["b"], cam["scale"]
    rho = np.hypot(Xc[:, 0], Xc[:, 1])
    theta = np.arctan2(rho, Xc[:, 2])
    r = s * 2 * theta / (a + np.sqrt(a * a - 4 * b * theta ** 2))
    return np.asarray(cam["center"]) + (r / rho)[:, None] * Xc[:, :2]


def rays(cam, uv):
    """Unit rays of pixels: theta = a r / (1 + b r^2), ray = (sin theta x / |x|, cos theta)."""
    a, b, s = cam["a"], cam["b"], cam["scale"]
    d = uv - np.asarray(cam["center"])
    rpx = np.hypot(d[:, 0], d[:, 1])
    r = rpx / s
    theta = a * r / (1 + b * r * r)
    return np.column_stack([np.sin(theta) * d[:, 0] / rpx, np.sin(theta) * d[:, 1] / rpx, np.cos(theta)])


@pytest.fixture(scope="module")
def seq(tmp_path_factory):
    out = tmp_path_factory.mktemp("render") / "seq"
    cache = tmp_path_factory.mktemp("textures")
    return cr.render(out, frames=3, width=96, height=80, spp=1, b=-0.3, radius=38, all_pairs=True, points=300,
                     match_noise=0.8, outliers=0.2, texture_cache=cache)


def test_files_and_ground_truth(seq):
    cam = seq.camera
    assert cam["model"] == "division" and cam["width"] == 96 and cam["height"] == 80
    assert cam["center"] == [48.0, 40.0] and cam["radius"] == 38.0 and cam["scale"] == 1000.0
    R = cam["radius"] / cam["scale"]
    assert cam["a"] * R / (1 + cam["b"] * R * R) == pytest.approx(np.radians(183.0) / 2, abs=1e-12)
    assert len(seq) == 3 and seq.pairs == [(0, 1), (0, 2), (1, 2)]
    for k in range(3):
        assert seq.image_path(k).is_file() and seq.depth_path(k).is_file()
        R_cw, t_cw = seq.pose(k)
        np.testing.assert_allclose(R_cw @ R_cw.T, np.eye(3), atol=1e-12)
    leftovers = [p for p in seq.root.rglob("*") if ".tmp" in p.name]
    assert not leftovers


def test_correspondences_reproject_and_satisfy_the_epipolar_constraint(seq):
    cam = seq.camera
    for i, j in seq.pairs:
        c = seq.correspondences(i, j)
        assert len(c) >= 150
        (Ri, ti), (Rj, tj) = seq.pose(i), seq.pose(j)
        Xi, Xj = c.X @ Ri.T + ti, c.X @ Rj.T + tj
        assert np.abs(project(cam, Xi) - c.points1).max() < 1e-6
        assert np.abs(project(cam, Xj) - c.points2).max() < 1e-6
        assert (Xi[:, 2] < 0).any() or (Xj[:, 2] < 0).any(), "no points beyond 90 degrees"
        # q' [t]x R p = 0 for the rays of the pixels and the relative pose of the contract.
        R, t = seq.relative_pose(i, j)
        assert np.linalg.norm(t) == pytest.approx(1.0)
        tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
        p, q = rays(cam, c.points1), rays(cam, c.points2)
        assert np.abs(np.einsum("ni,ij,nj->n", q, tx @ R, p)).max() < 1e-9


def test_noisy_correspondences(seq):
    exact, noisy = seq.correspondences(0, 1), seq.correspondences(0, 1, noisy=True)
    assert len(noisy) == len(exact)
    np.testing.assert_array_equal(noisy.X, exact.X)
    assert abs((~noisy.inlier).mean() - 0.2) < 0.02
    d = (noisy.points1 - exact.points1)[noisy.inlier]
    assert 0.5 < d.std() < 1.1


def test_library_camera_agrees_with_the_ground_truth(seq):
    import cvomni
    if not hasattr(cvomni, "OmniCamera"):
        pytest.skip("the compiled part of cvomni is not built")
    cam = seq.true_camera()
    c = seq.correspondences(0, 1)
    R, t = seq.pose(0)
    uv = np.asarray(cam.raysToPixels(c.X @ R.T + t))
    assert np.abs(uv - c.points1).max() < 1e-6


@pytest.mark.parametrize("kwargs, message", [
    (dict(fov=0), "fov must be in (0, 360]"),
    (dict(fov=400), "fov must be in (0, 360]"),
    (dict(width=0), "must be positive"),
    (dict(spp=0), "--spp must be at least 1"),
    (dict(radius=30, b=2000), "non-monotonic"),
    (dict(texture_dir="/nonexistent/textures"), "does not exist"),
    (dict(scene_file="/nonexistent/scene.obj"), "does not exist"),
    (dict(motion="spiral"), "spiral"),
    (dict(vignette=1.5), "--vignette must be in [0, 1]"),
    (dict(noise=float("nan")), "--noise"),
    (dict(jpeg=101), "--jpeg must be a JPEG quality in 1..100"),
    (dict(match_noise=-1), "--match-noise must be >= 0"),
    (dict(affine=(1, 0, 0, 0)), "--affine"),
])
def test_bad_input_raises_value_error(tmp_path, kwargs, message):
    args = dict(frames=1, width=16, spp=1, texture_cache=tmp_path / "tex")
    args.update(kwargs)
    with pytest.raises(ValueError, match=None) as e:
        cr.render(tmp_path / "out", **args)
    assert message in str(e.value)
    assert not (tmp_path / "out" / "ground_truth.json").exists()


def test_unwritable_output_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="output folder"):
        cr.render(tmp_path / "file" / "out", frames=1, width=16, spp=1, texture_cache=tmp_path / "tex")


def test_load_refuses_an_incomplete_folder(tmp_path):
    with pytest.raises(ValueError, match="ground_truth.json"):
        cr.load(tmp_path)


def test_finds_the_renderer_through_the_environment(monkeypatch):
    exe = cr.find_renderer()
    monkeypatch.setenv("CVOMNI_RENDER", exe)
    assert cr.find_renderer() == exe
    assert os.path.isfile(exe)
    monkeypatch.setenv("CVOMNI_RENDER", "/nonexistent/omni_render")
    with pytest.raises(FileNotFoundError, match="CVOMNI_RENDER"):
        cr.find_renderer()


def test_realistic_preset_with_an_elliptic_field(tmp_path):
    """preset="realistic" (room-photo, JPEG, vignetting, noise, the 190-degree circle clipped by a 4:3 sensor) with
    an affine: the images are JPEG, the ground truth records the affine, and the library's camera built from it
    (true_camera) reprojects the exact correspondences, which all lie inside the image."""
    A = np.array([[1.0, 0.05], [0.0, 0.9]])
    seq = cr.render(tmp_path / "real", preset="realistic", frames=2, width=160, spp=1, affine=A.ravel(),
                    texture_cache=tmp_path / "tex")
    cam = seq.camera
    assert (cam["width"], cam["height"], cam["fov_deg"]) == (160, 120, 190.0)
    assert cam["radius"] == pytest.approx(72.0) and cam["radius"] > cam["height"] / 2
    np.testing.assert_array_equal(np.array(cam["affine"]), A)
    assert seq.image_path(1).suffix == ".jpg" and seq.image(1).shape == (120, 160, 3)
    assert seq.ground_truth["render"]["photometry"]["jpeg_quality"] == 85
    c = seq.correspondences(0, 1)
    assert len(c) > 100
    for p in (c.points1, c.points2):
        assert p[:, 1].min() >= 0 and p[:, 1].max() <= 120 and p[:, 0].min() >= 0 and p[:, 0].max() <= 160
    import cvomni
    if not hasattr(cvomni, "OmniCamera"):
        pytest.skip("the compiled part of cvomni is not built")
    R, t = seq.pose(0)
    uv = np.asarray(seq.true_camera().raysToPixels(c.X @ R.T + t))
    assert np.abs(uv - c.points1).max() < 1e-6
    # Control: the same camera without the affine misses the points.
    plain = seq.true_camera()
    plain.affine = np.eye(2)
    assert np.abs(np.asarray(plain.raysToPixels(c.X @ R.T + t)) - c.points1).max() > 1.0


def test_jpeg_quality_must_be_an_int(tmp_path):
    with pytest.raises(TypeError, match="jpeg"):
        cr.render(tmp_path / "out", frames=1, width=16, jpeg=85.5)
