#!/usr/bin/env python3
"""A long rendered video against `omni_calibrate --video` (a benchmark program, not a test).

1. omni_render: a tilted turntable (the optical centre on a circle of 0.35 m, the optical axis out of the table's
   plane: a rotation about an axis that is not the optical one and a translation, as a hand-held pan or a robot
   turning on the spot with an offset camera), --step degrees a frame (0.2 by default: 1,800 frames are one full
   turn, a 60 s video at 30 fps turning 6 degrees a second), 1 sample per pixel, under `nice`. The render is kept
   in WORK/render<frames>_<width> and reused when its ground_truth.json matches the options (it is long: measure
   the rate first with --frames 20). The depth maps are deleted after the render (not used here).
2. cv2.VideoWriter encodes the frames (--fourcc MJPG, an .avi, by default, or mp4v, an .mp4; 30 fps); --use-frames N encodes
   only the first N (a shorter video of the same render). The video is kept and reused.
3. `/usr/bin/time -v omni_calibrate --video VIDEO --fov FOV --seed 0 --out WORK/...json`: wall time, CPU time
   (user + sys) and peak RSS, the machine's load (uptime) before and after; the progress is written to a log
   beside the calibration, each line with the wall time since the start and the CPU time omni_calibrate has used
   so far (from /proc), and the stage lines are printed with both: where the time goes.
4. The lens against ground_truth.json over the whole view field: cvomni.maxRayAngleBetween(truth, estimate), and
   the median / max of cvomni.calibrate.ray_angle_errors on a 2 px grid (as docs/benchmarks.md "Long videos").

    PYTHONPATH=build/python .venv/bin/python scripts/bench_long_video.py [--build build] [--work /work/video-bench]
        [--frames 1800] [--width 1024] [--step 0.2] [--fourcc MJPG] [--use-frames N] [--nice 10]
        [--render-only] [--calibrate-args "--max-keyframes 60"]

The last line printed is a row of the table in docs/benchmarks.md; WORK/results.jsonl gets every run's figures.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import cvomni
from cvomni.calibrate import find_executable, load_json, ray_angle_errors

FOV = 183.0


def render_command(exe: str, args, out: Path) -> list[str]:
    return [exe, "--motion", "turntable", "--frames", str(args.frames), "--step", str(args.step), "--axis",
            "1,-0.25,0.35", "--turntable-radius", "0.35", "--width", str(args.width), "--fov", str(FOV), "--spp", "1",
            "--points", "20", "--seed", str(args.seed), "--quiet", "--out", str(out)]


def render_matches(out: Path, args) -> bool:
    """Whether the render in `out` is complete and of these options."""
    gt_file = out / "ground_truth.json"
    if not gt_file.exists():
        return False
    gt = load_json(gt_file)
    cam = gt["camera"]
    return (len(gt["frames"]) == args.frames and cam["width"] == args.width and
            abs(cam["fov_deg"] - FOV) < 1e-9 and len(list((out / "images").glob("*.png"))) == args.frames)


def render(args, build: Path, out: Path) -> None:
    if render_matches(out, args):
        print(f"render: reusing {out}")
        return
    cmd = ["nice", "-n", str(args.nice), *render_command(find_executable("omni_render", build), args, out)]
    print("render:", shlex.join(cmd), "| load:", load())
    t0 = time.time()
    subprocess.run(cmd, check=True)
    print(f"render: {time.time() - t0:.0f} s wall for {args.frames} frames | load: {load()}")
    shutil.rmtree(out / "depth", ignore_errors=True)


def encode(images: Path, video: Path, fourcc: str, frames: int) -> None:
    import cv2

    files = sorted(images.glob("*.png"))[:frames]
    if video.exists() and video.stat().st_mtime > max(f.stat().st_mtime for f in files):
        print(f"video: reusing {video} ({video.stat().st_size / 2**20:.0f} MB)")
        return
    first = cv2.imread(str(files[0]))
    tmp = video.with_name(video.stem + ".part" + video.suffix)
    w = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*fourcc), 30.0, (first.shape[1], first.shape[0]))
    if not w.isOpened():
        raise SystemExit(f"cv2.VideoWriter cannot write {fourcc} to {tmp}")
    t0 = time.time()
    for f in files:
        w.write(cv2.imread(str(f)))
    w.release()
    tmp.replace(video)
    print(f"video: {len(files)} frames, {fourcc}, 30 fps, {video.stat().st_size / 2**20:.0f} MB, cv2 {cv2.__version__} "
          f"({time.time() - t0:.0f} s)")


def load() -> str:
    return subprocess.run(["uptime"], stdout=subprocess.PIPE, text=True).stdout.strip().split("load average:")[-1] \
        .strip()


def time_v(text: str) -> dict:
    """Wall time, user, sys (s) and peak RSS (MB) from /usr/bin/time -v's report."""
    def field(name):
        m = re.search(r"^\s*" + re.escape(name) + r": (.*)$", text, re.M)
        return m.group(1).strip() if m else None
    wall = 0.0
    for part in field("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":"):
        wall = 60 * wall + float(part)
    return {"wall_s": wall, "user_s": float(field("User time (seconds)")), "sys_s": float(field("System time (seconds)")),
            "peak_rss_mb": int(field("Maximum resident set size (kbytes)")) / 1024.0}


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of the process so far (0 when it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def child_pid(pid: int) -> int:
    """The first child of `pid` (omni_calibrate under /usr/bin/time), or `pid` itself."""
    try:
        kids = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        kids = []
    return int(kids[0]) if kids else pid


def calibrate(build: Path, video: Path, out: Path, extra: list[str]) -> dict:
    report = out.with_suffix(".time.txt")
    log = out.with_suffix(".log")
    cmd = ["/usr/bin/time", "-v", "-o", str(report), find_executable("omni_calibrate", build), "--video", str(video),
           "--fov", str(FOV), "--seed", "0", "--out", str(out), *extra]
    print("calibrate:", shlex.join(cmd[4:]))
    before = load()
    t0 = time.time()
    stages = []
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1) as proc, \
            open(log, "w") as f:
        pid = 0
        for line in proc.stdout:
            pid = pid or child_pid(proc.pid)
            cpu = cpu_seconds(pid)
            f.write(f"{time.time() - t0:8.1f} {cpu:8.1f} {line}")
            # the stage lines and warnings (the item lines carry a percentage or an ETA)
            if not re.search(r"\d+/\d+|ETA|\d+ %", line):
                stages.append(f"{time.time() - t0:7.1f} s wall {cpu:7.1f} s CPU  {line.rstrip()}")
    code = proc.returncode
    res = time_v(report.read_text()) if report.exists() else {}
    res.update(exit=code, load_before=before, load_after=load(), log=str(log))
    for s in stages:
        print("   ", s)
    return res


def lens_errors(calib_file: Path, gt_file: Path) -> dict:
    calib, gt = load_json(calib_file), load_json(gt_file)
    err = ray_angle_errors(calib["camera"], gt["camera"], step=2.0)
    truth, est = cvomni.readCamera(str(gt_file)), cvomni.readCamera(str(calib_file))
    kf = calib.get("keyframes", {})
    return {"max_ray_angle_deg": cvomni.maxRayAngleBetween(truth, est), "ray_median_deg": float(np.median(err)),
            "ray_max_deg": float(err.max()), "fov_deg": calib["camera"].get("fov_deg"),
            "keyframes": len(kf.get("selected", [])), "frames": kf.get("frames"), "pairs": len(calib["pairs"]),
            "poses": len(calib["poses"])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--work", default="/work/video-bench")
    ap.add_argument("--frames", type=int, default=1800, help="frames rendered")
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--step", type=float, default=0.2, help="degrees of turntable a frame")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--nice", type=int, default=10, help="niceness of the render")
    ap.add_argument("--fourcc", default="MJPG", choices=["MJPG", "mp4v"],
                    help="MJPG (an .avi, the default) or mp4v (an .mp4, smaller and coarser)")
    ap.add_argument("--use-frames", type=int, default=0, help="encode only the first N frames (0: all)")
    ap.add_argument("--render-only", action="store_true")
    ap.add_argument("--truth", default="", help="with --use-frames on a render still running: a ground_truth.json "
                    "of the same lens (a shorter render of the same options)")
    ap.add_argument("--calibrate-args", default="", help="more options of omni_calibrate, one string")
    ap.add_argument("--tag", default="", help="a name of this run in the output files")
    args = ap.parse_args()
    build, work = Path(args.build).resolve(), Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    out = work / f"render{args.frames}_{args.width}_step{args.step:g}"
    n = args.use_frames or args.frames
    partial = args.use_frames and not render_matches(out, args) and \
        len(list((out / "images").glob("*.png"))) >= args.use_frames
    if partial:  # the first frames of a render still running: its camera from --truth
        if not args.truth:
            raise SystemExit(f"{out} is not complete: --truth FILE (a ground_truth.json of the same lens) is needed")
        print(f"render: the first {n} frames of {out} (not complete), the camera of {args.truth}")
    else:
        render(args, build, out)
    truth = Path(args.truth) if partial else out / "ground_truth.json"
    if args.render_only:
        return 0
    video = work / f"video{n}_{args.width}_step{args.step:g}_{args.fourcc}.{'mp4' if args.fourcc == 'mp4v' else 'avi'}"
    encode(out / "images", video, args.fourcc, n)
    calib = work / f"calib{n}_{args.width}_{args.fourcc}{'_' + args.tag if args.tag else ''}.json"
    res = calibrate(build, video, calib, shlex.split(args.calibrate_args))
    res.update(video=str(video), frames_in_video=n, fourcc=args.fourcc, width=args.width, step=args.step,
               calibrate_args=args.calibrate_args, commit=subprocess.run(
                   ["git", "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE, text=True,
                   cwd=Path(__file__).parent).stdout.strip())
    if res["exit"] == 0:
        res.update(lens_errors(calib, truth))
    with open(work / "results.jsonl", "a") as f:
        f.write(json.dumps(res) + "\n")
    print(json.dumps(res, indent=1))
    if res["exit"] != 0:
        print("omni_calibrate FAILED, see", res["log"])
        return 1
    cpu = res["user_s"] + res["sys_s"]
    print(f"| {n} frames {args.width} px {args.fourcc} | {res['keyframes']} keyframes | {res['pairs']} | "
          f"{res['wall_s']:.1f} s | {cpu:.1f} s | {res['peak_rss_mb']:.0f} MB | {res['fov_deg']:.2f} | "
          f"{res['ray_median_deg']:.3f} / {res['ray_max_deg']:.3f} deg (maxRayAngleBetween "
          f"{res['max_ray_angle_deg']:.3f}) | {res['load_before']} -> {res['load_after']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
