#!/usr/bin/env python3
"""The view-angle prior on JPEG frames: how often a right --fov is dropped, and a wrong one kept, over motions,
seeds and JPEG qualities.

Each case renders `omni_render --scene room --motion M --frames 6 --width 384 --height 384 --fov 183 --b 0 --spp 1
--seed S` (the tilted turntable: `--motion turntable --axis 1,-0.25,0.35 --turntable-radius 0.35`), saves the frames
with cv2.imwrite at each JPEG quality (and keeps the PNGs), and runs `omni_calibrate --fov 183` (right) and
`--fov 183+WRONG` (wrong; default 10 degrees off). A dropped right prior and a kept wrong one are both errors.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_prior_jpeg.py --build build [--work /tmp/prior_jpeg]
        [--motions turntable,tilted,side,forward,u-shape] [--seeds 0,1] [--qualities 80,85,90,95,100,png]
"""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import cv2

FOV = 183.0
MOTIONS = {
    "turntable": ["--motion", "turntable", "--step", "10"],
    "tilted": ["--motion", "turntable", "--step", "10", "--axis", "1,-0.25,0.35", "--turntable-radius", "0.35"],
    "side": ["--motion", "side"],
    "forward": ["--motion", "forward"],
    "u-shape": ["--motion", "u-shape"],
}


def calibrate(exe, images, fov, out):
    proc = subprocess.run([exe, "--images", str(images), "--fov", str(fov), "--out", str(out), "--quiet"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=900)
    if proc.returncode != 0:
        return float("nan"), None
    with open(out, encoding="utf-8") as f:
        return json.load(f)["camera"]["fov_deg"], "the prior was not used" in proc.stderr


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--work", default=None, help="folder for the renders (default: a temporary one)")
    ap.add_argument("--motions", default=",".join(MOTIONS))
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--qualities", default="80,85,90,95,100,png")
    ap.add_argument("--wrong", type=float, default=10.0, help="degrees added to --fov for the wrong prior")
    args = ap.parse_args()
    bin_dir = Path(args.build) / "bin"
    work = Path(args.work or tempfile.mkdtemp(prefix="prior_jpeg_"))
    work.mkdir(parents=True, exist_ok=True)
    totals = {"right_dropped": 0, "wrong_kept": 0, "cases": 0}
    print("| motion | seed | Q | right: view angle (deg), dropped | wrong: view angle (deg), dropped |")
    print("|---|---|---|---|---|")
    for motion in args.motions.split(","):
        for seed in [int(s) for s in args.seeds.split(",")]:
            render = work / f"{motion}_s{seed}"
            if not (render / "ground_truth.json").exists():
                subprocess.run([str(bin_dir / "omni_render"), "--scene", "room", *MOTIONS[motion], "--frames", "6",
                                "--width", "384", "--height", "384", "--model", "division", "--fov", str(FOV),
                                "--b", "0", "--spp", "1", "--seed", str(seed), "--quiet", "--out", str(render)],
                               check=True, stdout=subprocess.DEVNULL)
            for q in args.qualities.split(","):
                images = render / "images"
                if q != "png":
                    images = work / f"{motion}_s{seed}_q{q}"
                    images.mkdir(exist_ok=True)
                    for png in sorted((render / "images").glob("*.png")):
                        cv2.imwrite(str(images / (png.stem + ".jpg")), cv2.imread(str(png)),
                                    [cv2.IMWRITE_JPEG_QUALITY, int(q)])
                right, rd = calibrate(str(bin_dir / "omni_calibrate"), images, FOV, work / "right.json")
                wrong, wd = calibrate(str(bin_dir / "omni_calibrate"), images, FOV + args.wrong, work / "wrong.json")
                totals["cases"] += 1
                totals["right_dropped"] += bool(rd)
                totals["wrong_kept"] += wd is False
                print(f"| {motion} | {seed} | {q} | {right:.2f}, {'dropped' if rd else 'kept'} | "
                      f"{wrong:.2f}, {'dropped' if wd else 'kept'} |", flush=True)
    print(f"\nright priors dropped: {totals['right_dropped']} of {totals['cases']}; wrong priors (+{args.wrong:g} deg) "
          f"kept: {totals['wrong_kept']} of {totals['cases']}", file=sys.stderr)


if __name__ == "__main__":
    main()
