#!/usr/bin/env python3
"""View-field detection on renders that show each cause of a wrong field in real images: vignetting that fades
into the border, an indoor scene dark near the rim, the camera's body over a third of the rim, bright windows whose
glare bleeds across the boundary, and the circle clipped by the sensor (a "full-frame" fisheye). Every frame of a
rendered turntable sequence (omni_render, room scene) gets the cause applied with numpy, then 8-bit sensor noise
(sigma 1.5 levels over a black level of 2); cvomni.detectViewField runs on each frame and the table gives the
centre error (px) and the radius error (%) against the renderer's ground truth, median and worst over the frames.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_view_field.py [--frames 10] [--walk-only]

--walk-only runs detectViewField(refineAtStep=False): the boundary points of the threshold walk alone, as the
detector located them before the search for the rim's step. With a PYTHONPATH of another build (one without that
option), the defaults of that build are measured.
"""

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

import cvomni
from cvomni.calibrate import find_executable, load_json

WIDTH, HEIGHT = 640, 480
CENTRE, RADIUS, FOV = (320.6, 241.3), 218.0, 190.0


def render(out, width, height, centre, radius, frames):
    exe = find_executable("omni_render", Path(cvomni.__file__).resolve().parent.parent.parent)
    subprocess.run([exe, "--scene", "room", "--motion", "turntable", "--frames", str(frames), "--step", "15",
                    "--width", str(width), "--height", str(height), "--model", "division", "--fov", str(FOV),
                    "--b", "-0.5", "--radius", str(radius), "--center", f"{centre[0]},{centre[1]}", "--spp", "2",
                    "--seed", "1", "--quiet", "--out", str(out)], check=True, stdout=subprocess.DEVNULL)
    gt = load_json(out / "ground_truth.json")
    imgs = [cv2.imread(str(p), cv2.IMREAD_COLOR).astype(np.float64) / 255.0
            for p in sorted((out / "images").glob("*.png"))]
    return imgs, np.array(gt["camera"]["center"], float), float(gt["camera"]["radius"])


def polar(shape, centre, radius):
    v, u = np.mgrid[0:shape[0], 0:shape[1]].astype(np.float64) + 0.5
    du, dv = u - centre[0], v - centre[1]
    return np.hypot(du, dv) / radius, np.degrees(np.arctan2(dv, du)) % 360.0


def sensor(img, rng):
    """8-bit sensor: noise sigma 1.5 levels over a black level of 2, rounded and clipped."""
    return np.clip(img * 255.0 + rng.normal(2.0, 1.5, img.shape), 0, 255).astype(np.uint8)


def vignetting(img, k, c, R):
    rho, _ = polar(img.shape[:2], c, R)
    return img * (1.0 - 0.95 * np.minimum(rho, 1.0) ** 4)[..., None]  # 5 % of the brightness at the rim


def dark_rim(img, k, c, R):
    rho, az = polar(img.shape[:2], c, R)
    t = np.clip((rho - 0.7) / 0.3, 0, 1)
    s = t * t * (3 - 2 * t)
    arc = ((az - 40.0 * k) % 360.0) < 300.0  # 300 degrees of the rim falling to 3 %
    return img * np.where(arc, 1.0 - 0.97 * s, 1.0)[..., None]


def body(img, k, c, R):
    rho, az = polar(img.shape[:2], c, R)
    t = ((az - 60.0) % 360.0) / 140.0  # 140 degrees, 35 % of the radius deep at its middle
    on = (t < 1) & (rho <= 1.0) & (rho > 1.0 - 0.35 * np.sqrt(np.clip(np.sin(np.pi * np.clip(t, 0, 1)), 0, 1)))
    v, u = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    pattern = 1.0 + 0.3 * np.sin(0.21 * u + 0.5 * np.sin(0.13 * v)) * np.cos(0.17 * v)
    out = img.copy()
    out[on] = (0.03 * pattern[on])[:, None]
    return out


def bleeding(img, k, c, R):
    rho, az = polar(img.shape[:2], c, R)
    windows = ((rho > 0.8) & (rho <= 1.0) & (((az - 200.0 - 30.0 * k) % 360.0) < 120.0)).astype(np.float64) * 8.0
    glare = cv2.GaussianBlur(windows, (0, 0), 8.0)
    return np.maximum(img, windows[..., None]) + 0.12 * glare[..., None]


def clipped(img, k, c, R):
    return img  # the render itself: the circle cut at the top and the bottom


CAUSES = [("vignetting into the border (5 % at the rim)", vignetting),
          ("indoor scene dark at the rim (3 % over 300 deg)", dark_rim),
          ("body over 140 deg of the rim", body),
          ("bright windows bleeding (glare sigma 8 px)", bleeding),
          ("circle clipped by the sensor (R = 1.2 H/2)", clipped)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--walk-only", action="store_true")
    args = ap.parse_args()
    kwargs = dict(refineAtStep=False) if args.walk_only else {}
    work = Path(tempfile.mkdtemp(prefix="bench_view_field_"))
    try:
        seq = render(work / "full", WIDTH, HEIGHT, CENTRE, RADIUS, args.frames)
        # The clipped field: the circle of radius 240 in a 640 x 400 image (rendered taller and cropped).
        tall, ct, rt = render(work / "tall", 640, 520, (320.3, 260.6), 240.0, args.frames)
        cropped = ([im[60:460] for im in tall], ct - np.array([0.0, 60.0]), rt)
        print(f"cvomni from {Path(cvomni.__file__).parent}, {args.frames} frames per cause"
              f"{', refineAtStep=False' if args.walk_only else ''}\n")
        print("| cause | centre error px, median / worst | radius error %, median / worst | frames failed |")
        print("|---|---|---|---|")
        for name, cause in CAUSES:
            imgs, c, R = cropped if cause is clipped else seq
            rng = np.random.default_rng(7)
            dc, dr, failed = [], [], 0
            for k, im in enumerate(imgs):
                frame = sensor(cause(im, k, c, R), rng)
                try:
                    centre, radius = cvomni.detectViewField(frame, **kwargs)
                except ValueError:
                    failed += 1
                    continue
                dc.append(float(np.hypot(centre[0] - c[0], centre[1] - c[1])))
                dr.append(100.0 * abs(radius - R) / R)
            stat = (lambda v: f"{np.median(v):.3f} / {np.max(v):.3f}" if v else "-")
            print(f"| {name} | {stat(dc)} | {stat(dr)} | {failed} of {len(imgs)} |")
            sys.stdout.flush()
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
