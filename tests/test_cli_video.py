"""omni_calibrate on long sequences: --video FILE and --images DIR --keyframe-step DEG choose
keyframes by the displacement of tracked points on the sphere, match them (up to --max-gap apart, and loop-closure
pairs), and calibrate from the keyframes alone. A rendered turntable of 60 frames at 1 degree per frame (a 30 fps
video turning 30 degrees a second), small (320 px, 1 sample per pixel) so that the render takes about 20 s."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from cvomni.calibrate import load_json, pair_errors, ray_angle_errors
from conftest import render

VIDEO = dict(frames=60, step=1.0, size=320, fov=183.0, b=0.0, spp=1, seed=0)

cv2 = pytest.importorskip("cv2")


def write_video(images, path, fourcc="MJPG", size=None, frames=None):
    """The PNG frames of `images` as a video (30 fps); `frames` limits how many."""
    files = sorted(Path(images).glob("*.png"))[: frames]
    first = cv2.imread(str(files[0])) if files else None
    size = size or (first.shape[1], first.shape[0])
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), 30.0, size)
    assert w.isOpened(), "cv2.VideoWriter cannot write " + fourcc
    for f in files:
        w.write(cv2.imread(str(f)))
    w.release()
    return Path(path)


def run(exe, *args, timeout=300):
    return subprocess.run([exe, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=timeout)


@pytest.fixture(scope="session")
def turntable60(omni_render, tmp_path_factory):
    out = render(omni_render, tmp_path_factory.mktemp("video60") / "render", **VIDEO, extra=("--points", "20"))
    write_video(out / "images", out / "turntable.avi")
    return out


def check_calibration(calib, gt, proc):
    # far fewer keyframes than frames, the poses those of keyframes, numbered as the video's frames
    kf = calib["keyframes"]
    assert kf["frames"] == 60, kf
    assert 4 <= len(kf["selected"]) <= 15, kf
    assert kf["selected"][0] == 0 and kf["selected"] == sorted(kf["selected"])
    assert {p["index"] for p in calib["poses"]} <= set(kf["selected"])
    assert len(calib["poses"]) >= 4
    assert f"{len(kf['selected'])} keyframes of 60 frames" in proc.stderr
    # the lens within 1 degree of ray angle over the whole view field
    err = ray_angle_errors(calib["camera"], gt["camera"], step=2.0)
    assert err.max() < 1.0, f"ray-angle error median {np.median(err):.3f}, max {err.max():.3f} deg"
    # the motions of the pairs (the keyframes' frame numbers index the ground truth)
    pe = pair_errors(calib, gt)
    assert len(pe) >= len(calib["poses"]) - 1
    for p in pe:
        assert p["rotation_deg"] < 0.5, p
        assert abs(p["true_rotation_deg"] - (p["j"] - p["i"])) < 0.01, p  # 1 degree per frame


def test_video_calibrates_from_keyframes(omni_calibrate, turntable60, tmp_path):
    out = tmp_path / "calib.json"
    proc = run(omni_calibrate, "--video", turntable60 / "turntable.avi", "--fov", VIDEO["fov"], "--out", out,
               "--seed", "0")
    assert proc.returncode == 0, proc.stderr
    calib = load_json(out)
    check_calibration(calib, load_json(turntable60 / "ground_truth.json"), proc)
    assert calib["poses"][0]["image"] == "turntable.avi#000000"
    # progress with the rate and the time left on stderr
    assert "ETA" in proc.stderr and "/s" in proc.stderr, proc.stderr
    assert "choosing keyframes" in proc.stderr


def test_folder_calibrates_from_keyframes(omni_calibrate, turntable60, tmp_path):
    out = tmp_path / "calib.json"
    proc = run(omni_calibrate, "--images", turntable60 / "images", "--keyframe-step", "10", "--fov", VIDEO["fov"],
               "--out", out, "--seed", "0")
    assert proc.returncode == 0, proc.stderr
    calib = load_json(out)
    check_calibration(calib, load_json(turntable60 / "ground_truth.json"), proc)
    names = {p["index"]: p["image"] for p in calib["poses"]}
    assert all(name == f"{index:06d}.png" for index, name in names.items()), names


def test_max_keyframes_thins_them_over_the_whole_video(omni_calibrate, turntable60, tmp_path):
    # --keyframe-step 2 would take about 25 keyframes; at most 6: every other one dropped, the step doubled,
    # and the keyframes still reach the end of the video
    out = tmp_path / "calib.json"
    proc = run(omni_calibrate, "--video", turntable60 / "turntable.avi", "--keyframe-step", "2", "--max-keyframes",
               "6", "--fov", VIDEO["fov"], "--out", out, "--seed", "0", "--no-bundle")
    assert proc.returncode == 0, proc.stderr
    sel = load_json(out)["keyframes"]["selected"]
    assert 3 <= len(sel) <= 7, sel  # 6, and the last frame when it moved half a step
    assert sel[-1] >= 40, sel
    assert "every other one dropped" in proc.stderr


def check_refused(proc, out, *phrases):
    assert proc.returncode == 1, f"exit {proc.returncode}, stderr:\n{proc.stderr}"
    assert "omni_calibrate: error:" in proc.stderr
    for p in phrases:
        assert p in proc.stderr, f"{p!r} not in:\n{proc.stderr}"
    assert not out.exists()
    assert "Traceback" not in proc.stderr and "terminate called" not in proc.stderr


def test_bad_videos_are_refused_naming_the_file(omni_calibrate, turntable60, tmp_path):
    out = tmp_path / "calib.json"
    args = ("--fov", VIDEO["fov"], "--out", out)
    missing = tmp_path / "missing.mp4"
    check_refused(run(omni_calibrate, "--video", missing, *args, timeout=60), out,
                  f"the video '{missing}' does not exist")
    empty = tmp_path / "empty.mp4"
    empty.write_bytes(b"")
    check_refused(run(omni_calibrate, "--video", empty, *args, timeout=60), out, f"the video '{empty}' is empty")
    text = tmp_path / "notes.avi"
    text.write_text("not a video\n" * 100)
    proc = run(omni_calibrate, "--video", text, *args, timeout=60)
    check_refused(proc, out, f"'{text}'")
    assert "cannot open the video" in proc.stderr or "has no frame" in proc.stderr, proc.stderr
    # a video cut short: its header and the first bytes of its first frame
    cut = tmp_path / "cut.avi"
    cut.write_bytes((turntable60 / "turntable.avi").read_bytes()[:6000])
    proc = run(omni_calibrate, "--video", cut, *args, timeout=60)
    check_refused(proc, out, f"'{cut}'")
    # zero frames: a container with no frame written
    none = write_video(turntable60 / "images", tmp_path / "none.avi", frames=0, size=(320, 320))
    proc = run(omni_calibrate, "--video", none, *args, timeout=60)
    check_refused(proc, out, f"'{none}'")
    assert "cannot open the video" in proc.stderr or "has no frame" in proc.stderr, proc.stderr
    one = write_video(turntable60 / "images", tmp_path / "one.avi", frames=1)
    check_refused(run(omni_calibrate, "--video", one, *args, timeout=60), out,
                  f"the video '{one}' has only one frame")
    check_refused(run(omni_calibrate, "--video", tmp_path, *args, timeout=60), out,
                  f"--video '{tmp_path}' is not a regular file")
    check_refused(run(omni_calibrate, "--video", one, "--images", turntable60 / "images", *args, timeout=60), out,
                  "--images and --video exclude each other")
    check_refused(run(omni_calibrate, *args, timeout=60), out, "give the frames: --images DIR, --video FILE or --rig DIR")
    check_refused(run(omni_calibrate, "--video", one, "--keyframe-step", "95", *args, timeout=60), out,
                  "--keyframe-step must be in [0, 90)")


def test_frames_of_different_sizes_are_refused(omni_calibrate, turntable60, tmp_path):
    images = tmp_path / "images"
    images.mkdir()
    for f in sorted((turntable60 / "images").glob("*.png"))[:5]:
        shutil.copy(f, images / f.name)
    small = cv2.resize(cv2.imread(str(images / "000003.png")), (300, 300))
    cv2.imwrite(str(images / "000003.png"), small)
    out = tmp_path / "calib.json"
    check_refused(run(omni_calibrate, "--images", images, "--keyframe-step", "5", "--fov", VIDEO["fov"], "--out", out,
                      timeout=60), out, "the images differ in size", "'000003.png' is 300x300")


def test_memory_is_flat_in_the_video_length(omni_calibrate, turntable60, tmp_path):
    # The first 20 frames and all 60 as videos: a program that kept the decoded frames would grow by their pixels
    # (320 x 320 x 3 bytes, 0.3 MB a frame: 12 MB for the 40 more); --video keeps the keyframes' features only
    # (measured: 107.0 and 107.1 MB peak). The allowance is half the pixels.
    from test_memory_flat import peak_rss_bytes
    peaks = {}
    for n in (20, 60):
        video = write_video(turntable60 / "images", tmp_path / f"first{n}.avi", frames=n)
        peaks[n] = peak_rss_bytes([omni_calibrate, "--video", str(video), "--fov", str(VIDEO["fov"]), "--out",
                                   str(tmp_path / f"calib{n}.json"), "--quiet", "--seed", "0"])
    pixels = 40 * 320 * 320 * 3
    assert peaks[60] - peaks[20] < 0.5 * pixels, f"peak RSS {peaks[20] / 2**20:.1f} -> {peaks[60] / 2**20:.1f} MB"


def test_a_long_video_is_converted_only_in_the_frames_of_the_view_field(omni_calibrate, turntable60, tmp_path):
    # Every frame twice: 120 frames turning half a degree a frame. Past 60 frames the first pass converts only the
    # frames of the view field (every 2nd here: the view field and the static pixels from 60 of them) and steps
    # over the others; the keyframes still come from every frame.
    files = sorted((turntable60 / "images").glob("*.png"))
    first = cv2.imread(str(files[0]))
    video = tmp_path / "slow.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (first.shape[1], first.shape[0]))
    for f in files:
        img = cv2.imread(str(f))
        w.write(img)
        w.write(img)
    w.release()
    out = tmp_path / "calib.json"
    proc = run(omni_calibrate, "--video", video, "--fov", VIDEO["fov"], "--out", out, "--seed", "0")
    assert proc.returncode == 0, proc.stderr
    assert "(120 frames): the view field in every 2nd frame" in proc.stderr, proc.stderr
    assert "(median of 60 images)" in proc.stderr, proc.stderr
    calib = load_json(out)
    kf = calib["keyframes"]
    assert kf["frames"] == 120, kf
    assert 4 <= len(kf["selected"]) <= 15 and kf["selected"][0] == 0, kf
    err = ray_angle_errors(calib["camera"], load_json(turntable60 / "ground_truth.json")["camera"], step=2.0)
    assert err.max() < 1.0, f"ray-angle error median {np.median(err):.3f}, max {err.max():.3f} deg"
