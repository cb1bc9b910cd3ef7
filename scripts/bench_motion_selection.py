"""selectOmniMotion against the baseline: how often a pair is called a rotation (no parallax above the noise), and
how far off the translation that findOmniEssential + recoverOmniPose report for it is, then the time of the call.

A 183-degree division lens (radius 480 px, b R^2 = -0.1), points at depths 2..8 m in every direction, a rotation of
about 6.5 degrees and a translation of the given length along x, 300 correspondences, 1 px noise, 0 % and 30 %
outliers, threshold 3 px; per baseline `--seeds` scenes. "GRIC E - R" is the margin by which the rotation model
wins (selectOmniMotion calls a rotation above 10).

    PYTHONPATH=build/python .venv/bin/python scripts/bench_motion_selection.py [--seeds 8] [--baselines 0.005 ...]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

import cvomni
from cvomni.bench import noise as N


def scene(cam, baseline, outliers, seed, n=300, sigma=1.0):
    """Correspondences of a motion X2 = R X1 + (baseline, 0, 0), and the rotation R."""
    rng = np.random.default_rng(seed)
    R = N._rodrigues(np.array([0.05, 0.1, 0.02]))
    d = rng.normal(size=(20 * n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    X = d * rng.uniform(2, 8, (len(d), 1))
    p1, ok1 = cam.raysToPixels(X, return_mask=True)
    p2, ok2 = cam.raysToPixels(X @ R.T + np.array([baseline, 0.0, 0.0]), return_mask=True)
    ok = np.flatnonzero(ok1.astype(bool) & ok2.astype(bool))[:n]
    p1 = p1[ok] + rng.normal(0, sigma, (len(ok), 2))
    p2 = p2[ok] + rng.normal(0, sigma, (len(ok), 2))
    out = rng.random(len(ok)) < outliers
    rr = (cam.radius - 1.0) * np.sqrt(rng.random(out.sum()))
    ph = rng.uniform(0, 2 * math.pi, out.sum())
    p2[out] = np.asarray(cam.center) + np.column_stack([rr * np.cos(ph), rr * np.sin(ph)])
    return p1, p2, R


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--baselines", type=float, nargs="+", default=[0.0, 0.005, 0.01, 0.02, 0.03, 0.05, 0.1])
    a = ap.parse_args(argv)
    if a.seeds < 1 or any(b < 0 for b in a.baselines):
        ap.error("need seeds >= 1 and baselines >= 0")
    cam = N.true_camera()
    prior = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    thr = 3.0
    print("baseline (m)  outliers  called rotation  t error median / max (deg)  GRIC E - R median")
    for base in a.baselines:
        for outliers in (0.0, 0.3):
            rot, terr, margin = 0, [], []
            for seed in range(a.seeds):
                p1, p2, _ = scene(cam, base, outliers, seed)
                E, c, mask = cvomni.findOmniEssential(p1, p2, prior, threshold=thr, seed=1)
                s = cvomni.selectOmniMotion(E, p1, p2, c, threshold=thr, mask=mask)
                rot += s.motion == cvomni.OMNI_MOTION_ROTATION
                margin.append(s.gricE - s.gricR)
                if base > 0:
                    _, _, t, _ = cvomni.recoverOmniPose(E, p1, p2, c, mask)
                    terr.append(math.degrees(math.acos(min(1.0, abs(float(t.ravel()[0]))))))
            tcol = f"{np.median(terr):8.1f} / {max(terr):5.1f}" if terr else "       -"
            print(f"{base:12.3f}  {100 * outliers:6.0f} %  {rot:7d} / {a.seeds:<3d}     {tcol:>22s}"
                  f"          {np.median(margin):8.1f}", flush=True)
    print("\ntime per call (thread CPU), 30 % outliers, 0.2 m baseline")
    for n in (300, 1000):
        p1, p2, _ = scene(cam, 0.2, 0.3, 1, n=n)
        E, c, mask = cvomni.findOmniEssential(p1, p2, prior, threshold=thr, seed=1)
        reps = 20
        t0 = time.thread_time()
        for _ in range(reps):
            cvomni.selectOmniMotion(E, p1, p2, c, threshold=thr, mask=mask)
        t1 = time.thread_time()
        for _ in range(reps):
            cvomni.findOmniEssential(p1, p2, prior, threshold=thr, seed=1)
        t2 = time.thread_time()
        print(f"  {len(p1)} points: selectOmniMotion {1e3 * (t1 - t0) / reps:.2f} ms, "
              f"findOmniEssential {1e3 * (t2 - t1) / reps:.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
