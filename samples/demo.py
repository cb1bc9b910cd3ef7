#!/usr/bin/env python3
"""`make demo`: render a short fisheye turntable, calibrate it from the images alone, compare with the truth.

1. omni_render renders a 183-degree division-model camera turning on a turntable in a textured room
   (images, depth and the exact ground truth, ground_truth.json);
2. omni_calibrate sees only the images and the nominal field of view (--fov 183): it detects the view field,
   matches consecutive frames, runs the paper's approach 3 and a bundle adjustment, and writes calib.json;
3. this script prints the estimate against the truth: a, b, theta at a few radii, the ray-angle error over the
   whole view field, and per pair the rotation and translation-direction errors.

With --realistic the render is omni_render's realistic preset instead: the room in photographs with a window
onto a bright sky, JPEG 85, vignetting, sensor noise, and a 190-degree circle clipped by the top and bottom of a
4:3 sensor (a full-frame fisheye); the lens error is then over the part of the view field inside the image.

Run from the source tree:  PYTHONPATH=build/python .venv/bin/python samples/demo.py --build build [--realistic]
or after `pip install .`:  python samples/demo.py [--realistic]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from cvomni.calibrate import (find_executable, load_json, pair_errors, ray_angle_errors, theta_of_radius)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=None,
                    help="build folder with bin/omni_render and bin/omni_calibrate (default: the commands that "
                         "`pip install .` installed, else build/bin of the source tree, else the PATH)")
    ap.add_argument("--out", default=None, help="demo folder (default <build>/demo, or ./cvomni-demo without --build)")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--step", type=float, default=None, help="turntable step, degrees (default 10, 8 with --realistic)")
    ap.add_argument("--size", type=int, default=512, help="image width and height, pixels")
    ap.add_argument("--fov", type=float, default=None,
                    help="field of view of the rendered lens, degrees (default 183, 190 with --realistic)")
    ap.add_argument("--b", type=float, default=-1.0, help="division-model b of the rendered lens (paper's units)")
    ap.add_argument("--spp", type=int, default=1, help="samples per pixel of the renderer")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--realistic", action="store_true",
                    help="omni_render --preset realistic: photographs, JPEG 85, vignetting, noise, a clipped field")
    args = ap.parse_args()
    if args.fov is None:
        args.fov = 190.0 if args.realistic else 183.0
    if args.step is None:
        args.step = 8.0 if args.realistic else 10.0

    build = Path(args.build).resolve() if args.build else None
    out = Path(args.out) if args.out else (build / "demo" if build else Path("cvomni-demo"))
    render_dir, calib_path, undist_dir = out / "render", out / "calib.json", out / "undistorted"
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)

    t0 = time.time()
    # The realistic preset's blank walls and dim rim leave the radial turntable's pairs too few matches across the
    # view: its optical axis is tilted out of the table's plane instead, on a wider circle.
    scene = (["--preset", "realistic", "--axis", "1,-0.25,0.35", "--turntable-radius", "0.35"] if args.realistic
             else ["--scene", "room", "--height", str(args.size)])
    subprocess.run([find_executable("omni_render", build), *scene, "--motion", "turntable",
                    "--frames", str(args.frames), "--step", str(args.step), "--width", str(args.size),
                    "--model", "division", "--fov", str(args.fov), "--b", str(args.b),
                    "--spp", str(args.spp), "--seed", str(args.seed), "--quiet", "--out", str(render_dir)],
                   check=True)
    t1 = time.time()
    ct = load_json(render_dir / "ground_truth.json")["camera"]
    what = "realistic preset: photographs, JPEG, vignetting, noise, " if args.realistic else ""
    print(f"rendered {args.frames} frames ({what}{ct['width']}x{ct['height']}, view-field radius {ct['radius']:g} px, "
          f"{args.fov:g} deg, b = {args.b:g}, turntable step {args.step:g} deg) in {t1 - t0:.1f} s -> {render_dir}")

    # The calibration sees the images and the nominal field of view, nothing else.
    proc = subprocess.run([find_executable("omni_calibrate", build), "--images", str(render_dir / "images"),
                           "--fov", str(args.fov), "--out", str(calib_path), "--undistort", str(undist_dir),
                           "--seed", str(args.seed)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    sys.stderr.write(proc.stderr)
    if proc.returncode != 0:
        print("omni_calibrate failed", file=sys.stderr)
        return 1
    t2 = time.time()
    print(f"calibrated in {t2 - t1:.1f} s -> {calib_path} (undistorted views in {undist_dir})\n")

    gt, calib = load_json(render_dir / "ground_truth.json"), load_json(calib_path)
    ct, ce = gt["camera"], calib["camera"]

    print("lens                      true        estimated")
    print(f"  a                  {ct['a']:11.5f}  {ce['a']:11.5f}")
    print(f"  b                  {ct['b']:11.5f}  {ce['b']:11.5f}")
    print(f"  centre x (px)      {ct['center'][0]:11.3f}  {ce['center'][0]:11.3f}")
    print(f"  centre y (px)      {ct['center'][1]:11.3f}  {ce['center'][1]:11.3f}")
    print(f"  radius (px)        {ct['radius']:11.3f}  {ce['radius']:11.3f}")
    for frac in (0.25, 0.5, 0.75, 1.0):
        r = frac * ct["radius"]
        tt, te = np.degrees(theta_of_radius(ct, r)), np.degrees(theta_of_radius(ce, r))
        print(f"  theta({frac:4.2f} R) (deg)  {tt:10.3f}  {te:11.3f}   (error {te - tt:+.3f})")
    err = ray_angle_errors(ce, ct, step=2.0, image_size=(ct["width"], ct["height"]))
    print(f"  ray-angle error over the view field: median {np.median(err):.3f} deg, max {err.max():.3f} deg")
    std = calib.get("lens_std")
    if std and std["fov_deg"] is not None:
        print(f"  the calibration's own standard deviations: view angle {std['fov_deg']:.3f} deg, theta up to "
              f"{std['ray_angle_deg']:.3f} deg (with the --fov prior)")
    print()

    print("pair    true rotation   rotation error   translation direction error   inliers")
    pe = pair_errors(calib, gt)
    for p in pe:
        print(f"{p['i']:2d}-{p['j']:<2d}   {p['true_rotation_deg']:9.3f} deg   {p['rotation_deg']:10.4f} deg"
              f"   {p['translation_deg']:20.3f} deg        {p['inliers']:6d}")
    if pe:
        rot = np.array([p["rotation_deg"] for p in pe])
        tra = np.array([p["translation_deg"] for p in pe])
        print(f"median             {np.median(rot):14.4f} deg   {np.median(tra):20.3f} deg")
    missing = args.frames - 1 - len(pe)
    if missing:
        print(f"({missing} consecutive pair(s) could not be estimated)")
    print(f"\ntotal {time.time() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
