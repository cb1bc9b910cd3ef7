"""cvomni.calibrateImages and calibrate_folder: the whole chain on a small synthetic sequence (a fisheye turning in a
world of random blocks, rendered with numpy from the division model written out in test_images.py), and bad input:
an empty folder, an unreadable file, images of different sizes, options out of range."""

import json
import os
import math

import numpy as np
import pytest

import cvomni
from cvomni.calibrate import CalibrationError, calibrate_folder
from cvomni.folder_lock import FolderLock, FolderLockedError
from test_images import a_for, block_scene, lens_rays, render_fisheye, rot_x, rot_y

cv2 = pytest.importorskip("cv2")

SIZE = (400, 400)
CENTER, RADIUS, FOV, B = (200.5, 199.5), 188.0, 190.0, -0.4
FRAMES, STEP = 4, 12.0


def pose(k):
    return rot_x(3.0 * k) @ rot_y(STEP * k)


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    folder = tmp_path_factory.mktemp("calibrate_images") / "images"
    folder.mkdir()
    tex = block_scene(20261224, shape=(120, 240))
    a = a_for(FOV, RADIUS, B)
    for k in range(FRAMES):
        img = render_fisheye(SIZE, a, B, CENTER, RADIUS, tex, R_cw=pose(k))
        cv2.imwrite(str(folder / f"{k:06d}.png"), np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8))
    return folder


def max_ray_error_deg(camera):
    """The largest angle between the camera's rays and the written-out lens's, over 98 % of the view field."""
    g = np.arange(-RADIUS, RADIUS, 9.0)
    u, v = np.meshgrid(CENTER[0] + g, CENTER[1] + g)
    keep = np.hypot(u - CENTER[0], v - CENTER[1]) <= 0.98 * RADIUS
    u, v = u[keep], v[keep]
    truth, _ = lens_rays(u, v, a_for(FOV, RADIUS, B), B, CENTER, RADIUS)
    est = camera.pixelsToRays(np.column_stack([u, v]))
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(est, truth), axis=1), np.sum(est * truth, axis=1))).max())


def angle_deg(R):
    return math.degrees(math.acos(min(1.0, max(-1.0, (np.trace(R) - 1) / 2))))


def test_the_lens_and_the_rotations_of_a_synthetic_sequence(sequence, tmp_path):
    reports = []
    r = cvomni.calibrateImages(sequence, FOV, seed=0, progress=reports.append)
    assert [f.name for f in r.frames] == [f"{k:06d}.png" for k in range(FRAMES)]
    assert all(f.posed and f.unposedReason == "" for f in r.frames)
    assert r.imageSize == SIZE and r.camera.width == SIZE[0] and not r.keyframes
    assert abs(r.viewField["radius"] - RADIUS) < 1.5 and np.hypot(*np.subtract(r.viewField["center"], CENTER)) < 1.0
    assert max_ray_error_deg(r.camera) < 0.5
    assert len(r.pairs) == FRAMES - 1
    for p in r.pairs:
        truth = pose(p.j) @ pose(p.i).T
        assert angle_deg(truth) > 12 and angle_deg(p.R @ truth.T) < 1.0, (p, angle_deg(p.R @ truth.T))
    # the progress: CalibrateProgress objects, stages first
    assert reports[0].kind == cvomni.CALIBRATE_STAGE and "reading 4 images" in reports[0].message
    assert sum(p.kind == cvomni.CALIBRATE_ITEM for p in reports) >= 2 * FRAMES
    # calib.json, as omni_calibrate writes it; calibrate_folder writes the same file
    calib = json.loads(r.json())
    assert [p["index"] for p in calib["poses"]] == list(range(FRAMES)) and calib["camera"]["width"] == SIZE[0]
    cvomni.writeCalibration(r, tmp_path / "calib.json")
    assert (tmp_path / "calib.json").read_text() == r.json()
    assert calibrate_folder(sequence, FOV, tmp_path / "folder.json", seed=0, undistort=tmp_path / "views") == calib
    assert (tmp_path / "folder.json").read_text() == r.json()
    # and omni_calibrate --undistort's views: 100 degrees square and the whole sphere 2:1, the short side of the input
    for k in range(FRAMES):
        persp = cv2.imread(str(tmp_path / "views" / f"{k:06d}_perspective.png"))
        equi = cv2.imread(str(tmp_path / "views" / f"{k:06d}_equirect.png"))
        assert persp.shape == (400, 400, 3) and equi.shape == (400, 800, 3)
        assert persp.mean() > 50 and 0.3 < (equi.max(axis=2) > 0).mean() < 0.7  # 190 of 360 degrees of longitude


