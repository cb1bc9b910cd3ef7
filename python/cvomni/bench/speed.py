"""Speed benchmark: findOmniEssential next to OpenCV's and PoseLib's calibrated essential-matrix estimators.

python -m cvomni.bench speed [--runs 9] [--n 1000] [--outliers 0.3] [--noise 0.5] [--threshold 1.5]

The same synthetic two-view data for all (a 183 degree camera, b R^2 = -0.15, the correspondences of points in
front of both views, 30 % of view 2 replaced by random points), in the same run, one thread, thread CPU time:

* cvomni.findOmniEssential: the lens (a, b) and E from the pixels, told only the view field, with --threshold, and
  with its default (threshold auto: estimated from the data);
* cv2.findEssentialMat (RANSAC and USAC_DEFAULT) and poselib.estimate_relative_pose, told the true camera: they
  get the true rays as perspective points x/z, y/z (K = I), which exist only for the correspondences whose rays
  are both in front (z > 0.05): a pinhole model cannot take rays past 90 degrees. Their threshold is the
  omni threshold converted with the lens's angle per pixel at the centre (a / scale), times 3 so that they find
  about as many of the true inliers (as perf_find_omni_essential does).

The minimal solvers run side by side too, on samples of the true correspondences of the same data:
cvomni.solveOmniMinimal on 9 points (one-parameter lens) and on 15 (two-parameter), and poselib.relpose_5pt on 5
true rays (the calibrated 5-point solver), each called through its Python binding (the binding's cost, a few
microseconds, is in all three; perf_lens_solvers times the C++ solves alone). Ratios are to relpose_5pt.
PoseLib runs twice: with its defaults but success_prob 0.999 (its defaults draw at least 1000 samples and three
times the adaptive count), and with the adaptive count of the others (min_iterations 0, dyn_num_trials_mult 1).
The table gives the median CPU time and its range over the runs, its ratio to USAC_DEFAULT's median, the
run-by-run (paired) ratio to USAC_DEFAULT on the same data (its median, and in how many runs the estimator was no
slower), and the median rotation and translation errors.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import cvomni

from . import common as C


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def _rotation(axis, deg):
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    th = np.radians(deg)
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def make_data(cam, n, outliers, noise, seed):
    """n correspondences X2 = R X1 + t of points seen in both views; returns px1, px2, rays1, rays2, inlier, R, t."""
    rng = np.random.default_rng(seed)
    R = _rotation(rng.normal(size=3), rng.uniform(5, 20))
    t = rng.normal(size=3)
    t /= np.linalg.norm(t)
    half = np.radians(cam.fov / 2)
    r1, r2 = [], []
    while len(r1) < n:
        z = rng.uniform(np.cos(half), 1.0, 4 * n)
        phi = rng.uniform(0, 2 * np.pi, 4 * n)
        s = np.sqrt(1 - z * z)
        d1 = np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)
        X2 = (d1 * rng.uniform(2.0, 8.0, (4 * n, 1))) @ R.T + t
        d2 = X2 / np.linalg.norm(X2, axis=1, keepdims=True)
        ok = np.arccos(np.clip(d2[:, 2], -1, 1)) < 0.995 * half
        r1.extend(d1[ok])
        r2.extend(d2[ok])
    r1, r2 = np.array(r1[:n]), np.array(r2[:n])
    px1 = cam.raysToPixels(r1) + rng.normal(0, noise, (n, 2))
    px2 = cam.raysToPixels(r2) + rng.normal(0, noise, (n, 2))
    inlier = np.ones(n, bool)
    k = int(round(outliers * n))
    idx = rng.choice(n, k, replace=False)
    rr = cam.radius * np.sqrt(rng.uniform(0, 0.98, k))
    ph = rng.uniform(0, 2 * np.pi, k)
    px2[idx] = np.stack([cam.center[0] + rr * np.cos(ph), cam.center[1] + rr * np.sin(ph)], axis=1)
    inlier[idx] = False
    return px1, px2, inlier, R, t


def _dir_err(t_est, t):
    """Angle between the translation directions, either sign (common.direction_error_deg keeps the sign)."""
    t_est = np.ravel(t_est) / np.linalg.norm(t_est)
    return float(np.degrees(np.arccos(np.clip(abs(t_est @ t), -1, 1))))


def _cameras():
    """The benchmark's camera (183 deg, b R^2 = -0.15, radius 480 px) and the prior every cvomni estimator gets."""
    R_view = 480.0 / 1000.0
    cam = cvomni.OmniCamera.fromFieldOfView(center=(640.0, 480.0), radius=480.0, fov=183.0, b=-0.15 / R_view ** 2)
    return cam, cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)


