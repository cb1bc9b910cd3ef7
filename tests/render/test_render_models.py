"""omni_render renders through every lens model of cv::omni (--model M --params P1,... and --lens FILE): its
ground truth names the lens, cvomni.readCamera reads it back, and the exact correspondences reproject through that
lens to the pixels written (< 1e-6 px) in both frames."""

import subprocess

import numpy as np
import pytest

import cvomni

from conftest import build_folder
from cvomni.calibrate import find_executable, load_json

try:
    RENDER = find_executable("omni_render", build_folder())
except FileNotFoundError:
    RENDER = None

pytestmark = pytest.mark.skipif(RENDER is None, reason="omni_render is not built")

LENSES = {
    "kb": ("190.97,191.2,128.93,130.9,0.0034823,0.000715,-0.0020532,0.00020293", 256, 256, 195),
    "ds": ("79.14,79.14,128.5,127.6,-0.17213,0.59312", 256, 256, 195),
    "eucm": ("79.0,79.0,127.4,128.4,0.5973,1.1206", 256, 256, 190),
    "mei": ("1.6,345,350,0,160.5,121,-0.2,0.05,0.001,-0.0008", 320, 240, None),
    "ocam": ("120.5,160.2,1.0003,0.0004,-0.0002,5,-65,0,5.6e-3,-3.2e-6,0,115,70,-9,22,5", 320, 240, None),
    "radial_poly": ("84.94,-8.0,12.07,-1.8,0.98,-0.77,1.0", 320, 242, 190),
}


def render(tmp_path, *args):
    out = tmp_path / "out"
    cmd = [str(RENDER), "--scene", "room", "--motion", "side", "--frames", "2", "--step", "0.1", "--spp", "1",
           "--points", "200", "--quiet", "--texture-cache", str(tmp_path / "tex"), "--out", str(out), *args]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


def check_reprojection(out, model):
    gt = load_json(out / "ground_truth.json")
    assert gt["camera"]["model"] == model
    cam = cvomni.readCamera(str(out / "ground_truth.json"))
    assert cam.model == model
    f0, f1 = gt["frames"][0], gt["frames"][1]
    c = np.loadtxt(out / "correspondences" / "000000_000001.txt", ndmin=2)
    assert len(c) >= 50
    for f, cols in ((f0, slice(0, 2)), (f1, slice(2, 4))):
        X = c[:, 4:7] @ np.asarray(f["R_cw"]).T + np.asarray(f["t_cw"])
        px = cam.raysToPixels(X)
        assert np.abs(px - c[:, cols]).max() < 1e-6
    return cam


@pytest.mark.parametrize("model", sorted(LENSES))
def test_renders_through_every_model(tmp_path, model):
    params, w, h, fov = LENSES[model]
    args = ["--model", model, "--params", params, "--width", str(w), "--height", str(h)]
    if fov:
        args += ["--fov", str(fov)]
    out = render(tmp_path, *args)
    cam = check_reprojection(out, model)
    np.testing.assert_allclose(cam.params, [float(v) for v in params.split(",")], rtol=1e-12)
    if fov:
        assert cam.fov == pytest.approx(fov, abs=1e-6)


def test_renders_through_a_lens_file(tmp_path):
    first = render(tmp_path / "a", "--model", "ds", "--params", LENSES["ds"][0], "--width", "256", "--fov", "195")
    again = render(tmp_path / "b", "--lens", str(first / "ground_truth.json"))
    cam = check_reprojection(again, "ds")
    assert cam == cvomni.readCamera(str(first / "ground_truth.json"))


def test_bad_params_are_refused_naming_the_flag(tmp_path):
    out = tmp_path / "x"
    r = subprocess.run([str(RENDER), "--model", "ds", "--params", "1,2,nan,4,5,6", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "--params" in r.stderr
    r = subprocess.run([str(RENDER), "--model", "ds", "--params", "79,79,128,128,-0.17", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "takes 6 parameters" in r.stderr
    r = subprocess.run([str(RENDER), "--model", "kb", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode != 0 and "needs --params" in r.stderr
