#!/usr/bin/env python3
"""Realistic renders against omni_calibrate (a benchmark program, not a test): omni_render --preset realistic
(room-photo, JPEG 85, vignetting 0.6, sensor noise 2 levels, a 190-degree circle clipped by the top and bottom
of a 4:3 sensor) on a general motion, then `omni_calibrate --images ... --fov 190` from the images alone.

Prints the lens error over the part of the view field inside the image (ray angle against the truth, centre
error included), the inliers and the rotation / translation errors per pair, and what fails. When the
calibration from the images alone fails, it is run again with the true view field given (--center --radius),
so that the rest of the pipeline is measured too.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_realistic.py [--build build] [--width 800]
        [--frames 10] [--out /tmp/bench_realistic] [--seed 0]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from cvomni.calibrate import find_executable, load_json, pair_errors, rays_of_pixels, vector_angle_deg


def lens_error_in_image(est: dict, true: dict, step: float = 4.0) -> np.ndarray:
    """Ray-angle errors (degrees) on a pixel grid inside the true view field and inside the image."""
    c = np.asarray(true["center"], dtype=float)
    R = float(true["radius"])
    g = np.arange(-R, R + 1e-9, step)
    uu, vv = np.meshgrid(c[0] + g, c[1] + g)
    px = np.column_stack([uu.ravel(), vv.ravel()])
    A = np.asarray(true.get("affine", np.eye(2)), dtype=float)
    keep = (np.linalg.norm((px - c) @ A.T, axis=1) <= R) & (px[:, 0] >= 0) & (px[:, 0] <= true["width"]) & \
           (px[:, 1] >= 0) & (px[:, 1] <= true["height"])
    px = px[keep]
    return vector_angle_deg(rays_of_pixels(est, px), rays_of_pixels(true, px))


def calibrate(build: Path, images: Path, out: Path, fov: float, extra=()) -> tuple[int, str, float]:
    t0 = time.time()
    proc = subprocess.run([find_executable("omni_calibrate", build), "--images", str(images), "--fov", str(fov),
                           "--out", str(out), "--seed", "0", "--quiet", *extra],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc.returncode, proc.stderr.strip(), time.time() - t0


def report(name: str, calib: dict, gt: dict) -> None:
    ct, ce = gt["camera"], calib["camera"]
    err = lens_error_in_image(ce, ct)
    print(f"[{name}] lens: a {ce['a']:.5f} (true {ct['a']:.5f}), b {ce['b']:.5f} (true {ct['b']:.5f}), centre "
          f"({ce['center'][0]:.2f}, {ce['center'][1]:.2f}) (true ({ct['center'][0]:.2f}, {ct['center'][1]:.2f})), "
          f"radius {ce['radius']:.2f} (true {ct['radius']:.2f}), fov {ce.get('fov_deg', float('nan')):.2f}")
    print(f"[{name}] ray-angle error over the view field inside the image: median {np.median(err):.3f} deg, "
          f"max {err.max():.3f} deg ({err.size} grid pixels)")
    pe = pair_errors(calib, gt)
    for p in pe:
        print(f"[{name}]   pair {p['i']}-{p['j']}: inliers {p['inliers']:5d}, rotation error {p['rotation_deg']:.3f} "
              f"deg, translation direction error {p['translation_deg']:.3f} deg")
    if pe:
        inl = np.array([p["inliers"] for p in pe])
        print(f"[{name}] inliers per pair: median {np.median(inl):.0f}, min {inl.min()}, max {inl.max()}; "
              f"{len(pe)} of {len(gt['frames']) - 1} consecutive pairs estimated")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="/tmp/bench_realistic")
    ap.add_argument("--width", type=int, default=800)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--spp", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    build, out = Path(args.build).resolve(), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    render = out / "render"
    # A general motion: the turntable with its optical axis tilted out of the table's plane (rotation about an
    # axis that is not the optical one, and a translation along a circle).
    cmd = [find_executable("omni_render", build), "--preset", "realistic", "--motion", "turntable",
           "--frames", str(args.frames), "--step", "8", "--axis", "1,-0.25,0.35", "--turntable-radius", "0.35",
           "--width", str(args.width), "--spp", str(args.spp), "--seed", str(args.seed), "--quiet",
           "--out", str(render)]
    t0 = time.time()
    subprocess.run(cmd, check=True)
    print("render:", " ".join(cmd[1:]), f"({time.time() - t0:.1f} s)")
    gt = load_json(render / "ground_truth.json")
    ct = gt["camera"]
    print(f"camera: {ct['width']}x{ct['height']}, fov {ct['fov_deg']:g}, radius {ct['radius']:g} px, "
          f"a {ct['a']:.5f}, b {ct['b']:g}; photometry {gt['render']['photometry']}")

    code, err, dt = calibrate(build, render / "images", out / "calib.json", ct["fov_deg"])
    print(f"\nomni_calibrate --images {render / 'images'} --fov {ct['fov_deg']:g}: exit {code} ({dt:.1f} s)")
    if code == 0:
        report("images only", load_json(out / "calib.json"), gt)
    else:
        print("[images only] FAILED:", err.splitlines()[-1] if err else "(no message)")
    c = ct["center"]
    code, err, dt = calibrate(build, render / "images", out / "calib_vf.json", ct["fov_deg"],
                              ["--center", str(c[0]), str(c[1]), "--radius", str(ct["radius"])])
    print(f"\nomni_calibrate ... --center {c[0]:g} {c[1]:g} --radius {ct['radius']:g} (the true view field): "
          f"exit {code} ({dt:.1f} s)")
    if code == 0:
        report("true view field", load_json(out / "calib_vf.json"), gt)
    else:
        print("[true view field] FAILED:", err.splitlines()[-1] if err else "(no message)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
