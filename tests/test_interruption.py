"""Interruption: SIGINT or SIGTERM during omni_render or omni_calibrate leaves no half-written file in the output
folder; what was finished stays, complete; a rerun with the same arguments finishes cleanly (and removes the
temporaries of a run killed outright, SIGKILL, which no handler can catch).

Both tools write every file to a hidden temporary ('.<name>.tmp<pid>...') and rename it into place; a signal
handler removes the temporaries in flight. The tests send the signal while a temporary exists when they can catch
one (polling the folder), else after the first finished file: the checks hold either way."""

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import TURNTABLE

PIL = pytest.importorskip("PIL.Image")


def hidden_files(root):
    return sorted(str(p.relative_to(root)) for p in Path(root).rglob(".*"))


def wait_and_signal(proc, folders, sig, first_file_glob, timeout=300, finished_before=0):
    """Sends sig to proc when a temporary appears in one of folders after `finished_before` files matching
    first_file_glob = (folder, pattern, n) are finished (or, failing that, once n such files are finished).
    Returns True when the signal was sent while a temporary existed."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if proc.poll() is not None:
            pytest.fail(f"the program ended before it could be interrupted (exit {proc.returncode})")
        finished = [p for p in Path(first_file_glob[0]).glob(first_file_glob[1]) if not p.name.startswith(".")]
        for d in folders if len(finished) >= finished_before else []:
            try:
                names = os.listdir(d)
            except FileNotFoundError:
                continue
            if any(n.startswith(".") and ".tmp" in n for n in names):
                proc.send_signal(sig)
                return True
        if len(finished) >= first_file_glob[2]:
            proc.send_signal(sig)
            return False
        time.sleep(0.0005)
    proc.kill()
    pytest.fail("timed out waiting for output to interrupt")


def check_complete_png(path):
    with PIL.open(path) as im:
        im.load()  # raises on a truncated file


def check_complete_exr(path):
    data = Path(path).read_bytes()
    assert data[:4] == b"\x76\x2f\x31\x01", f"{path} is not an OpenEXR file"
    # the line-offset table is written at the end of the header; a truncated file is shorter than its last chunk
    assert len(data) > 1000, f"{path} is truncated ({len(data)} bytes)"


def render_cmd(omni_render, out):
    # 6 frames of 640 px, one thread: about a second per frame, long enough to be interrupted in the middle
    return [omni_render, "--scene", "room", "--motion", "turntable", "--frames", "6", "--step", "10", "--width", "640",
            "--model", "division", "--fov", "190", "--b", "-0.5", "--spp", "1", "--seed", "3", "--threads", "1",
            "--quiet", "--out", str(out)]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_omni_render_interrupted_then_rerun(omni_render, tmp_path, sig):
    out = tmp_path / "render"
    proc = subprocess.Popen(render_cmd(omni_render, out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    # a temporary of frame 1 or later, so that finished frames exist beside the interrupted one
    caught = wait_and_signal(proc, [out / "images", out / "depth"], sig, (out / "images", "*.png", 3),
                             finished_before=1)
    proc.wait(timeout=120)
    assert proc.returncode == -sig, f"exit {proc.returncode}: {proc.stderr.read().decode()}"
    assert hidden_files(out) == [], f"temporaries left behind (signal during a write: {caught})"
    assert not (out / "ground_truth.json").exists()  # written last: an interrupted folder has none
    pngs = sorted((out / "images").glob("[0-9]*.png"))
    exrs = sorted((out / "depth").glob("[0-9]*.exr"))
    assert len(pngs) < 6
    for p in pngs:
        check_complete_png(p)
    for e in exrs:
        check_complete_exr(e)
    finished = {p.name: p.read_bytes() for p in pngs}
    # A process killed outright (SIGKILL, no handler) leaves its temporary; the rerun removes it.
    stale = out / "images" / ".000000.tmp999999999_0.png"
    stale.write_bytes(b"half a file")

    subprocess.run(render_cmd(omni_render, out), check=True, stdout=subprocess.DEVNULL, timeout=600)
    assert (out / "ground_truth.json").exists()
    assert len(list((out / "images").glob("*.png"))) == 6 and len(list((out / "depth").glob("*.exr"))) == 6
    assert hidden_files(out) == []
    for name, data in finished.items():  # the render is deterministic: what was finished was complete
        assert (out / "images" / name).read_bytes() == data, name


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_omni_calibrate_interrupted_then_rerun(omni_calibrate, turntable, tmp_path, sig):
    images = tmp_path / "images"
    images.mkdir()
    for p in sorted((turntable / "images").glob("*.png")):
        (images / p.name).write_bytes(p.read_bytes())
    out, undist = tmp_path / "calib.json", tmp_path / "undistorted"
    cmd = [omni_calibrate, "--images", str(images), "--fov", str(TURNTABLE["fov"]), "--out", str(out),
           "--undistort", str(undist), "--seed", "0", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    caught = wait_and_signal(proc, [undist, tmp_path], sig, (undist, "*.png", 1), timeout=600)
    proc.wait(timeout=120)
    assert proc.returncode == -sig, f"exit {proc.returncode}: {proc.stderr.read().decode()}"
    assert hidden_files(tmp_path) == [], f"temporaries left behind (signal during a write: {caught})"
    assert not out.exists()  # calib.json is renamed last: only a complete calibration has one
    for p in sorted(undist.glob("*.png")) if undist.exists() else []:
        check_complete_png(p)
    # A process killed outright (SIGKILL, no handler) leaves its temporaries; the rerun removes them.
    undist.mkdir(exist_ok=True)
    stale = [tmp_path / ".calib.tmp999999999.json", undist / ".000000_perspective.tmp999999999.png"]
    for s in stale:
        s.write_bytes(b"half a file")

    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert out.exists() and hidden_files(tmp_path) == []
    assert len(list(undist.glob("*.png"))) == 2 * len(list(images.glob("*.png")))
