"""omni_convert: a calibration file of one tool into another's, printing the fit error and the angle held; bad input
is an error naming the file (exit code 1) or the flag (exit code > 1), and nothing is written."""

import json
import subprocess

import numpy as np
import pytest

import cvomni
from cvomni.calibrate import find_executable

from conftest import build_folder

if not hasattr(cvomni, "readCamera"):  # TEMPORARY: until the lens models are on this branch
    pytest.skip("omni_convert needs the lens models", allow_module_level=True)


@pytest.fixture(scope="module")
def omni_convert():
    return find_executable("omni_convert", build_folder())


@pytest.fixture
def calib(tmp_path):
    """A calib.json of omni_calibrate before image sizes were recorded: a division lens, 183 degrees."""
    cam = cvomni.OmniCamera.fromFieldOfView(center=(320.5, 240.5), radius=230.0, fov=183.0, b=-1.0)
    p = tmp_path / "calib.json"
    p.write_text(json.dumps({"camera": {"a": cam.a, "b": cam.b, "scale": cam.scale, "center": list(cam.center),
                                        "radius": cam.radius, "fov_deg": cam.fov}, "pairs": [], "poses": []}))
    return p, cam


def run(*args):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=120)


def test_convert_to_kalibr_then_colmap(omni_convert, calib, tmp_path):
    p, cam = calib
    r = run(omni_convert, p, tmp_path / "camchain.yaml", "--to", "kalibr", "--size", 640, 480)
    assert r.returncode == 0, r.stderr
    assert "model mei, from division" in r.stdout and "max angular error" in r.stdout
    err = float(r.stdout.split("max angular error ")[1].split(" deg")[0])
    assert 0 < err < 0.05
    k = cvomni.readCamera(tmp_path / "camchain.yaml")
    assert k.model == "mei" and (k.width, k.height) == (640, 480)
    r = run(omni_convert, tmp_path / "camchain.yaml", tmp_path / "cameras.txt", "--to", "colmap")
    assert r.returncode == 0, r.stderr
    assert "model kb, from mei" in r.stdout and "rays held up to 90.00 deg" in r.stdout
    assert (tmp_path / "cameras.txt").read_text().splitlines()[-1].startswith("1 OPENCV_FISHEYE 640 480 ")


def test_errors_name_the_file_or_the_flag(omni_convert, calib, tmp_path):
    p, _ = calib
    r = run(omni_convert, p, tmp_path / "out.yaml", "--to", "kalibr")  # no image size in this calib.json
    assert r.returncode == 1 and "needs the image size" in r.stderr
    r = run(omni_convert, p, tmp_path / "out.yaml", "--to", "matlab")
    assert r.returncode > 1 and "--to" in r.stderr
    r = run(omni_convert, tmp_path / "missing.json", tmp_path / "out.yaml", "--to", "kalibr")
    assert r.returncode == 1 and "missing.json" in r.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("cam0:\n  camera_model: omni\n  distortion_model: radtan\n  intrinsics: [1.0, 2.0]\n")
    r = run(omni_convert, bad, tmp_path / "out.txt", "--to", "colmap")
    assert r.returncode == 1 and "bad.yaml" in r.stderr and "cam0." in r.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["bad.yaml", "calib.json"]


def test_omni_calibrate_exports(omni_calibrate, turntable, tmp_path):
    """--export FORMAT:PATH (repeatable) after calib.json: the files are the calibrated lens, with the fit error."""
    out = tmp_path / "calib.json"
    r = run(omni_calibrate, "--images", turntable / "images", "--fov", 183, "--out", out, "--max-features", 1500,
            "--export", f"kalibr:{tmp_path / 'camchain.yaml'}", "--export", f"colmap:{tmp_path / 'cameras.txt'}")
    assert r.returncode == 0, r.stderr
    assert "exported" in r.stderr and "(kalibr, model mei)" in r.stderr and "(colmap, model kb)" in r.stderr
    calib = cvomni.readCamera(out)
    k = cvomni.readCamera(tmp_path / "camchain.yaml")
    c = cvomni.readCamera(tmp_path / "cameras.txt")
    assert (k.width, k.height) == (c.width, c.height) == (448, 448)
    # the exported lenses' rays are the calibrated lens's, near the axis and at 80 degrees
    px = np.array([[calib.center[0], calib.center[1]], [calib.center[0] + calib.radiusOf(np.radians(80.0)),
                                                        calib.center[1]]])
    for cam in (k, c):
        d = np.degrees(np.arccos(np.clip(np.sum(cam.pixelsToRays(px) * calib.pixelsToRays(px), 1), -1, 1)))
        assert d.max() < 0.05
    r = run(omni_calibrate, "--images", turntable / "images", "--fov", 183, "--out", tmp_path / "c2.json",
            "--export", "matlab:x.m")
    assert r.returncode == 1 and "unknown format 'matlab'" in r.stderr and not (tmp_path / "c2.json").exists()
