"""Shared fixtures of the cvomni Python tests. Run with PYTHONPATH=<build>/python (make test does)."""

import pytest

import cvomni


@pytest.fixture
def cam183():
    return cvomni.OmniCamera.fromViewField(center=(640.5, 480.25), radius=470.0, fov=183.0)


@pytest.fixture
def cam220():
    # a 220-degree division lens with b != 0
    return cvomni.OmniCamera.fromFieldOfView(center=(512.0, 512.0), radius=500.0, fov=220.0, b=-0.4)
