"""End to end: the undistorted views omni_calibrate --undistort writes (with the lens it estimated from the images)
against direct renders of the same pose by a pinhole and an equirectangular camera (omni_render --model pinhole /
equirect, same scene seed, frame 0 of the turntable).

Measure: normalised cross-correlation (NCC) of the grey values over the valid region (where the undistorted view
has image content, a band of 4 px at its boundary excluded). The two images differ by resampling (bilinear from a
fisheye whose pixels are coarser than the perspective view's), by the renderers' own sampling, and by the lens
estimate. Bounds: with the estimated lens NCC > 0.8 (perspective) and > 0.85 (panorama): about what a lens within
the end-to-end bound of 1 degree gives (1 degree is 3-6 px at the rim of the 100-degree view). With the true lens
(cvomni.undistortImage) NCC > 0.95 and > 0.9 (measured 0.962 and 0.988), and the control: the same view shifted
by 4 px falls below the bound, so the bound does detect a misplaced view. samples/undistort.py (numpy, from
calib.json) is held to the same bounds (measured 0.960 and 0.986; turned by 3 degrees its perspective view gave
0.525)."""

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import cvomni

from conftest import SAMPLES, TURNTABLE, render

# The NCC bounds with the estimated lens (see above).
PERSPECTIVE_NCC, EQUIRECT_NCC = 0.8, 0.85


def grey(path):
    return np.asarray(Image.open(path).convert("L"), dtype=np.float64)


def erode(mask, k):
    """Binary erosion by a (2k+1) square, in numpy."""
    m = mask.copy()
    for _ in range(k):
        e = m.copy()
        e[1:, :] &= m[:-1, :]
        e[:-1, :] &= m[1:, :]
        e[:, 1:] &= m[:, :-1]
        e[:, :-1] &= m[:, 1:]
        m = e
    return m


def ncc(a, b, mask):
    x, y = a[mask] - a[mask].mean(), b[mask] - b[mask].mean()
    return float((x * y).sum() / np.sqrt((x * x).sum() * (y * y).sum()))


@pytest.fixture(scope="module")
def direct(omni_render, tmp_path_factory):
    """Frame 0 of the same turntable seen by a 100-degree pinhole and by an equirectangular camera."""
    base = tmp_path_factory.mktemp("direct")
    s = TURNTABLE["size"]
    common = dict(frames=1, step=TURNTABLE["step"], fov=0, b=0, spp=TURNTABLE["spp"], seed=TURNTABLE["seed"])
    pin = render(omni_render, base / "pinhole", **{**common, "fov": 100.0, "size": s}, model="pinhole")
    equi = render(omni_render, base / "equirect", **{**common, "fov": 360.0, "size": 2 * s}, model="equirect",
                  height=s)
    return pin / "images" / "000000.png", equi / "images" / "000000.png"


def test_perspective_view_matches_a_pinhole_render(calibrated, direct):
    view = grey(calibrated["undistorted"] / "000000_perspective.png")
    ref = grey(direct[0])
    assert view.shape == ref.shape == (TURNTABLE["size"], TURNTABLE["size"])
    valid = erode(view > 0, 4)
    assert valid.mean() > 0.9  # a 100-degree view lies inside a 183-degree field
    score = ncc(view, ref, valid)
    print(f"estimated lens, perspective: NCC {score:.3f}")
    assert score > PERSPECTIVE_NCC, f"NCC {score:.3f}"


def test_equirectangular_view_matches_an_equirect_render(calibrated, direct):
    view = grey(calibrated["undistorted"] / "000000_equirect.png")
    ref = grey(direct[1])
    s = TURNTABLE["size"]
    assert view.shape == ref.shape == (s, 2 * s)
    valid = erode(view > 0, 4)
    # the fisheye sees 183 of 360 degrees of longitude: about half of the panorama
    assert 0.4 < valid.mean() < 0.6
    score = ncc(view, ref, valid)
    print(f"estimated lens, equirectangular: NCC {score:.3f}")
    assert score > EQUIRECT_NCC, f"NCC {score:.3f}"


def test_the_undistort_sample_matches_the_direct_renders(calibrated, direct, tmp_path):
    # samples/undistort.py, the numpy version a user copies from, with the calib.json omni_calibrate wrote: its
    # perspective view (100 degrees, straight ahead) and its panorama against the direct renders, the bounds above.
    sample = SAMPLES / "undistort.py"
    s = TURNTABLE["size"]
    out = tmp_path / "view"
    image = calibrated["images"] / "000000.png"
    proc = subprocess.run([sys.executable, str(sample), str(calibrated["out"]), str(image), "--fov", "100", "--size",
                           str(s), "--out", str(out)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    for name, ref, shape, bound in (("perspective", direct[0], (s, s), PERSPECTIVE_NCC),
                                    ("equirect", direct[1], (s, 2 * s), EQUIRECT_NCC)):
        view = grey(f"{out}_{name}.png")
        assert view.shape == shape, name
        score = ncc(view, grey(ref), erode(view > 0, 4))
        print(f"samples/undistort.py, {name}: NCC {score:.3f}")
        assert score > bound, f"{name}: NCC {score:.3f}"


@pytest.mark.skipif(not hasattr(cvomni, "undistortImage"), reason="cvomni.undistortImage is not bound")
def test_undistortion_with_the_true_lens_matches_direct_renders(turntable, direct):
    """The same comparison with the renderer's own lens (cvomni.undistortImage): what is left is resampling and
    the renderers' sampling, so the bound is tighter. Separates an undistortion fault from a lens-estimate one."""
    gt = json.loads((turntable / "ground_truth.json").read_text())["camera"]
    cam = cvomni.OmniCamera(gt["a"], gt["b"], gt["center"], gt["radius"], gt["fov_deg"], gt["scale"])
    fisheye = np.asarray(Image.open(turntable / "images" / "000000.png").convert("L"))
    s = TURNTABLE["size"]
    for mode, size, fov, ref, bound in [(cvomni.UNDISTORT_PERSPECTIVE, (s, s), 100.0, direct[0], 0.95),
                                        (cvomni.UNDISTORT_EQUIRECTANGULAR, (2 * s, s), 360.0, direct[1], 0.9)]:
        view = cvomni.undistortImage(fisheye, cam, mode, size, fov=fov).astype(np.float64)
        valid = erode(view > 0, 4)
        score = ncc(view, grey(ref), valid)
        shifted = ncc(view[:, 4:], grey(ref)[:, :-4], valid[:, 4:])
        print(f"true lens, mode {mode}: NCC {score:.3f} over {valid.mean():.0%} of the view, {shifted:.3f} shifted "
              f"by 4 px")
        assert score > bound, f"mode {mode}: NCC {score:.3f}"
        assert shifted < bound - 0.05, f"control: mode {mode}, NCC {shifted:.3f} for a 4 px shift passes too"
