#!/usr/bin/env python3
"""Benchmark of the rig self-calibration from images (omni_calibrate --rig) on rendered rigs.

For every case: render the rig (omni_render --rig), calibrate it from its images alone (omni_calibrate --rig), and
report per camera
  - the lens: the largest ray-angle error over the true view field (cvomni.maxRayAngleBetween of the true camera,
    readCamera(ground_truth.json, index=k), and the estimated one, readCamera(calib.json, index=k)),
  - the extrinsic rotation error (the angle of R_cr_est R_cr_true^T) and the direction error of the camera's centre in
    the rig (-R_cr^T t_cr, est against true),
  - the same lens calibrated alone from the camera's own frames (omni_calibrate --images RIG/<camera>, --rim-views
    with --rim-views) when it has two
    or more,
and the panorama check: the panorama (cvomni.stitchPanorama, the masks applied) of every frame from the estimated
calibration against the one from the true calibration, NCC over the seams (the true panorama's coverage >= 2), with
two controls: the true calibration with camera 1's extrinsic rotated by 1 degree (about its vertical axis, and about
its horizontal axis).

The cases, in order: ring4 1 frame; ring4 5 frames (turntable); dual 5 frames (u-shape); a dual rig from a rig file
whose cameras have different lenses (ds on cam0, kb on cam1; u-shape). Results go to WORK/results.json, one case at a
time (a run can be stopped and resumed: cases already in it are skipped unless --redo).

    PYTHONPATH=build/python .venv/bin/python scripts/bench_rig.py --work /tmp/bench_rig [--width 640 --spp 2]
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import cv2  # noqa: E402
import cvomni  # noqa: E402

BIN = os.path.join(ROOT, "build", "bin")


def rotation_angle(R):
    """Degrees: the angle of a rotation matrix."""
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))))


def direction_angle(a, b):
    """Degrees between two vectors."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.degrees(np.arccos(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))))


def rot(axis, deg):
    """The rotation by deg degrees about a unit axis."""
    R, _ = cv2.Rodrigues(np.radians(deg) * np.asarray(axis, float))
    return R


def run(cmd, log):
    t = time.time()
    with open(log, "w") as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    return p.returncode, time.time() - t


def mixed_rig_file(path, width):
    """A back-to-back pair like `dual` (200 degrees, 0.03 m apart, the same body) whose cameras have different lenses:
    cam0 double sphere fitted to a division lens with b = -0.2, cam1 Kannala-Brandt fitted to an equidistant lens."""
    radius = 0.48 * width

    def fitted(b, model):
        R = radius / 1000.0  # the division lens in thousands of pixels, its a from theta(radius) = 100 degrees
        a = (1 + b * R * R) * np.radians(100.0) / R
        cam = cvomni.OmniCamera.fromModel("division", [a, b], width, width, radius=radius, fov=200.0)
        fit, err = cvomni.convertCamera(cam, model)
        return [float(x) for x in fit.params], err

    ds, e0 = fitted(-0.2, "ds")
    kb, e1 = fitted(0.0, "kb")
    rig = {"cameras": [
        {"name": "cam0", "model": "ds", "params": ds, "fov": 200, "width": width, "height": width, "radius": radius},
        {"name": "cam1", "model": "kb", "params": kb, "fov": 200, "width": width, "height": width, "radius": radius,
         "R_cr": [[-1, 0, 0], [0, 1, 0], [0, 0, -1]], "t_cr": [0, 0, -0.03]}],
        "body": [{"center": [0, 0.0, -0.015], "size": [0.05, 0.15, 0.016]},
                 {"center": [0, 0.135, -0.015], "size": [0.03, 0.12, 0.016]}]}
    with open(path, "w") as f:
        json.dump(rig, f, indent=1)
    return {"ds_fit_deg": e0, "kb_fit_deg": e1}


