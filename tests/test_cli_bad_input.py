"""omni_calibrate on bad input: a clear message on stderr, exit code 1 (2+ for a bad command line), and nothing
written (the output folder is left exactly as it was: no calib.json, no temporary file, no --undistort folder).

Decisions tested here (documented in --help): a file without an image extension among the images is skipped with
a warning (test_e2e_calibration); a file with an image extension that does not decode is an error; a folder with
no image at all is an error."""

import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageDraw


def run(exe, *args):
    return subprocess.run([exe, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=120)


def fisheye_like(path, size, seed=None, value=180, margin=0.04):
    """A bright disc on black (a view field); noise inside when seed is given, flat otherwise."""
    w, h = size
    if seed is None:
        img = Image.new("RGB", size, 0)
        ImageDraw.Draw(img).ellipse([w * margin, h * margin, w * (1 - margin), h * (1 - margin)], fill=(value,) * 3)
    else:
        rng = np.random.default_rng(seed)
        noise = rng.integers(40, 255, size=(h, w, 3), dtype=np.uint8)
        yy, xx = np.mgrid[0:h, 0:w]
        inside = (xx + 0.5 - w / 2) ** 2 + (yy + 0.5 - h / 2) ** 2 <= (0.46 * min(w, h)) ** 2
        noise[~inside] = 0
        img = Image.fromarray(noise)
    img.save(path)


@pytest.fixture
def out_dir(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    return d


def check_failed(proc, out_dir, *phrases, code=1):
    assert proc.returncode == code, f"exit {proc.returncode}, stderr:\n{proc.stderr}"
    err = proc.stderr
    assert "omni_calibrate: error:" in err
    for p in phrases:
        assert p in err, f"{p!r} not in:\n{err}"
    assert list(out_dir.iterdir()) == [], "something was written"


def test_missing_folder(omni_calibrate, tmp_path, out_dir):
    proc = run(omni_calibrate, "--images", tmp_path / "nope", "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "does not exist", "nope")


def test_images_is_a_file(omni_calibrate, tmp_path, out_dir):
    f = tmp_path / "a.png"
    fisheye_like(f, (64, 64))
    proc = run(omni_calibrate, "--images", f, "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "is not a folder")


def test_empty_folder(omni_calibrate, tmp_path, out_dir):
    (tmp_path / "empty").mkdir()
    proc = run(omni_calibrate, "--images", tmp_path / "empty", "--fov", 183, "--out", out_dir / "calib.json",
               "--undistort", out_dir / "views")
    check_failed(proc, out_dir, "no image files", "empty")


def test_folder_of_non_images(omni_calibrate, tmp_path, out_dir):
    d = tmp_path / "docs"
    d.mkdir()
    (d / "readme.txt").write_text("hello")
    (d / "ground_truth.json").write_text("{}")
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "no image files", "2 other file(s) skipped", "skipping 'readme.txt'")


def test_single_image(omni_calibrate, tmp_path, out_dir):
    d = tmp_path / "one"
    d.mkdir()
    fisheye_like(d / "000000.png", (128, 128))
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "only one image", "at least two")


def test_undecodable_image_file(omni_calibrate, tmp_path, out_dir):
    d = tmp_path / "broken"
    d.mkdir()
    fisheye_like(d / "000000.png", (128, 128))
    (d / "000001.png").write_text("this is not a PNG")
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "cannot read", "000001.png")


def test_damaged_exr_header_is_refused_before_decoding(omni_calibrate, tmp_path, out_dir):
    # The fuzzer's input (regressions/image_load): an OpenEXR header whose string attribute claims 2 GB in a 4 KB
    # file. OpenEXR allocated it (2.2 GB) before failing; the header is now checked against the file first.
    d = tmp_path / "exr"
    d.mkdir()
    fisheye_like(d / "000000.png", (128, 128))
    bomb = Path(__file__).resolve().parent.parent / "modules/omni/fuzz/regressions/image_load" / \
        "oom-0e3783349d7c83c5e5a70a9c7361e92189cc2313"
    (d / "000001.exr").write_bytes(bomb.read_bytes())
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "cannot read", "000001.exr", "a damaged OpenEXR header",
                 "'capDate' claims 1996488723 bytes")


def test_images_of_different_sizes(omni_calibrate, tmp_path, out_dir):
    d = tmp_path / "sizes"
    d.mkdir()
    fisheye_like(d / "000000.png", (128, 128), seed=1)
    fisheye_like(d / "000001.png", (128, 128), seed=2)
    fisheye_like(d / "000002.png", (160, 120), seed=3)
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "differ in size", "000000.png' is 128x128", "000002.png' is 160x120")


def test_nothing_matches_flat_images(omni_calibrate, tmp_path, out_dir):
    # A view field but no texture: no keypoints, no matches.
    d = tmp_path / "flat"
    d.mkdir()
    for k in range(3):
        fisheye_like(d / f"{k:06d}.png", (256, 256), value=120 + 30 * k)
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json",
               "--undistort", out_dir / "views")
    check_failed(proc, out_dir, "nothing matches")


def test_view_fields_of_different_lenses(omni_calibrate, tmp_path, out_dir):
    # Two images whose view fields differ: no common lens.
    d = tmp_path / "two_lenses"
    d.mkdir()
    fisheye_like(d / "000000.png", (256, 256), margin=0.04)
    fisheye_like(d / "000001.png", (256, 256), margin=0.2)
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "view fields of the images disagree", "--center X Y --radius R")


