"""cvomni.KeyframeSelector (opencv2/omni/keyframes.hpp) from Python: a checkerboard sphere seen through a 183-degree
lens (cvomni's own pixelsToRays), turning 1 degree a frame about the vertical axis."""

import numpy as np
import pytest

import cvomni

SIZE, CENTER, RADIUS, FOV = 200, (100.0, 100.0), 95.0, 183.0


def frame(camera, deg):
    u, v = np.meshgrid(np.arange(SIZE) + 0.5, np.arange(SIZE) + 0.5)
    px = np.column_stack([u.ravel(), v.ravel()])
    inside = np.hypot(px[:, 0] - CENTER[0], px[:, 1] - CENTER[1]) <= RADIUS
    rays = camera.pixelsToRays(px[inside])
    a = np.radians(deg)
    R_cw = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    d = rays @ R_cw  # world directions: R_cw^T ray
    lon, lat = np.degrees(np.arctan2(d[:, 0], d[:, 2])), np.degrees(np.arcsin(np.clip(d[:, 1], -1, 1)))
    checker = (np.floor(lon / 12) + np.floor(lat / 12)) % 2
    img = np.zeros(SIZE * SIZE, np.uint8)
    img[inside] = (40 + 180 * checker).astype(np.uint8)
    return img.reshape(SIZE, SIZE)


def test_keyframes_of_a_turning_camera():
    cam = cvomni.OmniCamera.fromViewField(CENTER, RADIUS, FOV)
    sel = cvomni.KeyframeSelector(cam, minAngle=4.0)
    decisions = [sel.add(frame(cam, k)) for k in range(20)]
    assert decisions[0]["keyframe"] and decisions[0]["reason"] == "first"
    assert sel.frames == 20
    keys = sel.keyframes
    assert keys == [d["frame"] for d in decisions if d["keyframe"]]
    assert 3 <= len(keys) <= 6, keys  # 4 to 8 frames apart: a rotation moves the median ray by 0.5 to 1 of its angle
    for d in decisions[1:]:
        assert (d["medianAngle"] >= 4.0) == (d["reason"] == "angle"), d
    # a still camera: the first frame only
    still = cvomni.KeyframeSelector(cam)
    for _ in range(5):
        d = still.add(frame(cam, 0))
        assert d["medianAngle"] < 0.01
    assert still.keyframes == [0]


def test_bad_input_says_what_was_wrong():
    cam = cvomni.OmniCamera.fromViewField(CENTER, RADIUS, FOV)
    with pytest.raises(ValueError, match="minAngle must be in"):
        cvomni.KeyframeSelector(cam, minAngle=0)
    sel = cvomni.KeyframeSelector(cam)
    sel.add(frame(cam, 0))
    with pytest.raises(ValueError, match="is 100x100 but the first was 200x200"):
        sel.add(np.zeros((100, 100), np.uint8))