def panorama_check(out, calib, gt):
    """NCC at the seams of every frame's panorama: estimated vs true, and the 1-degree controls vs true."""
    names = [r["name"] for r in gt["rig"]]
    true_cams = [cvomni.readCamera(os.path.join(out, "ground_truth.json"), index=k) for k in range(len(names))]
    est_cams = [cvomni.readCamera(calib, index=k) for k in range(len(names))]
    est = json.load(open(calib))
    R_true = [np.array(r["R_cr"], float) for r in gt["rig"]]
    R_est = [np.array(r["R_cr"], float) for r in est["rig"]]
    masks = [cv2.imread(os.path.join(out, "images", n, "mask.png"), cv2.IMREAD_GRAYSCALE) for n in names]
    h = max(c.height for c in true_cams)
    size = (2 * h, h)
    controls = {"yaw1": rot([0, 1, 0], 1.0), "pitch1": rot([1, 0, 0], 1.0)}
    res = {}
    for fr in gt["frames"]:
        imgs = [cv2.imread(os.path.join(out, "images", n, fr["name"] + ".png"), cv2.IMREAD_GRAYSCALE) for n in names]
        ref, cov = cvomni.stitchPanorama(imgs, true_cams, R_true, size, masks=masks, return_coverage=True)
        seam = cov >= 2

        def ncc(p, highpass):
            a, b = ref.astype(float), p.astype(float)
            if highpass:  # the detail: the image less its Gaussian blur (sigma 2 px)
                a = a - cv2.GaussianBlur(a, (0, 0), 2.0)
                b = b - cv2.GaussianBlur(b, (0, 0), 2.0)
            a, b = a[seam], b[seam]
            a = a - a.mean()
            b = b - b.mean()
            return float(a @ b / np.sqrt((a @ a) * (b @ b)))

        pano = {"est": cvomni.stitchPanorama(imgs, est_cams, R_est, size, masks=masks)}
        for k, dR in controls.items():
            R = [r.copy() for r in R_true]
            R[1] = dR @ R[1]
            pano[k] = cvomni.stitchPanorama(imgs, true_cams, R, size, masks=masks)
        for k, p in pano.items():
            res.setdefault(k, []).append(ncc(p, False))
            res.setdefault(k + "_highpass", []).append(ncc(p, True))
        res.setdefault("seam_pixels", []).append(int(seam.sum()))
    return {k: (min(v) if k != "seam_pixels" else v) for k, v in res.items()}


def true_correspondences_check(out, per_pair=400, noise=0.3, seed=0):
    """calibrateRig alone, on the renderer's exact correspondences (per_pair of each pair, Gaussian noise of `noise`
    px, fixed seed) with the default options and with the 1-degree field-of-view prior omni_calibrate uses: the
    lenses' errors (degrees), to tell the matching's share of an error from calibrateRig's."""
    gt = json.load(open(os.path.join(out, "ground_truth.json")))
    names = [r["name"] for r in gt["rig"]]
    cams = [cvomni.readCamera(os.path.join(out, "ground_truth.json"), index=k) for k in range(len(names))]
    rng = np.random.default_rng(seed)
    pairs = []
    for p in gt["pairs"]:
        d = np.loadtxt(os.path.join(out, p["file"]), ndmin=2)
        if len(d) > per_pair:
            d = d[rng.choice(len(d), per_pair, replace=False)]
        d[:, :4] += rng.normal(0, noise, (len(d), 4))
        pairs.append((names.index(p["camera_i"]), int(p["frame_i"]), names.index(p["camera_j"]), int(p["frame_j"]),
                      d[:, 0:2], d[:, 2:4]))
    res = {}
    for sigma in (0.0, 1.0):
        r = cvomni.calibrateRig(cams, pairs, lensModels=[c.model for c in cams] if len({c.model for c in cams}) > 1
                                else None, fovPriorSigma=sigma)
        res[f"fov_sigma_{sigma:g}"] = [cvomni.maxRayAngleBetween(cams[k], r.cameras[k].camera)
                                       for k in range(len(names))]
    return res


def evaluate(out, calib, alone):
    """The errors of calib.json against ground_truth.json (and of each camera calibrated alone)."""
    gt = json.load(open(os.path.join(out, "ground_truth.json")))
    est = json.load(open(calib))
    cams = []
    for k, (g, e) in enumerate(zip(gt["rig"], est["rig"])):
        true = cvomni.readCamera(os.path.join(out, "ground_truth.json"), index=k)
        mine = cvomni.readCamera(calib, index=k)
        Rg, Re = np.array(g["R_cr"], float), np.array(e["R_cr"], float)
        tg, te = np.array(g["t_cr"], float), np.array(e["t_cr"], float)
        row = {"name": g["name"], "lens_deg": cvomni.maxRayAngleBetween(true, mine),
               "lens_std_deg": e["lens_std"]["ray_angle_deg"], "inliers": e["inliers"]}
        if k > 0:
            row["rotation_deg"] = rotation_angle(Re @ Rg.T)
            row["translation_direction_deg"] = direction_angle(-Re.T @ te, -Rg.T @ tg)
        if alone.get(g["name"]):
            row["alone_lens_deg"] = cvomni.maxRayAngleBetween(true, cvomni.readCamera(alone[g["name"]]))
        cams.append(row)
    return cams, gt


