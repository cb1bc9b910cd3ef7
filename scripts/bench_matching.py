#!/usr/bin/env python3
"""Matching on realistic renders (a benchmark program, not a test): plain SIFT against RootSIFT, guided matching and
the rim's perspective views, on one render of `omni_render --preset realistic` (room-photo, JPEG 85, vignetting 0.6,
sensor noise 2 levels, a 190-degree circle clipped by a 4:3 sensor) on the tilted turntable of
scripts/bench_realistic.py.

For every consecutive pair and every variant: the matches, how many are right (the ground truth: the depth of each
point carried into the other frame by the true lens and poses lands within --tol px of its match, both ways), then
findOmniEssential on them as omni_calibrate runs it per pair (the true view field, the view angle as a prior of 1
degree, seed 0): the inliers, the right
inliers, the inlier ratio, and the lens error afterwards (ray angle against the true lens over the view field inside
the image, median over the pairs of each pair's median). Then omni_calibrate on the whole folder with each
configuration: its time and lens error.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_matching.py [--build build] [--out /tmp/bench_matching]
        [--frames 8] [--width 800] [--seed 0] [--tol 2] [--no-calibrate]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np

import cvomni
from cvomni.calibrate import find_executable, load_json, rays_of_pixels, vector_angle_deg
from cvomni.exr import read_exr
from cvomni.render import load


def lens_error_in_image(est: dict, true: dict, step: float = 4.0) -> np.ndarray:
    """Ray-angle errors (degrees) on a pixel grid inside the true view field and inside the image."""
    c = np.asarray(true["center"], dtype=float)
    R = float(true["radius"])
    g = np.arange(-R, R + 1e-9, step)
    uu, vv = np.meshgrid(c[0] + g, c[1] + g)
    px = np.column_stack([uu.ravel(), vv.ravel()])
    keep = (np.linalg.norm(px - c, axis=1) <= R) & (px[:, 0] >= 0) & (px[:, 0] <= true["width"]) & \
           (px[:, 1] >= 0) & (px[:, 1] <= true["height"])
    px = px[keep]
    return vector_angle_deg(rays_of_pixels(est, px), rays_of_pixels(true, px))


def camera_dict(cam, true: dict) -> dict:
    return {"model": "division", "a": cam.a, "b": cam.b, "scale": cam.scale, "center": list(cam.center),
            "radius": cam.radius, "fov_deg": cam.fov, "width": true["width"], "height": true["height"]}


class Truth:
    """The ground truth of the render: a match is right when each point, carried by its depth into the other frame,
    lands within tol px of the other point."""

    def __init__(self, seq):
        self.seq = seq
        self.cam = seq.true_camera()
        self.depth = [read_exr(seq.depth_path(k)) for k in range(len(seq))]

    def transfer(self, i: int, j: int, p: np.ndarray) -> np.ndarray:
        """Pixels of frame i -> pixels of frame j (NaN where there is no depth or no image)."""
        d = self.depth[i]
        h, w = d.shape
        x = np.clip(np.floor(p[:, 0]).astype(int), 0, w - 1)
        y = np.clip(np.floor(p[:, 1]).astype(int), 0, h - 1)
        z = d[y, x].astype(float)
        rays = self.cam.pixelsToRays(np.ascontiguousarray(p, dtype=float))
        Ri, ti = self.seq.pose(i)
        Rj, tj = self.seq.pose(j)
        Xw = (rays * z[:, None] - ti) @ Ri  # R^T (X_cam - t)
        Xj = Xw @ Rj.T + tj
        q = self.cam.raysToPixels(np.ascontiguousarray(Xj))
        q[(z <= 0) | (q[:, 0] < 0)] = np.nan
        return q

    def correct(self, i: int, j: int, p1: np.ndarray, p2: np.ndarray, tol: float) -> np.ndarray:
        if len(p1) == 0:
            return np.zeros(0, dtype=bool)
        e12 = np.linalg.norm(self.transfer(i, j, p1) - p2, axis=1)
        e21 = np.linalg.norm(self.transfer(j, i, p2) - p1, axis=1)
        with np.errstate(invalid="ignore"):
            return (e12 < tol) & (e21 < tol)


def estimate(p1, p2, camera0):
    """findOmniEssential as omni_calibrate runs it per pair (threshold estimated, the view angle as a prior of 1 degree,
    seed 0): E, camera, mask, info."""
    if len(p1) < 15:
        return None, None, np.zeros(len(p1), dtype=bool), None
    E, cam, mask, info = cvomni.findOmniEssential(p1, p2, camera0, seed=0, fovPriorSigma=1.0, return_info=True)
    return E, cam, np.asarray(mask).astype(bool).ravel(), info


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="/tmp/bench_matching")
    ap.add_argument("--width", type=int, default=800)
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--spp", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=2.0, help="pixels: a match is right within this of the truth")
    ap.add_argument("--no-calibrate", action="store_true", help="skip the omni_calibrate runs")
    args = ap.parse_args()
    build, out = Path(args.build).resolve(), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    render = out / "render"
    cmd = [find_executable("omni_render", build), "--preset", "realistic", "--motion", "turntable",
           "--frames", str(args.frames), "--step", "8", "--axis", "1,-0.25,0.35", "--turntable-radius", "0.35",
           "--width", str(args.width), "--spp", str(args.spp), "--seed", str(args.seed), "--quiet",
           "--out", str(render)]
    t0 = time.time()
    subprocess.run(cmd, check=True)
    print("render:", " ".join(cmd[1:]), f"({time.time() - t0:.1f} s)")
    seq = load(render)
    gt = seq.ground_truth
    ct = gt["camera"]
    truth = Truth(seq)
    c, radius, fov = tuple(ct["center"]), float(ct["radius"]), float(ct["fov_deg"])
    camera0 = cvomni.OmniCamera.fromViewField(c, radius, fov)
    images = [cv2.imread(str(seq.image_path(k)), cv2.IMREAD_COLOR) for k in range(len(seq))]
    vf = dict(center=c, radius=radius)

    variants = [  # name, rootSift, perspectiveRim, guided
        ("SIFT", False, False, False),
        ("RootSIFT", True, False, False),
        ("SIFT + guided", False, False, True),
        ("RootSIFT + guided", True, False, True),
        ("RootSIFT + rim views", True, True, False),
        ("RootSIFT + rim views + guided", True, True, True),
    ]
    rows = []
    for name, root, rim, guided in variants:
        stats = {"matches": [], "correct": [], "inliers": [], "correct_inliers": [], "ratio": [], "lens_med": [],
                 "lens_max": [], "rim_correct": []}
        t0 = time.time()
        for i in range(len(seq) - 1):
            j = i + 1
            p1, p2 = cvomni.matchFeatures(images[i], images[j], rootSift=root, perspectiveRim=rim, fov=fov, **vf)
            if guided:
                E, cam, mask, info = estimate(p1, p2, camera0)
                if E is not None and E.size:
                    p1, p2 = cvomni.guidedMatchFeatures(images[i], images[j], cam, E, info.noiseSigma, rootSift=root,
                                                        perspectiveRim=rim, fov=fov, **vf)
            ok = truth.correct(i, j, p1, p2, args.tol)
            E, cam, mask, info = estimate(p1, p2, camera0)
            # the rim: both points beyond 80 degrees off the axis (the true lens)
            th1 = np.arccos(np.clip(truth.cam.pixelsToRays(p1)[:, 2], -1, 1)) if len(p1) else np.zeros(0)
            th2 = np.arccos(np.clip(truth.cam.pixelsToRays(p2)[:, 2], -1, 1)) if len(p2) else np.zeros(0)
            rim_pts = (th1 > np.radians(80)) & (th2 > np.radians(80))
            stats["matches"].append(len(p1))
            stats["correct"].append(int(ok.sum()))
            stats["rim_correct"].append(int((ok & rim_pts).sum()))
            stats["inliers"].append(int(mask.sum()))
            stats["correct_inliers"].append(int((mask & ok).sum()))
            stats["ratio"].append(mask.sum() / max(1, len(p1)))
            if E is not None and E.size:
                err = lens_error_in_image(camera_dict(cam, ct), ct)
                stats["lens_med"].append(float(np.median(err)))
                stats["lens_max"].append(float(err.max()))
            else:
                stats["lens_med"].append(float("nan"))
                stats["lens_max"].append(float("nan"))
            print(f"[{name}] pair {i}-{j}: {len(p1)} matches, {ok.sum()} right ({ok.sum() / max(1, len(p1)):.1%}), "
                  f"{rim_pts.sum()} beyond 80 deg ({(ok & rim_pts).sum()} right); inliers {mask.sum()} "
                  f"({(mask & ok).sum()} right), lens error median {stats['lens_med'][-1]:.3f} deg, max "
                  f"{stats['lens_max'][-1]:.3f} deg", flush=True)
        secs = time.time() - t0
        rows.append((name, stats, secs))

    n = len(seq) - 1
    print(f"\n{n} consecutive pairs, {args.width} x {ct['height']}, tolerance {args.tol:g} px; medians over the pairs "
          "(right matches: also the fraction of all); time: this loop's, the guided variants detect the features twice "
          "(guidedMatchFeatures' image overload)\n")
    print("| variant | matches | right matches | right beyond 80 deg | inliers | right inliers | inlier ratio "
          "| wrong inliers (sum) | lens error median / max (deg) | time (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, s, secs in rows:
        med = lambda k: float(np.nanmedian(s[k]))  # noqa: E731
        print(f"| {name} | {med('matches'):.0f} | {med('correct'):.0f} ({np.sum(s['correct']) / max(1, np.sum(s['matches'])):.1%}) "
              f"| {med('rim_correct'):.0f} | {med('inliers'):.0f} | {med('correct_inliers'):.0f} | {med('ratio'):.1%} "
              f"| {np.sum(s['inliers']) - np.sum(s['correct_inliers'])} "
              f"| {med('lens_med'):.3f} / {med('lens_max'):.3f} | {secs:.1f} |")

    if args.no_calibrate:
        return 0
    print("\nomni_calibrate on the whole folder (--fov from the truth, seed 0):\n")
    print("| flags | time (s) | lens error median / max (deg) | inliers per pair (median) |")
    print("|---|---|---|---|")
    exe = find_executable("omni_calibrate", build)
    for flags in (["--no-root-sift", "--no-guided-matching"], ["--no-guided-matching"], [], ["--rim-views"]):
        outj = out / ("calib" + "".join(f.replace("-", "_") for f in flags) + ".json")
        t0 = time.time()
        proc = subprocess.run([exe, "--images", str(render / "images"), "--fov", f"{fov:g}", "--out", str(outj),
                               "--seed", "0", "--quiet", *flags], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True)
        secs = time.time() - t0
        label = " ".join(flags) or "(defaults)"
        if proc.returncode != 0:
            print(f"| {label} | {secs:.1f} | FAILED: {proc.stderr.strip().splitlines()[-1]} | |")
            continue
        calib = load_json(outj)
        err = lens_error_in_image(calib["camera"], ct)
        inl = [p["inliers"] for p in calib["pairs"]]
        print(f"| {label} | {secs:.1f} | {np.median(err):.3f} / {err.max():.3f} | {np.median(inl):.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
