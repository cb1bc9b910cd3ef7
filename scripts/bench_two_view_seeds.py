"""The refined two-view estimate on the noise benchmark's data, over RANSAC seeds (the two-view accuracy targets).

`python -m cvomni.bench noise` gives one number per setting: the median over 5 trials of the median over the 9
pairs of a trial, each pair estimated with one RANSAC seed. At 1 px noise that number moves with the seeds (the
two-view lens/motion trade-off of a 0.26 m baseline leaves several inlier sets with nearly the same score, and
which one the robust loop settles on depends on its samples). This script re-runs the refined estimate
(findOmniEssential, refine=True, threshold max(1, 3 sigma)) on the same data with the seeds shifted by
0, 100, 200, ... and prints each offset's medians and their spread, so that a change to the estimator is judged on
more than one draw.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_two_view_seeds.py [--offsets 5] [--trials 5]
        [--noise 1.0] [--outliers 0.15 0.30] [--save FILE.npz] [--compare FILE.npz] [--true-inliers]
        [--paper | --bundle] [--fov-sigma S] [--fov-offset D] [--fov-check Z]

--paper runs the paper's estimate (refine=False: no local optimisation, no final refinement) instead of the refined
one; --bundle follows the refined one by the two-view gold standard (bundleAdjustOmni of the two frames on its
inliers, a scene point per correspondence): with --true-inliers, the floor of any estimator on these data.
--fov-sigma S gives findOmniEssential (and the --bundle adjustment) the field-of-view prior fovPriorSigma=S
(0 none, the default; < 0 exact), centred on the true view angle plus --fov-offset D degrees (a lens specification
D degrees off; camera0.fov, the 9-point stage's theta_m, moves with it even without a prior); --fov-check Z is
findOmniEssential's fovPriorCheck (the prior-data conflict above which the prior is dropped; 0, the default, never).
--true-inliers hands the estimator only the true correspondences of every pair: the floor of these data with the
outliers removed. --save writes every pair's errors (ray, R, t, precision, recall per outlier ratio); --compare reads
such a file of another build (same options) and prints the paired difference of the ray-angle error (and of the
precision and recall), pair by pair, with its standard error: an A/B of two builds on identical data and seeds,
e.g. 40 trials x 4 offsets = 1440 pairs:

    PYTHONPATH=old/python python scripts/bench_two_view_seeds.py --trials 40 --offsets 4 --save /tmp/old.npz
    PYTHONPATH=new/python python scripts/bench_two_view_seeds.py --trials 40 --offsets 4 --compare /tmp/old.npz
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import cvomni
from cvomni.bench import noise as N


def medians(cam, sigma, ratio, trials, frames, offset, pairs_out, true_inliers=False, refine=True, bundle=False,
            fov_sigma=0.0, fov_offset=0.0, fov_check=0.0):
    """Median over trials of the per-trial median over pairs: ray, R, t (deg), precision, recall; every pair's row
    is appended to pairs_out."""
    camera0 = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov + fov_offset)
    threshold = max(1.0, 3.0 * sigma)
    per_trial = []
    for k in range(trials):
        seed = N.trial_seed(k, sigma, ratio)  # the data of noise.run's trial k
        poses, pairs = N.make_sequence(cam, frames, sigma, ratio, seed)
        rows = []
        for p, (i, j, p1, p2, inl) in enumerate(pairs):
            Rt, tt = N._relative(poses, i, j)
            if true_inliers:  # the floor: the same estimator on the true correspondences alone
                p1, p2, inl = p1[inl], p2[inl], inl[inl]
            e = N.two_view_errors(cam, camera0, p1, p2, inl, Rt, tt, threshold, seed + p + offset, refine=refine,
                                  bundle=bundle, fov_sigma=fov_sigma, fov_check=fov_check)
            rows.append([e["ray"], e["rot"], e["tdir"], e["precision"], e["recall"]])
        pairs_out.extend(rows)
        per_trial.append(np.nanmedian(np.array(rows, float), axis=0))
    return np.median(np.array(per_trial), axis=0)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--offsets", type=int, default=5, help="seed offsets 0, 100, ... (default 5)")
    p.add_argument("--trials", type=int, default=5)
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("--noise", type=float, default=1.0)
    p.add_argument("--outliers", type=float, nargs="+", default=[0.15, 0.30])
    p.add_argument("--save", help="write every pair's errors to this .npz")
    p.add_argument("--compare", help="paired ray-angle difference against a --save file of another build")
    p.add_argument("--true-inliers", action="store_true",
                   help="give the estimator only the true correspondences (the floor that the outliers leave)")
    p.add_argument("--paper", action="store_true",
                   help="the paper's estimate (refine=False) instead of the refined one")
    p.add_argument("--bundle", action="store_true",
                   help="the refined estimate followed by the two-view bundle adjustment (the gold standard)")
    p.add_argument("--fov-sigma", type=float, default=0.0,
                   help="findOmniEssential's fovPriorSigma, degrees (0: no prior; < 0: exact)")
    p.add_argument("--fov-offset", type=float, default=0.0,
                   help="camera0.fov (the prior) minus the true view angle, degrees")
    p.add_argument("--fov-check", type=float, default=0.0,
                   help="findOmniEssential's fovPriorCheck (standard deviations; 0: the prior is never dropped)")
    a = p.parse_args(argv)
    if a.paper and a.bundle:
        p.error("--paper and --bundle exclude each other")
    if not (np.isfinite(a.fov_sigma) and np.isfinite(a.fov_offset)):
        p.error("--fov-sigma and --fov-offset must be finite")
    if not (np.isfinite(a.fov_check) and a.fov_check >= 0):
        p.error("--fov-check must be finite and >= 0")
    if a.offsets < 1 or a.trials < 1 or a.frames < 2 or a.noise < 0 or any(not 0 <= r < 1 for r in a.outliers):
        p.error("need offsets >= 1, trials >= 1, frames >= 2, noise >= 0 and outlier ratios in [0, 1)")
    cam = N.true_camera()
    kind = "paper" if a.paper else "bundle-adjusted" if a.bundle else "refined"
    print(f"{kind} two-view estimate, {a.noise:g} px, {a.trials} trials x {a.frames - 1} pairs, "
          f"RANSAC seeds shifted by 0..{100 * (a.offsets - 1)}"
          + (f", fov prior sigma {a.fov_sigma:g} deg" if a.fov_sigma else "")
          + (f", camera0.fov {a.fov_offset:+g} deg off" if a.fov_offset else "")
          + (f", prior check {a.fov_check:g}" if a.fov_sigma > 0 and a.fov_check > 0 else ""))
    print("outliers  offset   ray deg   R deg   t deg   precision  recall")
    saved = {}
    other = np.load(a.compare) if a.compare else None
    for ratio in a.outliers:
        rays = []
        pairs = []
        for o in range(a.offsets):
            m = medians(cam, a.noise, ratio, a.trials, a.frames, 100 * o, pairs, a.true_inliers, not a.paper, a.bundle,
                        a.fov_sigma, a.fov_offset, a.fov_check)
            rays.append(m[0])
            print(f"{100 * ratio:6.0f} %  {100 * o:6d}   {m[0]:7.3f}  {m[1]:6.3f}  {m[2]:6.3f}   {m[3]:8.4f}  {m[4]:6.4f}",
                  flush=True)
        r = np.array(rays)
        print(f"{100 * ratio:6.0f} %  ray-angle over the offsets: min {r.min():.3f}, median {np.median(r):.3f}, "
              f"mean {r.mean():.3f}, max {r.max():.3f} deg")
        P = np.array(pairs, float)
        key = f"outliers_{ratio:g}"
        saved[key] = P
        print(f"{100 * ratio:6.0f} %  over the {len(P)} pairs: ray-angle median {np.nanmedian(P[:, 0]):.3f}, "
              f"mean {np.nanmean(P[:, 0]):.3f} deg; precision {np.nanmean(P[:, 3]):.4f}, recall {np.nanmean(P[:, 4]):.4f}")
        if other is not None:
            if key not in other or other[key].shape != P.shape:
                print(f"{100 * ratio:6.0f} %  --compare: {a.compare} has no matching pairs for this ratio")
                continue
            d = P[:, 0] - other[key][:, 0]
            ok = np.isfinite(d)
            print(f"{100 * ratio:6.0f} %  this build - {a.compare}: ray-angle mean {np.mean(d[ok]):+.3f} "
                  f"+- {np.std(d[ok]) / np.sqrt(ok.sum()):.3f} deg (paired, {ok.sum()} pairs), median "
                  f"{np.nanmedian(other[key][:, 0]):.3f} -> {np.nanmedian(P[:, 0]):.3f}; better by > 1 deg "
                  f"{int((d < -1).sum())}, worse by > 1 deg {int((d > 1).sum())}")
            for col, name in ((3, "precision"), (4, "recall")):
                dc = P[:, col] - other[key][:, col]
                okc = np.isfinite(dc)
                print(f"{100 * ratio:6.0f} %  this build - {a.compare}: {name} mean {np.mean(dc[okc]):+.4f} "
                      f"+- {np.std(dc[okc]) / np.sqrt(okc.sum()):.4f} (paired)")
    if a.save:
        np.savez(a.save, **saved)
    return 0


if __name__ == "__main__":
    sys.exit(main())