def bench_case(name, render_args, fov, args, lens_models=None):
    out = os.path.join(args.work, name)
    if not os.path.exists(os.path.join(out, "ground_truth.json")):
        cmd = [os.path.join(BIN, "omni_render")] + render_args + ["--width", str(args.width), "--spp", str(args.spp),
                                                                  "--quiet", "--out", out]
        rc, secs = run(cmd, os.path.join(args.work, name + "_render.log"))
        if rc != 0:
            raise SystemExit(f"{name}: the render failed (see {name}_render.log)")
    calib = os.path.join(out, "calib.json")
    cmd = [os.path.join(BIN, "omni_calibrate"), "--rig", os.path.join(out, "images"), "--fov", str(fov),
           "--out", calib, "--panorama", os.path.join(out, "panorama")]
    if lens_models:
        cmd += ["--lens-models", lens_models]
    if args.rim_views:
        cmd += ["--rim-views"]
    rc, secs = run(cmd, os.path.join(args.work, name + "_calibrate.log"))
    if rc != 0:
        return {"case": name, "error": open(os.path.join(args.work, name + "_calibrate.log")).read()[-2000:]}
    alone = {}
    for cam in sorted(os.listdir(os.path.join(out, "images"))):
        frames = [f for f in os.listdir(os.path.join(out, "images", cam)) if f != "mask.png"]
        if len(frames) < 2:
            continue
        a = os.path.join(out, f"alone_{cam}.json")
        cmd = [os.path.join(BIN, "omni_calibrate"), "--images", os.path.join(out, "images", cam), "--fov", str(fov),
               "--out", a, "--quiet"] + (["--rim-views"] if args.rim_views else [])
        if lens_models:
            cmd += ["--lens-model", lens_models.split(",")[sorted(os.listdir(os.path.join(out, "images"))).index(cam)]]
        rc2, _ = run(cmd, os.path.join(args.work, f"{name}_alone_{cam}.log"))
        alone[cam] = a if rc2 == 0 else None
    cams, gt = evaluate(out, calib, alone)
    pano = panorama_check(out, calib, gt)
    true_corr = true_correspondences_check(out)
    npanos = len([f for f in os.listdir(os.path.join(out, "panorama")) if f.endswith(".png")])
    return {"case": name, "render": render_args, "fov": fov, "lens_models": lens_models, "calibrate_seconds": secs,
            "cameras": cams, "panorama": pano, "panoramas_written": npanos, "true_correspondences_lens_deg": true_corr, "frames": len(gt["frames"])}


TARGETS = {"ring4_1": (0.2, 0.1, None), "ring4_5": (0.05, 0.05, 1.0), "dual_5": (0.1, 0.1, None),
           "mixed_5": (0.1, 0.1, None)}


def markdown(results):
    """The figures of results.json as a markdown table: per case the worst camera against the accuracy targets (TARGETS)."""
    def f(x, d=3):
        return "-" if x is None else f"{x:.{d}f}"

    rows = ["| case | lens, rig (max over cameras) | lens, each camera alone | rotation | translation direction | "
            "panorama NCC (high-pass) | 1-degree controls (yaw / pitch) | rig on true correspondences |",
            "|---|---|---|---|---|---|---|---|"]
    for name, r in results.items():
        if name.startswith("_") or "cameras" not in r:
            continue
        lens_t, rot_t, dir_t = TARGETS.get(name, (None, None, None))
        cams = r["cameras"]
        lens = max(c["lens_deg"] for c in cams)
        alone = [c.get("alone_lens_deg") for c in cams]
        rot = max((c["rotation_deg"] for c in cams if "rotation_deg" in c), default=None)
        tdir = max((c["translation_direction_deg"] for c in cams if "translation_direction_deg" in c), default=None)
        p = r["panorama"]
        tc = r.get("true_correspondences_lens_deg", {}).get("fov_sigma_1")
        per = " / ".join(f(c["lens_deg"]) for c in cams)
        rows.append(
            f"| {name} | {f(lens)} ({per}; target {f(lens_t, 2)}) | "
            f"{' / '.join(f(a) for a in alone) if any(a is not None for a in alone) else 'n/a (one frame)'} | "
            f"{f(rot)} (target {f(rot_t, 2)}) | {f(tdir, 2)}{'' if dir_t is None else f' (target {dir_t:g})'} | "
            f"{f(p['est'])} ({f(p['est_highpass'])}) | {f(p['yaw1'])} / {f(p['pitch1'])} "
            f"({f(p['yaw1_highpass'])} / {f(p['pitch1_highpass'])}) | "
            f"{'-' if tc is None else ' / '.join(f(x) for x in tc)} |")
    return "\n".join(rows)


