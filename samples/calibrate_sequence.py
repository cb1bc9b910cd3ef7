#!/usr/bin/env python3
"""Calibrate a fisheye camera from a sequence of images and print its lens and trajectory.

The images-only chain of omni_calibrate (view field, SIFT matches of consecutive frames, the paper's approach
1, 2 or 3, bundle adjustment), driven from Python with cvomni.calibrate.calibrate_folder. When the folder
comes from omni_render (a ground_truth.json one level up), the estimate is compared with the truth.

  PYTHONPATH=build/python .venv/bin/python samples/calibrate_sequence.py build/demo/render/images --fov 183
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

from cvomni.calibrate import (calibrate_folder, load_json, pair_errors, ray_angle_errors, rotation_angle_deg)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("images", help="folder of fisheye images, in the order of their file names")
    ap.add_argument("--fov", type=float, default=183.0, help="nominal view angle of the lens, degrees")
    ap.add_argument("--approach", type=int, default=3, choices=(1, 2, 3), help="the paper's sequence approach")
    ap.add_argument("--no-bundle", action="store_true", help="skip the bundle adjustment")
    ap.add_argument("--out", default=None, help="where to keep calib.json (default: a temporary file)")
    args = ap.parse_args()

    out = args.out or str(Path(tempfile.mkdtemp()) / "calib.json")
    calib = calibrate_folder(args.images, args.fov, out, approach=args.approach, bundle=not args.no_bundle,
                             quiet=False)
    cam = calib["camera"]
    print(f"\nlens: a = {cam['a']:.5f}, b = {cam['b']:.5f}, view angle {cam['fov_deg']:.2f} deg at radius "
          f"{cam['radius']:.1f} px, centre ({cam['center'][0]:.1f}, {cam['center'][1]:.1f})  [{out}]")

    # The trajectory: the optical centre of frame k in the world (frame 0) is C = -R_cw^T t_cw. Consecutive
    # centres are one unit apart before the bundle adjustment (the scale of a step is not observable from two
    # views); the bundle adjustment keeps the first step's length and makes the others consistent with it.
    print("\nframe  image            optical centre (world = frame 0)     rotation from frame 0")
    for p in calib["poses"]:
        R, t = np.asarray(p["R_cw"]), np.asarray(p["t_cw"])
        C = -R.T @ t
        print(f"{p['index']:5d}  {p.get('image', ''):15s}  ({C[0]:+7.3f}, {C[1]:+7.3f}, {C[2]:+7.3f})"
              f"   {rotation_angle_deg(R, np.eye(3)):8.2f} deg")

    gt_path = Path(args.images).resolve().parent / "ground_truth.json"
    if gt_path.is_file():
        gt = load_json(gt_path)
        err = ray_angle_errors(cam, gt["camera"])
        print(f"\nagainst {gt_path}: ray-angle error over the view field median {np.median(err):.3f} deg, "
              f"max {err.max():.3f} deg")
        for e in pair_errors(calib, gt):
            print(f"  pair {e['i']}-{e['j']}: rotation error {e['rotation_deg']:.4f} deg, translation direction "
                  f"error {e['translation_deg']:.3f} deg")


if __name__ == "__main__":
    main()