def _cpu(f):
    t0 = time.thread_time()
    out = f()
    return 1e3 * (time.thread_time() - t0), out


def run(runs=9, n=1000, outliers=0.3, noise=0.5, threshold=1.5, cv_factor=3.0, log=_log):
    """Returns {name: {"ms": [...], "rot": [...], "t": [...]}}; entries are missing for packages not installed."""
    try:
        import cv2
    except ImportError:
        cv2 = None
        log("cvomni.bench speed: cv2 (pip opencv-python-headless) is not installed: OpenCV rows skipped")
    try:
        import poselib
    except ImportError:
        poselib = None
        log("cvomni.bench speed: poselib (pip poselib) is not installed: PoseLib rows skipped")
    if cv2 is not None:
        cv2.setNumThreads(1)
    cam, prior = _cameras()
    thr_norm = cv_factor * threshold * cam.a / cam.scale  # radians per pixel at the centre
    rows = {}

    def add(name, ms, rot, t):
        r = rows.setdefault(name, {"ms": [], "rot": [], "t": []})
        r["ms"].append(ms)
        r["rot"].append(rot)
        r["t"].append(t)

    for run_ in range(runs):
        px1, px2, inlier, R, t = make_data(cam, n, outliers, noise, 1000 + run_)
        ms, (E, cam_est, mask) = _cpu(lambda: cvomni.findOmniEssential(px1, px2, prior, threshold=threshold,
                                                                         seed=run_))
        if E is None:
            add("cvomni.findOmniEssential", ms, 180.0, 180.0)
        else:
            _, Re, te, _ = cvomni.recoverOmniPose(E, px1, px2, cam_est, mask)
            add("cvomni.findOmniEssential", ms, C.rotation_error_deg(Re, R), _dir_err(te, t))
        # its default: the threshold estimated from the data
        ms, (E, cam_est, mask) = _cpu(lambda: cvomni.findOmniEssential(px1, px2, prior, seed=run_))
        name = "cvomni.findOmniEssential (threshold auto)"
        if E is None:
            add(name, ms, 180.0, 180.0)
        else:
            _, Re, te, _ = cvomni.recoverOmniPose(E, px1, px2, cam_est, mask)
            add(name, ms, C.rotation_error_deg(Re, R), _dir_err(te, t))
        # the true rays of both views, perspective where both are in front
        q1, q2 = cam.pixelsToRays(px1), cam.pixelsToRays(px2)
        front = (q1[:, 2] > 0.05) & (q2[:, 2] > 0.05)
        n1 = np.ascontiguousarray(q1[front, :2] / q1[front, 2:])
        n2 = np.ascontiguousarray(q2[front, :2] / q2[front, 2:])
        if cv2 is not None:
            for name, method in (("cv2.findEssentialMat USAC_DEFAULT", cv2.USAC_DEFAULT),
                                 ("cv2.findEssentialMat RANSAC", cv2.RANSAC)):
                ms, (E, m) = _cpu(lambda: cv2.findEssentialMat(n1, n2, np.eye(3), method, 0.999, thr_norm, 10000))
                if E is None or E.shape != (3, 3):
                    add(name, ms, 180.0, 180.0)
                    continue
                _, Rc, tc, _ = cv2.recoverPose(E, n1, n2, np.eye(3), mask=m)
                add(name, ms, C.rotation_error_deg(Rc, R), _dir_err(tc, t))
        if poselib is not None:
            pcam = {"model": "SIMPLE_PINHOLE", "width": 2, "height": 2, "params": [1.0, 0.0, 0.0]}
            for name, opt in (("poselib.estimate_relative_pose (defaults)", {"success_prob": 0.999}),
                              ("poselib.estimate_relative_pose (adaptive count)",
                               {"success_prob": 0.999, "min_iterations": 0, "dyn_num_trials_mult": 1.0})):
                opt = dict(opt, max_epipolar_error=thr_norm, seed=run_)
                ms, (pose, info) = _cpu(lambda: poselib.estimate_relative_pose(n1, n2, pcam, pcam, opt, {}))
                add(name, ms, C.rotation_error_deg(pose.R, R), _dir_err(pose.t, t))
    return rows


