"""Shared fixtures of the cvomni Python tests. Run with PYTHONPATH=<build>/python (make test does)."""

import numpy as np
import pytest

import cvomni


def requires(name):
    """Skip marker for a binding whose C++ definition has not landed in the library yet."""
    return pytest.mark.skipif(not hasattr(cvomni, name), reason=f"cvomni.{name} is not bound in this build")


@pytest.fixture
def cam183():
    return cvomni.OmniCamera.fromViewField(center=(640.5, 480.25), radius=470.0, fov=183.0)


@pytest.fixture
def cam220():
    # a 220-degree division lens with b != 0
    return cvomni.OmniCamera.fromFieldOfView(center=(512.0, 512.0), radius=500.0, fov=220.0, b=-0.4)


def disc_grid(camera, step=7.0, inside=1.0):
    """Pixels on a square grid inside the view field up to `inside` * radius, plus points on the rim."""
    cx, cy = camera.center
    r = camera.radius * inside
    xs = np.arange(-r, r + step, step)
    u, v = np.meshgrid(xs, xs)
    keep = u**2 + v**2 <= r**2
    grid = np.stack([u[keep] + cx, v[keep] + cy], axis=1)
    phi = np.linspace(0, 2 * np.pi, 360, endpoint=False)
    rim = np.stack([cx + r * np.cos(phi), cy + r * np.sin(phi)], axis=1)
    return np.concatenate([grid, rim])
