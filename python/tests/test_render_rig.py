"""cvomni.render with rigs (omni_render --rig): the ground truth read back as a RigSequence, the correspondences
between the cameras of an instant checked with the division model and the rig's poses written here again in numpy,
the masks against the depth maps, and a bad rig file."""

import json

import numpy as np
import pytest

import cvomni.render as cr
from cvomni.exr import read_exr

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


@pytest.fixture(scope="module")
def ring(tmp_path_factory):
    out = tmp_path_factory.mktemp("rig") / "ring4"
    cache = tmp_path_factory.mktemp("textures")
    return cr.render(out, rig="ring4", frames=2, width=96, spp=1, points=150, b=-0.2, match_noise=0.5,
                     texture_cache=cache)


def test_ring4_reads_back_as_a_rig(ring):
    assert isinstance(ring, cr.RigSequence)
    assert isinstance(cr.load(ring.root), cr.RigSequence)
    assert ring.names == ["cam0", "cam1", "cam2", "cam3"]
    assert len(ring) == 2
    for k, name in enumerate(ring.names):
        R, t = ring.extrinsics(name)
        phi = np.radians(90 * k)  # turned about the vertical: the optical axis R^T e_z = (sin phi, 0, cos phi)
        np.testing.assert_allclose(R.T @ [0, 0, 1], [np.sin(phi), 0, np.cos(phi)], atol=1e-12)
        centre = -R.T @ t
        np.testing.assert_allclose(np.linalg.norm(centre - [0, 0, -0.08]), 0.08, atol=1e-12)
        assert ring.camera(name)["fov_deg"] == 220.0
        assert ring.image_path(name, 1).is_file()
        assert ring.mask(name).shape == (96, 96)
    assert ring.true_camera("cam1").b == pytest.approx(-0.2)


def test_ring4_correspondences_between_cameras_reproject(ring):
    same_instant = [p for p in ring.pairs if p[1] == p[3] and p[0] != p[2]]
    assert len(same_instant) == 2 * 6
    for a, i, b, j in ring.pairs:
        c = ring.correspondences(a, i, b, j)
        assert len(c) > 0, (a, i, b, j)
        for name, k, uv in ((a, i, c.points1), (b, j, c.points2)):
            R, t = ring.pose(name, k)
            np.testing.assert_allclose(project(ring.camera(name), c.X @ R.T + t), uv, atol=1e-6)
    noisy = ring.correspondences("cam0", 0, "cam1", 0, noisy=True)
    assert noisy.inlier.all() and 0 < np.abs(noisy.points1 - ring.correspondences("cam0", 0, "cam1", 0).points1).max()
    with pytest.raises(ValueError, match="no correspondences for the views"):
        ring.correspondences("cam1", 0, "cam0", 0)
    with pytest.raises(ValueError, match="no camera 'cam9'"):
        ring.extrinsics("cam9")


def test_mask_is_where_the_depth_is_the_body(ring):
    """The rig body is within 0.2 m of every camera, the room more than 0.3 m away: the pixels whose depth is that
    short are the body, static in the camera (the same depth in both frames), and masked."""
    for name in ring.names:
        d0, d1 = (read_exr(ring.depth_path(name, k)) for k in (0, 1))
        body = (d0 > 0) & (d0 < 0.2)
        assert body.sum() > 10, name
        np.testing.assert_allclose(d0[body], d1[body], rtol=1e-5)
        assert not ring.mask(name)[body].any(), name


def test_bad_rig_file_is_a_value_error(tmp_path):
    bad = tmp_path / "rig.json"
    bad.write_text(json.dumps({"cameras": [{"name": "a", "fov": 200}, {"name": "b", "fov": 200, "t_cr": [0, 1]}]}))
    with pytest.raises(ValueError, match=r"rig file .*rig.json: camera 'b': \"t_cr\" must be a list of 3 numbers"):
        cr.render(tmp_path / "out", rig=bad, frames=1, width=64)
