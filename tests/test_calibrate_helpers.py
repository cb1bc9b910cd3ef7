"""The evaluation helpers of cvomni.calibrate (plain numpy, used by the end-to-end bounds and the demo) against
the library's OmniCamera, and the motion/angle helpers on hand-made cases."""

import numpy as np

import cvomni
from cvomni.calibrate import (rays_of_pixels, ray_angle_errors, relative_motion, rotation_angle_deg,
                              theta_of_radius, vector_angle_deg)


def rot_y(deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def test_rays_agree_with_the_library_past_90_degrees():
    cam = {"a": 8.0, "b": -1.2, "scale": 1000.0, "center": [300.5, 240.25], "radius": 230.0, "fov_deg": 0}
    lib = cvomni.OmniCamera(cam["a"], cam["b"], cam["center"], cam["radius"], 225.0)
    rng = np.random.default_rng(1)
    ang = rng.uniform(0, 2 * np.pi, 500)
    rad = np.sqrt(rng.uniform(0, 1, 500)) * cam["radius"]
    px = np.column_stack([cam["center"][0] + rad * np.cos(ang), cam["center"][1] + rad * np.sin(ang)])
    assert np.allclose(rays_of_pixels(cam, px), lib.pixelsToRays(px), atol=1e-12)
    assert np.isclose(theta_of_radius(cam, 230.0), lib.theta(230.0))
    assert np.degrees(theta_of_radius(cam, 230.0)) > 90


def test_ray_angle_error_of_a_scaled_lens():
    true = {"a": 6.0, "b": 0.0, "center": [256.0, 256.0], "radius": 245.0}
    est = dict(true, a=6.0 * 1.01)  # theta 1 % larger everywhere: the error grows to 1 % of theta_max at the rim
    err = ray_angle_errors(est, true, step=3.0)
    assert np.isclose(err.max(), np.degrees(0.01 * 6.0 * 0.245), rtol=0.01)
    assert err.min() < 0.01
    assert ray_angle_errors(true, true).max() < 1e-9


def test_relative_motion_and_angles():
    R1, t1 = rot_y(10), np.array([0.1, 0.0, -0.2])
    R2, t2 = rot_y(25), np.array([0.3, 0.1, -0.2])
    R, t = relative_motion(R1, t1, R2, t2)
    X = np.array([0.4, -0.3, 2.0])  # a world point: X_2 = R X_1 + |t| t
    X1, X2 = R1 @ X + t1, R2 @ X + t2
    s = np.linalg.norm(t2 - R @ t1)
    assert np.allclose(R @ X1 + s * t, X2)
    assert np.isclose(np.linalg.norm(t), 1.0)
    assert np.isclose(rotation_angle_deg(R, np.eye(3)), 15.0)
    assert np.isclose(vector_angle_deg([1, 0, 0], [0, 1, 0]), 90.0)
    assert np.isclose(vector_angle_deg([1, 0, 0], [-1, 1e-9, 0]), 180.0, atol=1e-6)