def run_minimal(samples=2000, seed=0):
    """Microseconds per call of the minimal solvers on random samples of true correspondences (one data set):
    {name: us}; PoseLib's row is missing when it is not installed."""
    try:
        import poselib
    except ImportError:
        poselib = None
    cam, prior = _cameras()
    px1, px2, _, _, _ = make_data(cam, 1000, 0.0, 0.5, 1000 + seed)
    q1, q2 = cam.pixelsToRays(px1), cam.pixelsToRays(px2)
    rng = np.random.default_rng(seed)

    def us_per_call(solve, d1, d2, m):
        picks = [rng.choice(len(d1), m, replace=False) for _ in range(samples)]
        a1 = [np.ascontiguousarray(d1[i]) for i in picks]
        a2 = [np.ascontiguousarray(d2[i]) for i in picks]
        t0 = time.thread_time()
        for u, v in zip(a1, a2):
            solve(u, v)
        return 1e6 * (time.thread_time() - t0) / samples

    out = {}
    for m in (9, 15):
        out[f"cvomni.solveOmniMinimal, {m} points"] = us_per_call(lambda u, v: cvomni.solveOmniMinimal(u, v, prior),
                                                                  px1, px2, m)
    if poselib is not None:
        out["poselib.relpose_5pt, 5 rays"] = us_per_call(poselib.relpose_5pt, q1, q2, 5)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m cvomni.bench speed", description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=9)
    p.add_argument("--n", type=int, default=1000, help="correspondences")
    p.add_argument("--outliers", type=float, default=0.3)
    p.add_argument("--noise", type=float, default=0.5, help="pixels")
    p.add_argument("--threshold", type=float, default=1.5, help="inlier threshold of findOmniEssential, pixels")
    args = p.parse_args(argv)
    if args.runs < 1 or args.n < 15 or not 0 <= args.outliers < 1 or args.noise < 0 or args.threshold <= 0:
        p.error("need --runs >= 1, --n >= 15, 0 <= --outliers < 1, --noise >= 0, --threshold > 0")
    rows = run(args.runs, args.n, args.outliers, args.noise, args.threshold)
    ref = rows.get("cv2.findEssentialMat USAC_DEFAULT")
    ref_ms = float(np.median(ref["ms"])) if ref else None
    print(f"{args.n} correspondences, {100 * args.outliers:.0f} % outliers, {args.noise} px noise, 183 deg, "
          f"{args.runs} runs, one thread, thread CPU time")
    print(f"{'estimator':50s} {'cpu ms':>8s} {'min-max':>13s} {'x USAC':>8s} {'paired':>8s} {'<= USAC':>9s} "
          f"{'rot deg':>8s} {'t deg':>8s}")
    for name, r in rows.items():
        ms = float(np.median(r["ms"]))
        spread = f"{min(r['ms']):6.2f}-{max(r['ms']):<6.2f}"
        ratio = f"{ms / ref_ms:8.2f}" if ref_ms else f"{'-':>8s}"
        if ref:
            per_run = np.asarray(r["ms"]) / np.maximum(np.asarray(ref["ms"]), 1e-9)
            paired = f"{np.median(per_run):8.2f} {int(np.sum(per_run <= 1.0)):4d}/{len(per_run):<4d}"
        else:
            paired = f"{'-':>8s} {'-':>9s}"
        print(f"{name:50s} {ms:8.2f} {spread} {ratio} {paired} {np.median(r['rot']):8.3f} {np.median(r['t']):8.3f}")
    minimal = run_minimal()
    ref_us = minimal.get("poselib.relpose_5pt, 5 rays")
    print(f"\n{'minimal solver, one call through its Python binding':50s} {'us':>8s} {'x 5pt':>8s}")
    for name, us in minimal.items():
        ratio = f"{us / ref_us:8.2f}" if ref_us else f"{'-':>8s}"
        print(f"{name:50s} {us:8.2f} {ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