def test_calibrate_folder_replaces_no_device_and_respects_the_lock(sequence, tmp_path):
    # --out and the undistorted views go through the one Python writer: a FIFO is refused before any work, and the
    # undistort folder held by a live run (this process's lock) is refused too; nothing is written then
    fifo = tmp_path / "calib.json"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="out '.*calib.json' exists and is a FIFO"):
        calibrate_folder(sequence, FOV, fifo, seed=0)
    assert fifo.is_fifo()
    views = tmp_path / "views"
    with FolderLock(views, tool="holder"):
        with pytest.raises(FolderLockedError, match="in use by another run"):
            calibrate_folder(sequence, FOV, tmp_path / "out.json", seed=0, undistort=views)
        assert sorted(p.name for p in views.iterdir()) == [".cvomni.lock"]
    assert not (tmp_path / "out.json").exists()


def test_a_given_view_field_and_keyframes(sequence):
    r = cvomni.calibrateImages(str(sequence), FOV, center=CENTER, radius=RADIUS, keyframeStep=0.0, bundle=False)
    assert r.keyframes and r.numInputFrames == FRAMES and len(r.frames) == FRAMES
    assert r.viewField["center"] == CENTER and r.viewField["radius"] == RADIUS and not r.bundleAdjusted
    assert len(r.pairs) > FRAMES - 1  # keyframes up to 3 apart
    assert "keyframes" in json.loads(r.json())


def test_a_progress_callable_that_raises_stops_the_calibration(sequence):
    def stop(p):
        if p.kind == cvomni.CALIBRATE_ITEM:
            raise RuntimeError("stopped by the caller")

    with pytest.raises(RuntimeError, match="stopped by the caller"):
        cvomni.calibrateImages(sequence, FOV, progress=stop)
    with pytest.raises(TypeError, match="progress must be a callable"):
        cvomni.calibrateImages(sequence, FOV, progress=3)


def test_bad_folders_and_files(sequence, tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        cvomni.calibrateImages(tmp_path / "missing", FOV)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match=r"\(the folder is empty\)"):
        cvomni.calibrateImages(empty, FOV)
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "000000.png").write_bytes((sequence / "000000.png").read_bytes())
    (broken / "000001.png").write_text("not a PNG")
    with pytest.raises(ValueError, match="cannot read '.*000001.png'"):
        cvomni.calibrateImages(broken, FOV)
    sizes = tmp_path / "sizes"
    sizes.mkdir()
    (sizes / "000000.png").write_bytes((sequence / "000000.png").read_bytes())
    cv2.imwrite(str(sizes / "000001.png"), np.zeros((100, 120, 3), np.uint8))
    with pytest.raises(ValueError, match="the images differ in size: '000000.png' is 400x400 but '000001.png' is 120x100"):
        cvomni.calibrateImages(sizes, FOV)
    # calibrate_folder: the library's message, as a CalibrationError (a RuntimeError, as when it ran the tool)
    with pytest.raises(RuntimeError, match="the images differ in size"):
        calibrate_folder(sizes, FOV, tmp_path / "never.json")
    assert not (tmp_path / "never.json").exists()
    with pytest.raises(ValueError, match="at least two images"):
        cvomni.calibrateImages([str(sequence / "000000.png")], FOV)
    with pytest.raises(TypeError, match="images must be a folder"):
        cvomni.calibrateImages(42, FOV)
    with pytest.raises(ValueError, match="does not exist"):
        cvomni.calibrateVideo(tmp_path / "missing.mp4", FOV)


@pytest.mark.parametrize("kwargs, message", [
    (dict(fov=0.0), "--fov must be the lens's full view angle"),
    (dict(fov=190.0, fovSigma=float("nan")), "--fov-sigma must be a finite number"),
    (dict(fov=190.0, approach=7), r"--approach must be 1, 2 or 3 \(got 7\)"),
    (dict(fov=190.0, lensModel="fisheye"), "--lens-model 'fisheye'"),
    (dict(fov=190.0, threshold=-2.0), "--threshold must be"),
    (dict(fov=190.0, keyframeStep=120.0), r"--keyframe-step must be in \[0, 90\)"),
    (dict(fov=190.0, center=(10, 10)), "center and radius go together"),
    (dict(fov=190.0, center=(10, 10), radius=-1.0), "radius must be a positive number"),
    (dict(fov=190.0, mask=np.zeros((4, 4, 3), np.uint8)), "mask must be a 2-d array"),
])
def test_options_out_of_range(sequence, kwargs, message):
    fov = kwargs.pop("fov")
    with pytest.raises(ValueError, match=message):
        cvomni.calibrateImages(sequence, fov, **kwargs)


def test_a_mask_of_another_size(sequence):
    with pytest.raises(ValueError, match="the mask is 10x10 but the images are 400x400"):
        cvomni.calibrateImages(sequence, FOV, mask=np.ones((10, 10), np.uint8))
