"""Memory of omni_calibrate on long sequences: it keeps the features of every frame, not its pixels, so its
peak resident memory grows with the number of frames by the features only.

One rendered turntable of 1024 x 1024 colour images (3 MB of pixels each) is calibrated from its first 3 frames and
from all 10 (--max-features 2000 for speed), with --undistort (which reads every image again). A program that keeps
every decoded image, as omni_calibrate did before, grows by at least those 3 MB per frame (measured: 3.1 MB per
frame, 3.4 to 4.8 without --max-features); now the 2000 SIFT features of a frame (0.27 MB), its matches and its
bundle-adjustment data make 0.28 MB per frame (measured 311.0 -> 312.9 MB). The allowance is half the pixels."""

import os
import shutil
import subprocess
import sys

import pytest

from conftest import render

SIZE, FRAMES, FEW = 1024, 10, 3


# Runs the command given after it and prints its peak resident memory (kB). A process starts with the peak of the
# memory it was executed from (execve keeps the old memory's peak in ru_maxrss), so the command is started from
# this small process rather than from the test's, which may be far bigger than the command measured.
LAUNCHER = """
import os, subprocess, sys
proc = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL)
_, status, usage = os.wait4(proc.pid, 0)
print(os.waitstatus_to_exitcode(status), usage.ru_maxrss)
"""


def peak_rss_bytes(cmd):
    """Runs cmd; returns its peak resident set size in bytes."""
    proc = subprocess.run([sys.executable, "-c", LAUNCHER, *map(str, cmd)], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)
    assert proc.returncode == 0, f"the launcher failed:\n{proc.stderr}"
    code, kb = map(int, proc.stdout.split())
    assert code == 0, f"{cmd[0]} failed (exit {code}):\n{proc.stderr}"
    return kb * 1024  # kilobytes on Linux


@pytest.fixture(scope="module")
def long_turntable(omni_render, tmp_path_factory):
    # 5 degrees apart, one sample per pixel: a few seconds of rendering
    return render(omni_render, tmp_path_factory.mktemp("long_turntable") / "render", frames=FRAMES, step=5.0,
                  size=SIZE, fov=183.0, b=-1.0, spp=1, seed=0)


def test_omni_calibrate_memory_is_flat_in_the_sequence_length(omni_calibrate, long_turntable, tmp_path):
    images = sorted((long_turntable / "images").glob("*.png"))
    assert len(images) == FRAMES
    peaks = {}
    for n in (FEW, FRAMES):
        folder = tmp_path / f"images{n}"
        folder.mkdir()
        for p in images[:n]:
            shutil.copyfile(p, folder / p.name)
        peaks[n] = peak_rss_bytes([omni_calibrate, "--images", str(folder), "--fov", "183", "--seed", "0",
                                   "--max-features", "2000", "--out",
                                   str(tmp_path / f"calib{n}.json"), "--undistort", str(tmp_path / f"views{n}"),
                                   "--quiet"])
        assert (tmp_path / f"calib{n}.json").exists()
        assert len(list((tmp_path / f"views{n}").glob("*.png"))) == 2 * n
    pixels_per_frame = SIZE * SIZE * 3
    growth_per_frame = (peaks[FRAMES] - peaks[FEW]) / (FRAMES - FEW)
    assert growth_per_frame < 0.5 * pixels_per_frame, (
        f"peak RSS {peaks[FEW] / 2**20:.1f} MB for {FEW} frames, {peaks[FRAMES] / 2**20:.1f} MB for {FRAMES}: "
        f"{growth_per_frame / 2**20:.2f} MB per frame, the images are {pixels_per_frame / 2**20:.2f} MB each")