def test_one_view_field_differs(omni_calibrate, tmp_path, out_dir):
    # One image of three has another view field: reported and left out of the median (then nothing matches here).
    d = tmp_path / "odd_one"
    d.mkdir()
    for k, margin in enumerate([0.04, 0.04, 0.2]):
        fisheye_like(d / f"{k:06d}.png", (256, 256), margin=margin)
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json")
    check_failed(proc, out_dir, "view field of '000002.png'", "differs from the median", "nothing matches")


def test_nothing_matches_unrelated_images(omni_calibrate, tmp_path, out_dir):
    # Texture, but independent noise in every image: no consistent matches. Either too few survive the ratio and
    # mutual tests, or no lens and motion explain them.
    d = tmp_path / "noise"
    d.mkdir()
    for k in range(3):
        fisheye_like(d / f"{k:06d}.png", (256, 256), seed=10 + k)
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json")
    assert proc.returncode == 1, proc.stderr
    assert ("nothing matches" in proc.stderr) or ("the calibration failed" in proc.stderr), proc.stderr
    assert list(out_dir.iterdir()) == []


def test_unwritable_output(omni_calibrate, tmp_path, out_dir):
    # The output's folder is a regular file (a reliable "cannot write" even as root); checked before any work.
    d = tmp_path / "imgs"
    d.mkdir()
    fisheye_like(d / "000000.png", (64, 64))
    fisheye_like(d / "000001.png", (64, 64))
    blocker = out_dir / "file"
    blocker.write_text("")
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", blocker / "calib.json")
    assert proc.returncode == 1 and "cannot write the output" in proc.stderr, proc.stderr
    assert sorted(p.name for p in out_dir.iterdir()) == ["file"]
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json",
               "--undistort", blocker / "views")
    assert proc.returncode == 1 and "--undistort" in proc.stderr, proc.stderr
    assert sorted(p.name for p in out_dir.iterdir()) == ["file"]


def test_undistort_into_the_images_folder(omni_calibrate, tmp_path, out_dir):
    # The views would become images of the sequence on the next run: refused before any work, nothing written.
    d = tmp_path / "imgs"
    d.mkdir()
    fisheye_like(d / "000000.png", (64, 64))
    fisheye_like(d / "000001.png", (64, 64))
    proc = run(omni_calibrate, "--images", d, "--fov", 183, "--out", out_dir / "calib.json", "--undistort", d / ".")
    check_failed(proc, out_dir, "is the --images folder")
    assert sorted(p.name for p in d.iterdir()) == ["000000.png", "000001.png"]


@pytest.mark.parametrize("args, phrase", [
    (["--fov", "0"], "--fov must be"),
    (["--fov", "400"], "--fov must be"),
    (["--fov", "183", "--threshold", "-1"], "--threshold"),
    (["--fov", "183", "--threshold", "nan"], "--threshold must be a positive number of pixels, or auto"),
    (["--fov", "183", "--threshold", "0"], "--threshold must be a positive number of pixels, or auto"),
    (["--fov", "183", "--threshold", "2px"], "--threshold must be a positive number of pixels, or auto"),
    (["--fov", "183", "--center", "10", "10"], "--center needs --radius"),
    (["--fov", "183", "--radius", "100"], "--radius needs --center"),
    (["--fov", "183", "--fov-sigma", "1e-9"], "--fov-sigma 1e-09 is too small"),
    (["--fov", "183", "--fov-check", "-1"], "--fov-check must be >= 0"),
])
def test_bad_values(omni_calibrate, tmp_path, out_dir, args, phrase):
    (tmp_path / "imgs").mkdir()
    proc = run(omni_calibrate, "--images", tmp_path / "imgs", "--out", out_dir / "calib.json", *args)
    check_failed(proc, out_dir, phrase)


@pytest.mark.parametrize("args, phrase", [
    (["--fov", "183", "--fov-sigma", "nan"], "--fov-sigma: 'nan' is not a number"),
    (["--fov", "183", "--fov-check", "inf"], "--fov-check: 'inf' is not a finite number"),
])
def test_non_finite_values_are_a_bad_command_line(omni_calibrate, tmp_path, out_dir, args, phrase):
    """NaN and inf are refused while the command line is parsed (cli_parse.hpp): exit code > 1, the flag named."""
    (tmp_path / "imgs").mkdir()
    proc = run(omni_calibrate, "--images", tmp_path / "imgs", "--out", out_dir / "calib.json", *args)
    assert proc.returncode not in (0, 1), proc.stderr
    assert phrase in proc.stderr, proc.stderr
    assert list(out_dir.iterdir()) == []


def test_bad_command_line(omni_calibrate, tmp_path, out_dir):
    proc = run(omni_calibrate, "--images", tmp_path, "--out", out_dir / "calib.json")  # --fov missing
    assert proc.returncode not in (0, 1) and "--fov" in proc.stderr + proc.stdout
    proc = run(omni_calibrate, "--images", tmp_path, "--fov", 183, "--out", out_dir / "c.json", "--approach", 4)
    assert proc.returncode not in (0, 1) and "--approach" in proc.stderr + proc.stdout
    assert list(out_dir.iterdir()) == []


def test_help_explains_every_flag(omni_calibrate):
    proc = run(omni_calibrate, "--help")
    assert proc.returncode == 0
    for flag in ["--images", "--fov", "--out", "--undistort", "--approach", "--bundle", "--no-bundle", "--seed",
                 "--threshold", "--max-features", "--center", "--radius", "--quiet", "--fov-sigma", "--fov-check",
                 "--video", "--keyframe-step", "--keyframe-tracks", "--max-keyframes", "--loop-pairs"]:
        assert flag in proc.stdout, flag
    assert "calib.json" in proc.stdout
