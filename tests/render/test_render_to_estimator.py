"""Renderer -> estimator: the ground truth omni_render writes is in the library's units and conventions, so that
findOmniEssential and recoverOmniPose, fed with a rendered pair's exact correspondences and the view field
(centre, radius, fov), recover the rendered lens (a, b) and the rendered relative motion (X_j = R X_i + t)."""

import numpy as np
import pytest

import cvomni
import cvomni.render as cr

try:
    cr.find_renderer()
    HAVE_RENDERER = True
except FileNotFoundError:
    HAVE_RENDERER = False

pytestmark = pytest.mark.skipif(not HAVE_RENDERER or not hasattr(cvomni, "findOmniEssential"),
                                reason="omni_render or the compiled cvomni is not built")


def theta(cam, r_px):
    """theta = a r / (1 + b r^2), r in the model's units."""
    r = np.asarray(r_px) / cam["scale"]
    return cam["a"] * r / (1 + cam["b"] * r * r)


def rotation_angle_deg(R):
    return np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


@pytest.fixture(scope="module")
def seq(tmp_path_factory):
    # a 183-degree division lens with b != 0 on the turntable: the camera turns 10 degrees and moves 3.5 cm
    return cr.render(tmp_path_factory.mktemp("render") / "seq", frames=2, width=400, spp=1, b=-0.8, points=500,
                     texture_cache=tmp_path_factory.mktemp("textures"))


def test_estimator_recovers_the_rendered_lens_and_motion(seq):
    c = seq.correspondences(0, 1)
    assert len(c) >= 300
    truth = seq.camera
    E, cam, mask = cvomni.findOmniEssential(c.points1, c.points2, seq.view_field_camera(), threshold=0.5, seed=1)
    assert E is not None
    assert mask.mean() > 0.9, "exact correspondences should nearly all be inliers"
    # The lens: theta(r) over the whole view field (a and b trade off; theta is what must agree).
    r = np.linspace(0, truth["radius"], 50)
    est = cam.a * (r / cam.scale) / (1 + cam.b * (r / cam.scale) ** 2)
    err = np.degrees(np.abs(est - theta(truth, r)))
    assert err.max() < 1e-3, f"ray-angle error up to {err.max():.3f} deg (a={cam.a:.5f} b={cam.b:.4f}, " \
                            f"true a={truth['a']:.5f} b={truth['b']:.4f})"
    # The motion.
    n, R, t, _ = cvomni.recoverOmniPose(E, c.points1, c.points2, cam, mask)
    R_true, t_true = seq.relative_pose(0, 1)
    assert rotation_angle_deg(np.asarray(R).T @ R_true) < 1e-3
    t = np.asarray(t).ravel()
    assert np.degrees(np.arccos(np.clip(t @ t_true / np.linalg.norm(t), -1, 1))) < 1e-2
    assert rotation_angle_deg(R_true) == pytest.approx(10.0, abs=1e-9)
