"""Fixtures of the end-to-end tests: the programs of a build folder and one small rendered turntable, calibrated
once per session from its images alone.

The build folder is $CVOMNI_BUILD, else the one whose python/ folder cvomni was imported from
(PYTHONPATH=<build>/python, as `make test` sets it)."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

import cvomni
from cvomni.calibrate import find_executable, load_json

# The turntable of the end-to-end bound: a 183-degree division lens (b != 0), 6 frames 10 degrees apart,
# small and quick (448 px, 2 samples per pixel: about 1 s of rendering per frame on two cores).
TURNTABLE = dict(frames=6, step=10.0, size=448, fov=183.0, b=-1.0, spp=2, seed=0)

# The Python samples a user copies from (samples/*.py), which the end-to-end tests run as programs.
SAMPLES = Path(__file__).resolve().parent.parent / "samples"


def build_folder():
    if os.environ.get("CVOMNI_BUILD"):
        return Path(os.environ["CVOMNI_BUILD"])
    return Path(cvomni.__file__).resolve().parent.parent.parent  # <build>/python/cvomni/__init__.py


@pytest.fixture(scope="session")
def omni_calibrate():
    return find_executable("omni_calibrate", build_folder())


@pytest.fixture(scope="session")
def omni_render():
    try:
        return find_executable("omni_render", build_folder())
    except FileNotFoundError:
        pytest.skip("omni_render is not built (CVOMNI_BUILD_RENDER=OFF)")


def render(omni_render, out, *, frames, step, size, fov, b, spp, seed, model="division", height=None, extra=(),
           motion="turntable"):
    """Runs omni_render (room scene, turntable by default; width size, height `height` or size) and returns the
    folder."""
    cmd = [omni_render, "--scene", "room", "--motion", motion, "--frames", str(frames), "--step", str(step),
           "--width", str(size), "--height", str(height or size), "--model", model, "--fov", str(fov),
           "--spp", str(spp),
           "--seed", str(seed), "--quiet", "--out", str(out), *extra]
    if model == "division":
        cmd += ["--b", str(b)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return Path(out)


@pytest.fixture(scope="session")
def turntable(omni_render, tmp_path_factory):
    """The rendered turntable (images/, ground_truth.json, ...)."""
    return render(omni_render, tmp_path_factory.mktemp("turntable") / "render", **TURNTABLE)


@pytest.fixture(scope="session")
def calibrated(omni_calibrate, turntable, tmp_path_factory):
    """omni_calibrate on a copy of the turntable's images, with a stray text file among them (skipped with a
    warning), with --undistort. Returns a dict with the run, the parsed calib.json and ground truth, and paths."""
    work = tmp_path_factory.mktemp("calibrated")
    images = work / "images"
    shutil.copytree(turntable / "images", images)
    (images / "notes.txt").write_text("taken on the turntable\n")
    out, undist = work / "calib.json", work / "undistorted"
    proc = subprocess.run([omni_calibrate, "--images", str(images), "--fov", str(TURNTABLE["fov"]), "--out",
                           str(out), "--undistort", str(undist), "--seed", "0"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, f"omni_calibrate failed:\n{proc.stderr}"
    return dict(proc=proc, calib=load_json(out), gt=load_json(turntable / "ground_truth.json"), out=out,
                undistorted=undist, images=images, work=work)
