"""Is the bundle adjustment biased by wide pairs, or are the features? (docs/benchmarks.md, "Long videos")

On a turntable render made with --all-pairs, the world points of frame 0's correspondence files are projected into every
frame through the true camera (cvomni's raysToPixels, ground_truth.json's poses; no occlusion test, rays within 97 %
of the half view angle), with Gaussian pixel noise drawn once per (frame, point), so that the pairs share points as
SIFT keypoints do and form tracks. Then calibrateSequence and bundleAdjustSequence (the --fov prior of 1 degree, as
omni_calibrate runs them) on the pairs up to each gap apart, and the lens error over the view field.

    build/bin/omni_render --motion turntable --frames 13 --step 5 --width 384 --height 384 --fov 183 --b 0 \
        --spp 1 --points 300 --all-pairs --quiet --out /tmp/vid/r13
    PYTHONPATH=build/python .venv/bin/python scripts/bench_wide_pairs.py /tmp/vid/r13
"""

import argparse
import glob
from pathlib import Path

import numpy as np

import cvomni
from cvomni.calibrate import load_json, ray_angle_errors


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("render", type=Path)
    ap.add_argument("--noise", type=float, default=0.1, help="pixel noise sigma")
    ap.add_argument("--gaps", default="1,2,3,6,12")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    gt = load_json(args.render / "ground_truth.json")
    g = gt["camera"]
    cam = cvomni.OmniCamera(g["a"], g["b"], tuple(g["center"]), g["radius"], g["fov_deg"], g["scale"])
    # the points of frame 0's correspondence files (seen by frame 0 and another frame, unoccluded)
    X = np.vstack([np.loadtxt(f)[:, 4:7] for f in sorted(glob.glob(str(args.render / "correspondences/000000_*.txt")))])
    X = np.unique(np.round(X, 9), axis=0)
    rng = np.random.default_rng(args.seed)
    F = len(gt["frames"])
    pix = np.full((F, len(X), 2), np.nan)
    for f in gt["frames"]:
        R, t = np.array(f["R_cw"]), np.array(f["t_cw"])
        Xc = X @ R.T + t
        rays = Xc / np.linalg.norm(Xc, axis=1, keepdims=True)
        ok = np.degrees(np.arccos(np.clip(rays[:, 2], -1, 1))) < 0.97 * g["fov_deg"] / 2
        p = cam.raysToPixels(rays[ok])
        pix[f["index"], ok] = p + args.noise * rng.standard_normal(p.shape)
    cam0 = cvomni.OmniCamera.fromViewField(tuple(g["center"]), g["radius"], g["fov_deg"])

    def err(c):
        d = {"model": "division", "a": c.a, "b": c.b, "params": [c.a, c.b], "scale": c.scale,
             "center": [c.center[0], c.center[1]], "radius": c.radius, "fov_deg": c.fov}
        return ray_angle_errors(d, g, step=4.0).max()

    print("max gap | pairs | sequence: view angle, max lens error | bundle adjusted: view angle, max error, prior dropped")
    for maxgap in map(int, args.gaps.split(",")):
        P1, P2, PF = [], [], []
        for gap in range(1, maxgap + 1):
            for i in range(0, F - gap):
                j = i + gap
                idx = np.flatnonzero(np.isfinite(pix[i, :, 0]) & np.isfinite(pix[j, :, 0]))[:400]
                if len(idx) >= 20:
                    P1.append(pix[i, idx])
                    P2.append(pix[j, idx])
                    PF.append((i, j))
        PF = np.array(PF, np.int32)
        seq = cvomni.calibrateSequence(P1, P2, cam0, 3, PF, fovPriorSigma=1.0, seed=args.seed)
        ba = cvomni.bundleAdjustSequence(P1, P2, seq, PF, threshold=3.0, fovPrior=g["fov_deg"], fovPriorSigma=1.0)
        print(f"{maxgap} | {len(PF)} | {seq.camera.fov:.2f}, {err(seq.camera):.3f} deg | {ba.camera.fov:.2f}, "
              f"{err(ba.camera):.3f} deg, {ba.fovPriorDropped}")


if __name__ == "__main__":
    main()
