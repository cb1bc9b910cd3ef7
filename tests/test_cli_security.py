"""omni_calibrate and calibrate_pair as a hostile but realistic user would try them (SECURITY.md): outputs that
replace nothing but a regular file, temporaries nobody can plant in advance, a locked --undistort folder, image
headers checked before decoding, truncated images refused, and strict numbers on the command line.
(omni_render's side of the same promises: render/test/test_render_security.cpp.)"""

import os
import shutil
import socket
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from conftest import render


def run(exe, *args, **kw):
    return subprocess.run([str(exe), *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=300, **kw)


@pytest.fixture(scope="module")
def small(omni_render, tmp_path_factory):
    """Three small turntable frames: enough for a calibration of about a second."""
    out = render(omni_render, tmp_path_factory.mktemp("small") / "render", frames=3, step=10.0, size=256, fov=183.0,
                 b=-1.0, spp=1, seed=0)
    return out / "images"


def copy_images(src, dst):
    dst.mkdir()
    for p in sorted(src.glob("*.png")):
        shutil.copy(p, dst / p.name)
    return dst


def lying_png(path, width, height):
    """A valid 1 x 1 PNG whose IHDR claims width x height (72 bytes)."""
    def chunk(kind, data):
        return len(data).to_bytes(4, "big") + kind + data + zlib.crc32(kind + data).to_bytes(4, "big")
    ihdr = width.to_bytes(4, "big") + height.to_bytes(4, "big") + bytes([8, 2, 0, 0, 0])
    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\x00\x01\x02\x03")) + \
        chunk(b"IEND", b"")
    path.write_bytes(data)
    return len(data)


def calibrate(omni_calibrate, images, out, *extra):
    return run(omni_calibrate, "--images", images, "--fov", 183, "--out", out, "--quiet", "--seed", 0, *extra)


# ---- outputs ----------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["fifo", "devnull_link", "dangling_link", "folder"])
def test_out_never_replaces_a_non_regular_file(omni_calibrate, small, tmp_path, kind):
    target = tmp_path / "x"
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "devnull_link":
        target.symlink_to("/dev/null")
    elif kind == "dangling_link":
        target.symlink_to(tmp_path / "nowhere")
    else:
        target.mkdir()
    proc = calibrate(omni_calibrate, small, target)
    assert proc.returncode == 1, proc.stderr
    assert "omni_calibrate: error:" in proc.stderr and "'" + str(target) + "'" in proc.stderr, proc.stderr
    if kind == "fifo":
        assert target.is_fifo() and "is a FIFO" in proc.stderr
    elif kind == "devnull_link":
        assert target.is_symlink() and "character device" in proc.stderr
        assert Path("/dev/null").is_char_device()
    elif kind == "dangling_link":
        assert target.is_symlink() and not (tmp_path / "nowhere").exists()
    else:
        assert target.is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x"]  # nothing else written


def test_a_planted_temporary_link_is_not_followed(omni_calibrate, small, tmp_path):
    """The report's attack: a symbolic link at the temporary name the tool used to pick (.calib.tmp<pid>.json)."""
    shared = tmp_path / "shared"
    shared.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    script = (f'ln -s {victim} {shared}/.calib.tmp$$.json; ln -s {victim} {shared}/.calib.tmp$$_0.json; '
              f'exec {omni_calibrate} --images {small} --fov 183 --out {shared}/calib.json --quiet --seed 0')
    proc = subprocess.run(["bash", "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert victim.read_text() == "precious\n"
    calib = shared / "calib.json"
    assert calib.is_file() and not calib.is_symlink()
    assert '"camera"' in calib.read_text()
    assert oct(calib.stat().st_mode & 0o777) == oct(0o644 & ~current_umask())


def current_umask():
    old = os.umask(0)
    os.umask(old)
    return old


def test_undistort_folder_is_locked(omni_calibrate, small, tmp_path):
    views = tmp_path / "views"
    views.mkdir()
    lock = views / ".cvomni.lock"
    # A live holder: this test's process, on this host.
    held = f"pid={os.getpid()} host={socket.gethostname()} tool=omni_render started=2026-12-24T04:00:00Z\n"
    lock.write_text(held)
    proc = calibrate(omni_calibrate, small, tmp_path / "calib.json", "--undistort", views)
    assert proc.returncode == 1
    assert (f"{views} is being written by omni_render (pid {os.getpid()} on host {socket.gethostname()} "
            f"since 2026-12-24T04:00:00Z)") in proc.stderr, proc.stderr
    assert lock.read_text() == held
    assert not (tmp_path / "calib.json").exists() and sorted(os.listdir(views)) == [".cvomni.lock"]
    # A stale lock (a process that is gone) is taken over, and removed at the end.
    lock.write_text(f"pid=999999999 host={socket.gethostname()} tool=omni_render started=2026-01-01T00:00:00Z\n")
    proc = calibrate(omni_calibrate, small, tmp_path / "calib.json", "--undistort", views)
    assert proc.returncode == 0, proc.stderr
    assert not lock.exists()
    assert len(list(views.glob("*_perspective.png"))) == 3
    assert [p for p in os.listdir(views) if p.startswith(".")] == []


# ---- images -----------------------------------------------------------------------------------------------------

def test_an_image_claiming_100000_squared_is_refused_before_decoding(omni_calibrate, small, tmp_path):
    images = copy_images(small, tmp_path / "images")
    size = lying_png(images / "000003.png", 100000, 100000)
    assert size < 80
    proc = calibrate(omni_calibrate, images, tmp_path / "calib.json")
    assert proc.returncode == 1
    assert f"'{images / '000003.png'}' claims 100000 x 100000 pixels" in proc.stderr, proc.stderr
    assert "--max-image-pixels" in proc.stderr
    assert "CV_IO_MAX_IMAGE_PIXELS" not in proc.stderr
    assert not (tmp_path / "calib.json").exists()


@pytest.mark.parametrize("given", [False, True])
def test_a_mask_claiming_100000_squared_is_refused_before_decoding(omni_calibrate, small, tmp_path, given):
    # the folder's mask.png, and a mask given by --mask, are read through the same checks as the images
    images = copy_images(small, tmp_path / "images")
    mask = tmp_path / "mask.png" if given else images / "mask.png"
    lying_png(mask, 100000, 100000)
    proc = calibrate(omni_calibrate, images, tmp_path / "calib.json", *(["--mask", mask] if given else []))
    assert proc.returncode == 1
    assert f"'{mask}' claims 100000 x 100000 pixels" in proc.stderr, proc.stderr
    assert "CV_IO_MAX_IMAGE_PIXELS" not in proc.stderr
    assert not (tmp_path / "calib.json").exists()


def test_max_image_pixels_is_the_users_limit(omni_calibrate, small, tmp_path):
    proc = calibrate(omni_calibrate, small, tmp_path / "calib.json", "--max-image-pixels", 256 * 256 - 1)
    assert proc.returncode == 1
    assert "claims 256 x 256 pixels" in proc.stderr and "--max-image-pixels 65535" in proc.stderr, proc.stderr
    proc = calibrate(omni_calibrate, small, tmp_path / "calib.json", "--max-image-pixels", 256 * 256)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("ext", [".png", ".jpg"])
def test_a_truncated_image_is_an_error_naming_it(omni_calibrate, small, tmp_path, ext):
    images = tmp_path / "images"
    images.mkdir()
    for i, p in enumerate(sorted(small.glob("*.png"))):
        Image.open(p).convert("RGB").save(images / f"{i:06d}{ext}", quality=95)
    last = sorted(images.iterdir())[-1]
    data = last.read_bytes()
    last.write_bytes(data[: len(data) * 2 // 3])
    proc = calibrate(omni_calibrate, images, tmp_path / "calib.json")
    assert proc.returncode == 1
    assert f"cannot read '{last}'" in proc.stderr and "cut short" in proc.stderr, proc.stderr
    assert not (tmp_path / "calib.json").exists()


# ---- the command line -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("args, message", [
    (["--threshold", "1e308"], "--threshold must be a number of pixels in (0, 1000], or auto (0) to estimate it from the matches (got 1e+308)"),
    (["--seed", "-1"], "--seed: must be an integer"),
    (["--max-gap", "0"], "--max-gap: must be an integer in [1, 1000000] (got 0)"),
    (["--fov", "nan"], "--fov: 'nan' is not a number"),
    (["--fov-sigma", "inf"], "--fov-sigma: 'inf' is not a finite number"),
    (["--radius", "nan", "--center", "10", "10"], "--radius: 'nan' is not a number"),
    (["--center", "nan", "10", "--radius", "5"], "--center: 'nan' is not a number"),
    (["--max-image-pixels", "-5"], "--max-image-pixels: must be an integer"),
    (["--center", "1e308", "1", "--radius", "1e308"], "--center 1e+308 1 must lie inside the images (256x256)"),
    (["--center", "100", "100", "--radius", "1e308"], "--radius 1e+308 is larger than the images' diagonal"),
])
def test_strict_numbers(omni_calibrate, small, tmp_path, args, message):
    proc = run(omni_calibrate, "--images", small, "--fov", 183, "--out", tmp_path / "calib.json", *args)
    assert proc.returncode != 0
    assert message in proc.stderr, proc.stderr
    assert max(len(w) for w in proc.stderr.split()) < 40, "a number printed with hundreds of digits"
    assert not (tmp_path / "calib.json").exists()


def test_empty_out_is_a_clear_error(omni_calibrate, small, tmp_path):
    proc = run(omni_calibrate, "--images", small, "--fov", 183, "--out", "")
    assert proc.returncode == 1
    assert "--out must name a file (got an empty name)" in proc.stderr, proc.stderr
    assert "filesystem error" not in proc.stderr


# ---- calibrate_pair ---------------------------------------------------------------------------------------------

@pytest.fixture
def calibrate_pair(omni_calibrate):
    exe = Path(omni_calibrate).parent / "calibrate_pair"
    if not exe.exists():
        pytest.skip("calibrate_pair is not built")
    return exe


def test_calibrate_pair_refuses_images_of_different_sizes(calibrate_pair, small, tmp_path):
    first = sorted(small.glob("*.png"))[0]
    second = tmp_path / "small.png"
    Image.open(sorted(small.glob("*.png"))[1]).resize((192, 192)).save(second)
    proc = run(calibrate_pair, first, second, 183)
    assert proc.returncode == 1
    assert "the images differ in size" in proc.stderr and "256x256" in proc.stderr and "192x192" in proc.stderr
    assert "R =" not in proc.stdout


@pytest.mark.parametrize("fov, message", [("nan", "fov_deg: 'nan' is not a number"),
                                          ("183x", "fov_deg: '183x' is not a number"),
                                          ("400", "fov_deg must be in (0, 360) degrees (got 400)")])
def test_calibrate_pair_strict_fov(calibrate_pair, small, fov, message):
    images = sorted(small.glob("*.png"))
    proc = run(calibrate_pair, images[0], images[1], fov)
    assert proc.returncode == 1
    assert message in proc.stderr, proc.stderr
