"""The threshold that adapts to the data: findOmniEssential with its default (threshold estimated from the noise
scale of the residuals) against fixed thresholds and OpenCV's USAC_MAGSAC.

python -m cvomni.bench threshold [--pairs 40] [--quick] [--levels 0.25,0.5,1,2,3] [--seed 0]

Data: independent two-view pairs of the noise benchmark (cvomni.bench.noise.make_two_views: the 183-degree division
lens of radius 480 px, b R^2 = -0.1, a rotation of 5, 10, 20 or 40 degrees in turn about a random axis, a
translation of 0.26 m, 300 correspondences of points at 2-8 m, 30 % of them outliers (a random point of the view
field in each view), Gaussian noise of sigma pixels in each coordinate of both points), the same pairs for every
method. Methods:

* auto: findOmniEssential(points1, points2, camera0) with its defaults (told only the view field);
* fixed T: the same with threshold=T pixels, for T in FIXED (the old default was 1 px); "best fixed" is, per noise
  level, the fixed threshold of least median ray-angle error;
* USAC_MAGSAC: cv2.findEssentialMat(method=cv2.USAC_MAGSAC) given the true lens: the rays of the noisy pixels under
  the true lens, as perspective points x/z, y/z (K = I) where both rays are in front (z > 0.05), its threshold (the
  upper bound of MAGSAC's sigma) 10 px converted with the lens's angle per pixel at the centre; then
  cv2.recoverPose. It has no lens to estimate (no ray-angle error) and sees only the rays in front;
* floor: the two-view gold standard (bundleAdjustOmni of the true correspondences alone, lens and pose free,
  started from the refined estimate on them), the README's floor: what no estimator beats but by a prior.

Errors: ray-angle = max over the view field of |theta_est - theta_true| (degrees), rotation, translation direction
(degrees): medians over the pairs; precision and recall of the inlier mask against the true labels: means over the
pairs (for USAC_MAGSAC over the correspondences it was given); sigma: the mean of OmniEssentialInfo.noiseSigma.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

import cvomni

from . import common as C
from . import noise as N

LEVELS = (0.25, 0.5, 1.0, 2.0, 3.0)
FIXED = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.5, 6.0, 9.0)
OUTLIERS = 0.30
MAGSAC_MAX_PX = 10.0


def _dir_err(t_est, t):
    t_est = np.ravel(t_est) / np.linalg.norm(t_est)
    return float(np.degrees(np.arccos(np.clip(abs(t_est @ np.ravel(t)), -1, 1))))


def _omni(cam, camera0, p1, p2, inl, Rt, tt, threshold, seed):
    t0 = time.thread_time()
    E, c, mask, info = cvomni.findOmniEssential(p1, p2, camera0, threshold=threshold, seed=seed, return_info=True)
    ms = 1e3 * (time.thread_time() - t0)
    nan = float("nan")
    if E is None:
        return dict(ray=nan, rot=nan, tdir=nan, precision=0.0, recall=0.0, sigma=nan, ms=ms)
    _, R, t, _ = cvomni.recoverOmniPose(E, p1, p2, c, mask)
    m = mask.astype(bool)
    return dict(ray=float(np.max(C.ray_angle_profile(c.theta, cam)[1])), rot=C.rotation_error_deg(R, Rt),
                tdir=C.direction_error_deg(t, tt), precision=float((m & inl).sum() / max(m.sum(), 1)),
                recall=float((m & inl).sum() / max(inl.sum(), 1)), sigma=info.noiseSigma, ms=ms,
                threshold=info.threshold)


def _magsac(cv2, cam, p1, p2, inl, Rt, tt):
    q1, q2 = cam.pixelsToRays(p1), cam.pixelsToRays(p2)
    front = (q1[:, 2] > 0.05) & (q2[:, 2] > 0.05)
    n1 = np.ascontiguousarray(q1[front, :2] / q1[front, 2:])
    n2 = np.ascontiguousarray(q2[front, :2] / q2[front, 2:])
    thr = MAGSAC_MAX_PX * cam.a / cam.scale
    t0 = time.thread_time()
    E, m = cv2.findEssentialMat(n1, n2, np.eye(3), cv2.USAC_MAGSAC, 0.999, thr, 10000)
    ms = 1e3 * (time.thread_time() - t0)
    nan = float("nan")
    if E is None or E.shape != (3, 3):
        return dict(ray=nan, rot=nan, tdir=nan, precision=0.0, recall=0.0, sigma=nan, ms=ms)
    _, R, t, _ = cv2.recoverPose(E, n1, n2, np.eye(3), mask=m.copy())
    m = m.ravel().astype(bool)
    sub = inl[front]
    return dict(ray=nan, rot=C.rotation_error_deg(R, Rt), tdir=_dir_err(t, tt),
                precision=float((m & sub).sum() / max(m.sum(), 1)), recall=float((m & sub).sum() / max(sub.sum(), 1)),
                sigma=nan, ms=ms)


def _pairs(data, sigma, pairs, seed):
    """(cam, camera0, generator of (p1, p2, inl, R, t)) of one noise level: data "two-view" (the noise benchmark's
    pairs) or "speed" (the speed benchmark's)."""
    if data == "speed":
        from . import speed as S
        cam, camera0 = S._cameras()
        return cam, camera0, (S.make_data(cam, 300, OUTLIERS, sigma, seed + k) for k in range(pairs))
    cam = N.true_camera()
    camera0 = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    rng = np.random.default_rng(seed)
    return cam, camera0, (N.make_two_views(cam, N.ROTATIONS[k % len(N.ROTATIONS)], sigma, OUTLIERS, rng)
                          for k in range(pairs))


def run(levels=LEVELS, pairs=40, fixed=FIXED, seed=0, floor=True, data="two-view", log=None):
    """{level: {method: [per-pair dicts]}} on the same pairs for every method."""
    try:
        import cv2
        cv2.setNumThreads(1)
    except ImportError:
        cv2 = None
        if log:
            log("cvomni.bench threshold: cv2 is not installed: the USAC_MAGSAC row is skipped")
    out = {}
    for li, sigma in enumerate(levels):
        cam, camera0, gen = _pairs(data, sigma, pairs, 1000 * seed + 7919 * li + 23)
        res = out.setdefault(sigma, {})
        t0 = time.perf_counter()
        for k, (p1, p2, inl, Rt, tt) in enumerate(gen):
            tt = np.ravel(tt) / np.linalg.norm(tt)
            res.setdefault("auto", []).append(_omni(cam, camera0, p1, p2, inl, Rt, tt, None, k))
            for T in fixed:
                res.setdefault(f"fixed {T:g}", []).append(_omni(cam, camera0, p1, p2, inl, Rt, tt, T, k))
            if cv2 is not None:
                res.setdefault("USAC_MAGSAC", []).append(_magsac(cv2, cam, p1, p2, inl, Rt, tt))
            if floor:
                e = N.two_view_errors(cam, camera0, p1[inl], p2[inl], inl[inl], Rt, tt, 3.0 * max(sigma, 0.5), k,
                                      True, bundle=True)
                res.setdefault("floor", []).append(dict(e, precision=float("nan"), recall=float("nan"),
                                                        sigma=float("nan"), ms=float("nan")))
        if log:
            log(f"cvomni.bench threshold: {sigma:g} px done ({time.perf_counter() - t0:.0f} s)")
    return out


def summarise(rows):
    """Per method: median ray / rot / tdir / ms, mean precision / recall / sigma."""
    def mean(v):
        v = np.asarray(v, float)
        v = v[np.isfinite(v)]
        return float(np.mean(v)) if v.size else float("nan")
    return {q: (C.nanmedian([r[q] for r in rows]) if q in ("ray", "rot", "tdir", "ms")
                else mean([r[q] for r in rows])) for q in ("ray", "rot", "tdir", "precision", "recall", "sigma", "ms")}


def table(results, every=False):
    """The Markdown table: per level auto, fixed 1 px, the best fixed threshold, USAC_MAGSAC, floor."""
    header = ["noise (px)", "method", "ray-angle (deg)", "rotation (deg)", "translation (deg)", "precision",
              "recall", "sigma est. (px)", "ms"]
    lines = []
    for sigma, res in results.items():
        summ = {m: summarise(r) for m, r in res.items()}
        fixed = [m for m in summ if m.startswith("fixed")]
        best = min(fixed, key=lambda m: (summ[m]["ray"] if math.isfinite(summ[m]["ray"]) else 1e9)) if fixed else None
        show = ["auto"] + (fixed if every else (["fixed 1"] if "fixed 1" in summ else []) +
                           ([best] if best and best != "fixed 1" else [])) + \
               [m for m in ("USAC_MAGSAC", "floor") if m in summ]
        for m in show:
            s = summ[m]
            name = {"auto": "findOmniEssential, default (auto)", "floor": "floor (gold standard)",
                    "USAC_MAGSAC": "cv2 USAC_MAGSAC, true lens"}.get(m, f"findOmniEssential, threshold {m[6:]} px")
            if m == best:
                name += " (best fixed)"
            lines.append([f"{sigma:g}", name, C.fmt(s["ray"]), C.fmt(s["rot"]), C.fmt(s["tdir"]),
                          C.fmt(s["precision"]), C.fmt(s["recall"]), C.fmt(s["sigma"]), C.fmt(s["ms"], 2)])
    return C.md_table(header, lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m cvomni.bench threshold", description=__doc__.split("\n\n")[0])
    p.add_argument("--pairs", type=int, default=40, help="pairs per noise level")
    p.add_argument("--quick", action="store_true", help="8 pairs per level, no floor")
    p.add_argument("--levels", default=",".join(f"{x:g}" for x in LEVELS), help="noise levels, px")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--data", choices=("two-view", "speed"), default="two-view",
                   help="the noise benchmark's pairs (0.26 m baseline) or the speed benchmark's (unit baseline)")
    p.add_argument("--all", action="store_true", help="every fixed threshold in the table, not only 1 px and the best")
    args = p.parse_args(argv)
    try:
        levels = tuple(float(x) for x in args.levels.split(",") if x.strip())
    except ValueError:
        p.error("--levels must be comma-separated numbers of pixels")
    if args.pairs < 1 or not levels or any(not (x >= 0 and math.isfinite(x)) for x in levels):
        p.error("need --pairs >= 1 and noise levels >= 0")
    pairs = 8 if args.quick else args.pairs
    t0 = time.perf_counter()
    results = run(levels, pairs, seed=args.seed, floor=not args.quick, data=args.data,
                  log=lambda m: print(m, file=sys.stderr, flush=True))
    print(f"{pairs} pairs per level, 300 correspondences, {100 * OUTLIERS:g} % outliers, "
          f"{time.perf_counter() - t0:.0f} s")
    print(table(results, args.all))
    return 0


if __name__ == "__main__":
    sys.exit(main())
