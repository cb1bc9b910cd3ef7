"""solveOmniMinimal: the true lens and E among the solutions of exact 9- and 15-point samples; bad input."""

import numpy as np
import pytest

import cvomni
from cvomni.bench import speed


def _data(b_r2, n, seed):
    cam = cvomni.OmniCamera.fromFieldOfView(center=(640.0, 480.0), radius=480.0, fov=190.0, b=b_r2 / 0.48 ** 2)
    px1, px2, _, R, t = speed.make_data(cam, n, 0.0, 0.0, seed)
    E = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]]) @ R
    return cam, px1, px2, E / np.linalg.norm(E)


@pytest.mark.parametrize("n", [9, 15])
@pytest.mark.parametrize("b_r2", [-0.2, 0.0, 0.2])
def test_exact_sample_linearised_at_the_truth_gives_the_true_lens_and_e(n, b_r2):
    cam, px1, px2, E = _data(b_r2, n, 3 + n)
    sols = cvomni.solveOmniMinimal(px1, px2, cam)
    assert sols
    c, Es = min(sols, key=lambda s: abs(s[0].b - cam.b))
    assert abs(c.b - cam.b) * 0.48 ** 2 < 1e-7
    assert abs(c.a - cam.a) / cam.a < 1e-7
    assert min(np.linalg.norm(Es - E), np.linalg.norm(Es + E)) < 1e-6
    assert c.center == cam.center and c.radius == cam.radius
    for c, Es in sols:
        assert Es.shape == (3, 3) and abs(np.linalg.norm(Es) - 1) < 1e-12


def test_bad_input_raises():
    cam, px1, px2, _ = _data(0.0, 15, 1)
    with pytest.raises(ValueError, match="9 correspondences"):
        cvomni.solveOmniMinimal(px1[:10], px2[:10], cam)
    with pytest.raises(ValueError):
        cvomni.solveOmniMinimal(px1[:9], px2[:10], cam)
    bad = px1[:9].copy()
    bad[2, 0] = np.nan
    with pytest.raises(ValueError):
        cvomni.solveOmniMinimal(bad, px2[:9], cam)
    with pytest.raises(TypeError):
        cvomni.solveOmniMinimal(px1[:9], px2[:9], "camera")
    # a degenerate sample (one point repeated) has no solution
    assert cvomni.solveOmniMinimal(np.repeat(px1[:1], 9, 0), np.repeat(px2[:1], 9, 0), cam) == []
