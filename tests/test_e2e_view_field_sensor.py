"""omni_calibrate on view fields as real sensors give them: the rendered turntable with the camera's body painted
over a third of the rim (static over the frames), with a user mask (--mask, mask.png in the folder), and with every
frame showing only a sixth of the rim (the frames together give the field). The bounds: the view field's centre
within 0.5 px and its radius within 0.2 % of the truth."""

import re
import shutil
import subprocess

import cv2
import numpy as np
import pytest

from conftest import TURNTABLE
from cvomni.calibrate import load_json


def polar(shape, centre, radius):
    """Normalised radius and azimuth (degrees, v down) of every pixel centre."""
    v, u = np.mgrid[0:shape[0], 0:shape[1]].astype(np.float64) + 0.5
    du, dv = u - centre[0], v - centre[1]
    return np.hypot(du, dv) / radius, np.degrees(np.arctan2(dv, du)) % 360.0


def body_mask(shape, centre, radius, az0=200.0, span=120.0, depth=0.3):
    """The body: over the azimuths [az0, az0 + span), deeper in the middle of the arc, inside the field."""
    rho, az = polar(shape, centre, radius)
    t = ((az - az0) % 360.0) / span
    inside = (t < 1.0) & (rho <= 1.0)
    bulge = np.sqrt(np.clip(np.sin(np.pi * np.clip(t, 0, 1)), 0, None))
    return inside & (rho > 1.0 - depth * bulge)


def paint_body(img, body):
    """A grey, textured body (the same pixels in every frame)."""
    v, u = np.nonzero(body)
    pattern = 0.5 + 0.35 * np.sin(0.21 * u + 0.5 * np.sin(0.13 * v)) * np.cos(0.17 * v)
    out = img.copy()
    out[v, u] = np.clip(90.0 * pattern, 0, 255)[:, None]
    return out


def run(omni_calibrate, images, out, *extra):
    return subprocess.run([omni_calibrate, "--images", str(images), "--fov", str(TURNTABLE["fov"]), "--out",
                           str(out), "--seed", "0", *extra],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)


def field_error(calib, gt):
    c = np.array(calib["camera"]["center"], dtype=float)
    c0 = np.array(gt["camera"]["center"], dtype=float)
    r, r0 = calib["camera"]["radius"], gt["camera"]["radius"]
    return float(np.linalg.norm(c - c0)), abs(r - r0) / r0


def static_share(stderr):
    m = re.search(r"static pixels \(the camera body[^:]*\): ([0-9.]+) %", stderr)
    return float(m.group(1)) if m else 0.0


@pytest.fixture(scope="module")
def truth(turntable):
    return load_json(turntable / "ground_truth.json")


def frames_of(turntable):
    return sorted((turntable / "images").glob("*.png"))


def test_static_body_is_found_and_left_out(turntable, truth, omni_calibrate, tmp_path):
    c, R = truth["camera"]["center"], truth["camera"]["radius"]
    images = tmp_path / "images"
    images.mkdir()
    body = None
    for f in frames_of(turntable):
        img = cv2.imread(str(f), cv2.IMREAD_COLOR)
        body = body_mask(img.shape[:2], c, R) if body is None else body
        cv2.imwrite(str(images / f.name), paint_body(img, body))
    proc = run(omni_calibrate, images, tmp_path / "calib.json")
    assert proc.returncode == 0, proc.stderr
    dc, dr = field_error(load_json(tmp_path / "calib.json"), truth)
    assert dc < 0.5 and dr < 0.002, (dc, dr)
    # Control: the body is what the static pixels are (the same images without it: far fewer).
    plain = run(omni_calibrate, turntable / "images", tmp_path / "plain.json")
    assert plain.returncode == 0, plain.stderr
    body_share = 100.0 * body.mean()
    print(f"static pixels with the body {static_share(proc.stderr):.1f} %, without {static_share(plain.stderr):.1f} "
          f"%, the body {body_share:.1f} %")
    assert static_share(proc.stderr) > static_share(plain.stderr) + 0.8 * body_share


def test_mask_png_in_the_folder_and_mask_flag(turntable, truth, omni_calibrate, tmp_path):
    c, R = truth["camera"]["center"], truth["camera"]["radius"]
    images = tmp_path / "images"
    shutil.copytree(turntable / "images", images)
    shape = cv2.imread(str(frames_of(turntable)[0])).shape[:2]
    usable = np.where(body_mask(shape, c, R), 0, 255).astype(np.uint8)
    cv2.imwrite(str(images / "mask.png"), usable)
    proc = run(omni_calibrate, images, tmp_path / "calib.json")
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"mask .*mask\.png: [0-9.]+ % of the pixels usable", proc.stderr), proc.stderr
    assert f"reading {TURNTABLE['frames']} images" in proc.stderr  # mask.png is not a frame
    dc, dr = field_error(load_json(tmp_path / "calib.json"), truth)
    assert dc < 0.5 and dr < 0.002, (dc, dr)

    # --mask FILE wins over mask.png; a wrong one is refused naming the flag.
    bad = tmp_path / "small.png"
    cv2.imwrite(str(bad), np.full((10, 10), 255, np.uint8))
    proc = run(omni_calibrate, images, tmp_path / "x.json", "--mask", str(bad))
    assert proc.returncode != 0 and "the mask is 10x10" in proc.stderr, proc.stderr
    assert not (tmp_path / "x.json").exists()
    proc = run(omni_calibrate, images, tmp_path / "x.json", "--mask", str(tmp_path / "missing.png"))
    assert proc.returncode != 0 and "--mask" in proc.stderr and "not a file" in proc.stderr, proc.stderr
    empty = tmp_path / "empty.png"
    cv2.imwrite(str(empty), np.zeros(shape, np.uint8))
    proc = run(omni_calibrate, images, tmp_path / "x.json", "--mask", str(empty))
    assert proc.returncode != 0 and "marks no pixel as usable" in proc.stderr, proc.stderr


def test_frames_together_where_no_frame_shows_the_field(turntable, truth, omni_calibrate, tmp_path):
    # Every frame black beyond 75 % of the radius except over a sixth of the rim, turning from frame to frame.
    c, R = truth["camera"]["center"], truth["camera"]["radius"]
    images = tmp_path / "images"
    images.mkdir()
    for k, f in enumerate(frames_of(turntable)):
        img = cv2.imread(str(f), cv2.IMREAD_COLOR)
        rho, az = polar(img.shape[:2], c, R)
        dark = (rho > 0.75) & (((az - 60.0 * k) % 360.0) >= 60.0)
        img[dark] = 0
        cv2.imwrite(str(images / f.name), img)
    proc = run(omni_calibrate, images, tmp_path / "calib.json")
    assert proc.returncode == 0, proc.stderr
    assert "images together" in proc.stderr, proc.stderr
    dc, dr = field_error(load_json(tmp_path / "calib.json"), truth)
    print(f"frames together: centre error {dc:.3f} px, radius error {100 * dr:.4f} %")
    assert dc < 0.5 and dr < 0.002, (dc, dr)
