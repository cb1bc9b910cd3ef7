#!/usr/bin/env python3
"""Real lens curves against omni_calibrate (a benchmark program, not a test): renders through two published lens
calibrations, then `omni_calibrate --lens-model auto` and `--lens-model division` from the images alone, and the
largest ray-angle error of each result against the ground truth.

- TUM-VI (camera 0 of the TUM visual-inertial dataset, the double-sphere calibration: fx 158.286, fy 158.274,
  cx 254.961, cy 256.889, xi -0.17213, alpha 0.59312 at 512 x 512), rendered at 1024 x 1024 (focal lengths and
  principal point scaled by 2, pixel centres at +0.5), a 195-degree circle clipped by the square image;
- WoodScape (its radial polynomial: k1..k4 = 339.749, -31.988, 48.275, -7.201, cx_offset 3.942, cy_offset -3.093,
  aspect 1 at 1280 x 966), rendered at 1024 x 773 (the polynomial and the offsets scaled by 0.8), 190 degrees;
- division (`--lens division`, the control): the paper's own lens, 190 degrees at a radius of 0.47 width, b R^2 = -0.15,
  where "auto" must choose division and give the division model's error.

Each: 10 frames of a tilted turntable (a general motion: rotation about an axis that is not the optical one, and a
translation along a circle), the textured room. The error is reported over the whole view field of the truth
(maxRayAngleBetween(truth, estimate), which includes the parts of the circle outside the image, where there are no
observations) and over the part of it inside the image.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_real_lenses.py [--build build] [--out /tmp/bench_real_lenses]
        [--frames 10] [--width 1024] [--lens tumvi,woodscape,division] [--models auto,division]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import cvomni
from cvomni.calibrate import find_executable


def lenses(width: int) -> dict:
    """The two lenses at the given width: (model, params, image width, height, fov)."""
    s = width / 512.0
    tumvi = [158.286 * s, 158.274 * s, (254.961 + 0.5) * s, (256.889 + 0.5) * s, -0.17213, 0.59312]
    w = width / 1280.0
    h = int(round(966 * w))
    woodscape = [339.749 * w, -31.988 * w, 48.275 * w, -7.201 * w, 3.942 * w, -3.093 * w, 1.0]
    # The control: the paper's own lens (190 degrees at 0.47 width, b R^2 = -0.15), where "auto" must keep division.
    R = 0.47 * width / 1000.0
    division = [-0.15 / (R * R), 0.47 * width]
    return {"tumvi": ("ds", tumvi, width, width, 195.0), "woodscape": ("radial_poly", woodscape, width, h, 190.0),
            "division": ("division", division, width, width, 190.0)}


def max_error_in_image(truth: cvomni.OmniCamera, est: cvomni.OmniCamera, step: float = 2.0) -> float:
    """Degrees: the largest ray angle between the two cameras on a pixel grid of the truth's view field inside the
    image (180 where the estimate has no ray)."""
    c = np.asarray(truth.center, dtype=float)
    R = float(truth.radius)
    g = np.arange(-R, R + 1e-9, step)
    uu, vv = np.meshgrid(c[0] + g, c[1] + g)
    px = np.column_stack([uu.ravel(), vv.ravel()])
    A = np.asarray(truth.affine, dtype=float)
    keep = (np.linalg.norm((px - c) @ A.T, axis=1) <= R) & (px[:, 0] >= 0) & (px[:, 0] <= truth.width) & \
           (px[:, 1] >= 0) & (px[:, 1] <= truth.height)
    px = px[keep]
    rt, mt = truth.pixelsToRays(px, return_mask=True)
    re, me = est.pixelsToRays(px, return_mask=True)
    ok = mt.ravel().astype(bool)
    if not me.ravel()[ok].all():
        return 180.0
    cosang = np.clip(np.sum(rt[ok] * re[ok], axis=1), -1.0, 1.0)
    return float(np.degrees(np.arccos(cosang)).max())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="/tmp/bench_real_lenses")
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--spp", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--lens", default="tumvi,woodscape")
    ap.add_argument("--models", default="auto,division")
    ap.add_argument("--extra", default="", help="more omni_calibrate flags, space separated")
    args = ap.parse_args()
    build, out = Path(args.build).resolve(), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in args.lens.split(","):
        model, params, w, h, fov = lenses(args.width)[name]
        render = out / name / "render"
        if not (render / "ground_truth.json").exists():
            lens = (["--b", f"{params[0]:.9g}", "--radius", f"{params[1]:.9g}"] if model == "division" else
                    ["--params", ",".join(f"{p:.9g}" for p in params)])  # the radius where the model reaches --fov
            cmd = [find_executable("omni_render", build), "--scene", "room", "--model", model, *lens,
                   "--width", str(w), "--height", str(h),
                   "--fov", str(fov), "--motion", "turntable", "--frames", str(args.frames),
                   "--step", "8", "--axis", "1,-0.25,0.35", "--turntable-radius", "0.35", "--spp", str(args.spp),
                   "--seed", str(args.seed), "--quiet", "--out", str(render)]
            t0 = time.time()
            subprocess.run(cmd, check=True)
            print(f"[{name}] render: omni_render {' '.join(cmd[1:])} ({time.time() - t0:.0f} s)", flush=True)
        truth = cvomni.readCamera(str(render / "ground_truth.json"))
        print(f"[{name}] truth: {truth.model} {list(np.round(truth.params, 5))}, {truth.width}x{truth.height}, "
              f"radius {truth.radius:.1f} px, fov {truth.fov:.1f}", flush=True)
        for lm in args.models.split(","):
            calib = out / name / f"calib_{lm}.json"
            cmd = [find_executable("omni_calibrate", build), "--images", str(render / "images"), "--fov", str(fov),
                   "--lens-model", lm, "--out", str(calib), "--seed", "0", "--quiet", *args.extra.split()]
            t0 = time.time()
            proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            dt = time.time() - t0
            if proc.returncode != 0:
                msg = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "(no message)"
                print(f"[{name}] --lens-model {lm}: FAILED ({msg})", flush=True)
                rows.append((name, lm, "failed", float("nan"), float("nan"), dt))
                continue
            est = cvomni.readCamera(str(calib))
            full = cvomni.maxRayAngleBetween(truth, est)
            inside = max_error_in_image(truth, est)
            print(f"[{name}] --lens-model {lm}: {est.model} {(list(np.round(est.params, 5)) if est.params else [round(est.a, 5), round(est.b, 5)])}, centre "
                  f"({est.center[0]:.2f}, {est.center[1]:.2f}), radius {est.radius:.1f}: max ray-angle error "
                  f"{full:.3f} deg over the view field, {inside:.3f} deg inside the image ({dt:.0f} s)", flush=True)
            rows.append((name, lm, est.model, full, inside, dt))
    print("\n| lens | --lens-model | chosen | max error, view field (deg) | max error, inside the image (deg) | time (s) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.3f} | {r[4]:.3f} | {r[5]:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
