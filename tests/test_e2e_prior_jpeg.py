"""The view-angle prior on JPEG frames: a right --fov is kept, a wrong one is dropped.

The case: a 183-degree turntable of 6 frames 10 degrees apart, 384 px, 1 sample per pixel, saved as JPEG of quality
95 by cv2.imwrite. JPEG's errors are not the independent pixel noise the prior's test assumes, and on such frames
the images alone leave the view angle in a curved valley; a right --fov must still be used, and one 17 degrees off
must still be refused (the control: without it a test that never drops the prior would pass). The same on a
u-shape path, where a right prior was dropped for a view angle of 65 degrees."""

import subprocess

import pytest

from conftest import render
from cvomni.calibrate import load_json

cv2 = pytest.importorskip("cv2")

FOV = 183.0


# (motion, step, seed, JPEG quality): the turntable of the report, and a u-shape path of 6 frames 5 cm apart whose
# images alone fell to a view angle of 65 degrees at quality 90 (its jackknife, from 6 groups, read as normal).
CASES = [("turntable", 10.0, 0, 95), ("turntable", 10.0, 2, 95), ("u-shape", 0.05, 0, 90)]


@pytest.fixture(scope="module", params=CASES, ids=["turntable-seed0", "turntable-seed2", "u-shape-seed0-q90"])
def jpeg_frames(request, omni_render, tmp_path_factory):
    motion, step, seed, quality = request.param
    work = tmp_path_factory.mktemp(f"jpeg-{motion}{seed}")
    out = render(omni_render, work / "render", frames=6, step=step, size=384, fov=FOV, b=0.0, spp=1, seed=seed,
                 motion=motion)
    jpeg = work / "jpeg"
    jpeg.mkdir()
    for png in sorted((out / "images").glob("*.png")):
        assert cv2.imwrite(str(jpeg / (png.stem + ".jpg")), cv2.imread(str(png)), [cv2.IMWRITE_JPEG_QUALITY, quality])
    return motion, jpeg


def calibrate(omni_calibrate, images, fov, out):
    proc = subprocess.run([omni_calibrate, "--images", str(images), "--fov", str(fov), "--out", str(out)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return proc.stderr, load_json(out)["camera"]["fov_deg"]


def test_a_right_fov_is_kept_on_jpeg_frames(jpeg_frames, omni_calibrate, tmp_path):
    stderr, fov = calibrate(omni_calibrate, jpeg_frames[1], FOV, tmp_path / "calib.json")
    assert "the prior was not used" not in stderr, stderr
    assert abs(fov - FOV) < 0.5, fov


def test_a_wrong_fov_is_still_dropped_on_jpeg_frames(jpeg_frames, omni_calibrate, tmp_path):
    motion, images = jpeg_frames
    if motion != "turntable":
        pytest.skip("the u-shape path's 6 frames do not refute a prior 17 degrees off (their jackknife of the view "
                    "angle is wide): the prior is kept there, as it must be where the images cannot tell")
    stderr, fov = calibrate(omni_calibrate, images, FOV + 17, tmp_path / "calib.json")
    assert "the prior was not used" in stderr, stderr
    assert abs(fov - (FOV + 17)) > 10, fov