def readme_rows(results):
    """The README's rows: per case the worst camera, the targets, each camera alone, the panorama's high-pass NCC."""
    labels = {"ring4_1": "ring4, 1 frame", "ring4_5": "ring4, 5 frames", "dual_5": "dual 200 deg, 5 frames",
              "mixed_5": "dual, ds + kb lenses, 5 frames"}
    rows = []
    for name, r in results.items():
        if name.startswith("_") or "cameras" not in r:
            continue
        lens_t, rot_t, dir_t = TARGETS[name]
        cams = r["cameras"]
        lens = max(c["lens_deg"] for c in cams)
        rot = max(c["rotation_deg"] for c in cams if "rotation_deg" in c)
        tdir = max(c["translation_direction_deg"] for c in cams if "translation_direction_deg" in c)
        alone = [c.get("alone_lens_deg") for c in cams]
        alone_text = "n/a" if all(a is None for a in alone) else f"{max(a for a in alone if a is not None):.3f}"
        p = r["panorama"]
        ok = lambda x, t: "" if t is None else (" (met)" if x <= t else " (not met)")  # noqa: E731
        rows.append(f"| {labels[name]} | {lens:.3f}{ok(lens, lens_t)} | {lens_t:g} | {rot:.3f}{ok(rot, rot_t)} | "
                    f"{rot_t:g} | {tdir:.2f}{ok(tdir, dir_t)} | {alone_text} | {p['est_highpass']:.3f} "
                    f"({p['yaw1_highpass']:.3f}, {p['pitch1_highpass']:.3f}) |")
    return "\n".join(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", default="/tmp/bench_rig")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--spp", type=int, default=2)
    ap.add_argument("--cases", default="ring4_1,ring4_5,dual_5,mixed_5")
    ap.add_argument("--redo", action="store_true")
    ap.add_argument("--rim-views", action="store_true", help="calibrate (the rig and each camera alone) with --rim-views")
    ap.add_argument("--table", action="store_true", help="only print results.json as a markdown table")
    ap.add_argument("--results", default=None, help="the results file (default WORK/results.json)")
    ap.add_argument("--add-true-correspondences", action="store_true",
                    help="only add calibrateRig on the true correspondences to the cases of results.json without it")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    results_path = args.results or os.path.join(args.work, "results.json")
    results = json.load(open(results_path)) if os.path.exists(results_path) and not args.redo else {}
    mixed_file = os.path.join(args.work, "mixed_rig.json")
    cases = {
        "ring4_1": (["--rig", "ring4", "--frames", "1"], 220, None),
        "ring4_5": (["--rig", "ring4", "--frames", "5"], 220, None),
        "dual_5": (["--rig", "dual", "--motion", "u-shape", "--frames", "5", "--step", "0.1"], 200, None),
        "mixed_5": (["--rig", mixed_file, "--motion", "u-shape", "--frames", "5", "--step", "0.1"], 200, "ds,kb"),
    }
    if args.table:
        print(markdown(results))
        print()
        print(readme_rows(results))
        return
    if args.add_true_correspondences:
        for name in args.cases.split(","):
            if name in results and "true_correspondences_lens_deg" not in results[name]:
                results[name]["true_correspondences_lens_deg"] = true_correspondences_check(
                    os.path.join(args.work, name))
                with open(results_path, "w") as f:
                    json.dump(results, f, indent=1)
                print(name, results[name]["true_correspondences_lens_deg"], flush=True)
        return
    for name in args.cases.split(","):
        if name in results:
            continue
        render_args, fov, models = cases[name]
        if name == "mixed_5" and not os.path.exists(mixed_file):
            results.setdefault("_mixed_rig_fit", mixed_rig_file(mixed_file, args.width))
        r = bench_case(name, render_args, fov, args, models)
        results[name] = r
        with open(results_path, "w") as f:
            json.dump(results, f, indent=1)
        print(json.dumps(r, indent=1), flush=True)


if __name__ == "__main__":
    main()
