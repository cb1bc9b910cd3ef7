"""Accuracy vs pixel noise, vs outlier ratio and (two views) vs rotation on synthetic correspondences
(the tables of docs/benchmarks.md).

A 183-degree division lens (radius 480 px, b R^2 = -0.1) moved like a hand-held camera: its centre on a circle
(radius 1.5 m, 10 degrees a frame: 0.26 m between consecutive centres), the optical axis horizontal and radial
plus pan, tilt and roll of up to 15 degrees about changing axes (a pure turntable, rotations about one axis, is
a near-degenerate motion for the lens: the scale of theta trades against the rotation angle), in an 8 x 3 x 8 m
box of points (three in four on its walls); one noisy observation per frame and point, 300 correspondences per
consecutive pair chosen as a tracker keeps its features (the same points while they stay visible), outliers
replacing the second point by a random one in the view field. Fixed seeds; medians over trials (and over the
pairs of a trial).

Methods:
- paper: findOmniEssential(refine=False) per pair (the paper's 9-then-15-point RANSAC), recoverOmniPose;
- refined: findOmniEssential(refine=True) per pair;
- refined-fov-prior: the same with the field-of-view prior of the lens specification (fovPriorSigma=1, centred on
  the true 183 degrees, as omni_calibrate's default --fov-sigma): the rim the two views leave weakly observed;
- many-view: the bundle adjustment of the whole sequence (bundleAdjustSequence, started from approach (3)
  of calibrateSequence with refined pairs), its lens and the relative motions of its poses;
- oracle: the true lens, the essential matrix from its rays (findEssentialWithLens: 8-point samples in the robust
  loop, the pose refined on the inliers with the lens fixed) and recoverOmniPose;
- oracle-many-view: the bundle adjustment of poses and points with the true lens held fixed (refineLens=false),
  started from the oracle's pairs: the floor of the many-view poses;
- many-view-from-truth: the bundle adjustment (lens free) on the same tracks started from the true lens and poses:
  the maximum-likelihood estimate the data allow, the floor of the many-view lens (when many-view matches it, its
  error is the data's, not the estimator's).

Two views vs their rotation (the sweep "rotation", at 1 px and 30 % outliers): the lens of one pair is observed
through the rotation between its views (a small rotation trades against the scale of theta), so the two-view
estimates are also measured on independent pairs of general motion, as in the C++ tests: a rotation of 5, 10, 20
or 40 degrees about a random axis, a translation of TWO_VIEW_BASELINE m in a random direction, 300 correspondences of
points at depths of 2-8 m along rays spread evenly over the first view (those the second view sees), outliers as
above, TWO_VIEW_PAIRS pairs per trial; the methods paper, refined and refined-fov-prior as above, and
- gold-standard: the two-view bundle adjustment (bundleAdjustOmni of the two frames, a scene point per
  correspondence, lens and pose free) of the true correspondences alone, started from the refined estimate on them:
  the floor of two views of these data, which no estimator beats but by a prior.

Inlier threshold: max(1 px, 3 sigma) for every method (a 1 px threshold at 1 px noise keeps about half of the
inliers). Errors: ray-angle = max over the view field of |theta_est(r) - theta_true(r)| (degrees); rotation = angle of
R_est' R_true; translation = angle between the unit translations; inlier precision / recall against the true
outlier labels (two-view methods).

    python -m cvomni.bench noise [--quick | --tiny] [--out DIR] [--trials N]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import cvomni

from . import common as C

NOISE_LEVELS = (0.0, 0.5, 1.0, 1.5, 2.0)
OUTLIER_RATIOS = (0.0, 0.15, 0.30, 0.45, 0.60)
NOISE_SWEEP_OUTLIERS = 0.30   # outlier ratio while the noise varies
OUTLIER_SWEEP_NOISE = 1.0     # noise while the outlier ratio varies
FOV_PRIOR_SIGMA = 1.0         # degrees: refined-fov-prior's fovPriorSigma (omni_calibrate's --fov-sigma default)
METHODS = ("paper", "refined", "refined-fov-prior", "many-view", "many-view-from-truth", "oracle", "oracle-many-view")
CIRCLE_RADIUS = 1.5           # m: consecutive optical centres 0.26 m apart (10 degrees on the circle)
ROTATIONS = (5.0, 10.0, 20.0, 40.0)  # degrees: the rotation sweep of independent two-view pairs
TWO_VIEW_METHODS = ("paper", "refined", "refined-fov-prior", "gold-standard")
TWO_VIEW_BASELINE = 0.26      # m, as between consecutive views of the sequence
TWO_VIEW_NOISE, TWO_VIEW_OUTLIERS = 1.0, 0.30  # the rotation sweep's setting (the accuracy target's)
TWO_VIEW_PAIRS = 40           # independent pairs per trial of the rotation sweep (a pair costs ~0.1 s)


def true_camera(fov=183.0, radius=480.0, b_r2=-0.10):
    R = radius / 1000.0
    return cvomni.OmniCamera.fromFieldOfView(center=(512.0, 512.0), radius=radius, fov=fov, b=b_r2 / R ** 2)


def _look_along(axis, C_):
    z = axis / np.linalg.norm(axis)
    y = np.array([0.0, 1.0, 0.0]) - z * z[1]
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    R = np.vstack([x, y, z])
    return R, -R @ C_


def make_sequence(cam, frames, sigma, outlier_ratio, seed, per_pair=300, num_points=1500, step_deg=10.0):
    """Poses (R_cw, t_cw), and per consecutive pair (points1, points2, is_inlier); step_deg: degrees along the circle
    between consecutive centres."""
    rng = np.random.default_rng(seed)
    lim = np.array([4.0, 1.5, 4.0])
    X = rng.uniform(-lim, lim, size=(num_points, 3))
    face = rng.integers(0, 6, num_points)
    on_wall = np.arange(num_points) % 4 != 0
    for k in np.flatnonzero(on_wall):
        X[k, face[k] // 2] = lim[face[k] // 2] * (1 if face[k] % 2 else -1)
    poses = []
    for f in range(frames):
        phi = math.radians(step_deg * f)
        d = np.array([math.sin(phi), 0.0, math.cos(phi)])
        R, t = _look_along(d, CIRCLE_RADIUS * d)
        # pan, tilt and roll about changing axes (as the C++ tests' general motion)
        Rw = _rodrigues(np.radians([15 * math.sin(0.7 * f), 12 * math.sin(0.5 * f + 0.5),
                                    10 * math.sin(0.4 * f + 1)]))
        C_ = -R.T @ t
        R = Rw @ R
        poses.append((R, -R @ C_))
    obs = []
    for R, t in poses:
        Xc = X @ R.T + t
        px, ok = cam.raysToPixels(Xc, return_mask=True)
        ok = ok.astype(bool) & (np.linalg.norm(Xc, axis=1) > 0.3)
        ok &= np.linalg.norm(px - np.asarray(cam.center), axis=1) < cam.radius - 1.0
        noisy = px + rng.normal(0.0, sigma, px.shape) if sigma > 0 else px.copy()
        obs.append((noisy, ok))
    # A tracker keeps its features while they stay visible: every pair takes the first per_pair points of one
    # random order of the points that both frames see.
    rank = np.empty(num_points, dtype=int)
    rank[rng.permutation(num_points)] = np.arange(num_points)
    pairs = []
    for f in range(frames - 1):
        both = np.flatnonzero(obs[f][1] & obs[f + 1][1])
        sel = both[np.argsort(rank[both], kind="stable")][:per_pair]
        p1 = obs[f][0][sel].copy()
        p2 = obs[f + 1][0][sel].copy()
        out = rng.random(sel.size) < outlier_ratio
        rr = (cam.radius - 1.0) * np.sqrt(rng.random(out.sum()))
        ph = rng.uniform(0, 2 * math.pi, out.sum())
        p2[out] = np.asarray(cam.center) + np.column_stack([rr * np.cos(ph), rr * np.sin(ph)])
        pairs.append((f, f + 1, p1, p2, ~out))
    return poses, pairs


def make_two_views(cam, rotation_deg, sigma, outlier_ratio, rng, n=300, baseline=TWO_VIEW_BASELINE):
    """One pair of general motion: R by rotation_deg about a random axis, t of length baseline in a random direction
    (X2 = R X1 + t); the inliers are points at depths of 2-8 m along rays spread evenly over the first view's field
    (area-uniform pixels) that the second view sees, the outliers a random point of the field in each view.
    Returns p1, p2 (n x 2 pixels, noisy), is_inlier, R, unit t."""
    axis = rng.normal(size=3)
    R = _rodrigues(math.radians(rotation_deg) * axis / np.linalg.norm(axis))
    t = rng.normal(size=3)
    t *= baseline / np.linalg.norm(t)
    centre = np.asarray(cam.center, float)

    def in_field(k):
        rr = (cam.radius - 1.0) * np.sqrt(rng.random(k))
        ph = rng.uniform(0, 2 * math.pi, k)
        return centre + np.column_stack([rr * np.cos(ph), rr * np.sin(ph)])

    n_in = n - int(round(outlier_ratio * n))
    u1s, u2s = [], []
    have = 0
    while have < n_in:
        u1 = in_field(4 * n)
        rays, ok1 = cam.pixelsToRays(u1, return_mask=True)
        X2 = (rng.uniform(2.0, 8.0, len(u1))[:, None] * rays) @ R.T + t
        u2, ok2 = cam.raysToPixels(X2, return_mask=True)
        ok = ok1.astype(bool) & ok2.astype(bool) & (np.linalg.norm(u2 - centre, axis=1) < cam.radius - 1.0)
        u1s.append(u1[ok])
        u2s.append(u2[ok])
        have += int(ok.sum())
    p1 = np.vstack(u1s)[:n_in]
    p2 = np.vstack(u2s)[:n_in]
    if sigma > 0:
        p1 = p1 + rng.normal(0.0, sigma, p1.shape)
        p2 = p2 + rng.normal(0.0, sigma, p2.shape)
    p1 = np.vstack([p1, in_field(n - n_in)])
    p2 = np.vstack([p2, in_field(n - n_in)])
    inl = np.r_[np.ones(n_in, bool), np.zeros(n - n_in, bool)]
    perm = rng.permutation(n)
    return p1[perm], p2[perm], inl[perm], R, t / baseline


def run_two_view_trial(cam, rotation_deg, sigma, ratio, seed, pairs, threshold):
    """One trial of the rotation sweep: the errors of every two-view method on `pairs` independent pairs."""
    rng = np.random.default_rng(seed)
    camera0 = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    res = {m: [] for m in TWO_VIEW_METHODS}
    secs = {m: 0.0 for m in TWO_VIEW_METHODS}
    for k in range(pairs):
        p1, p2, inl, Rt, tt = make_two_views(cam, rotation_deg, sigma, ratio, rng)
        for name, refine, fov_sigma, bundle in (("paper", False, 0.0, False), ("refined", True, 0.0, False),
                                                ("refined-fov-prior", True, FOV_PRIOR_SIGMA, False),
                                                ("gold-standard", True, 0.0, True)):
            q1, q2, qi = (p1[inl], p2[inl], inl[inl]) if bundle else (p1, p2, inl)
            t0 = time.perf_counter()
            e = two_view_errors(cam, camera0, q1, q2, qi, Rt, tt, threshold, seed + k, refine, bundle=bundle,
                                fov_sigma=fov_sigma)
            if bundle:  # given the true correspondences only: no inlier precision or recall to report
                e["precision"] = e["recall"] = float("nan")
            res[name].append(e)
            secs[name] += time.perf_counter() - t0
    return res, secs


def _rodrigues(w):
    th = float(np.linalg.norm(w))
    if th == 0:
        return np.eye(3)
    k = np.asarray(w, float) / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def _relative(poses, i, j):
    Ri, ti = poses[i]
    Rj, tj = poses[j]
    R = Rj @ Ri.T
    t = tj - R @ ti
    return R, t / np.linalg.norm(t)


def _ray_max(cam_est, cam_true):
    if cam_est is None:
        return float("nan")
    return float(np.max(C.ray_angle_profile(cam_est.theta, cam_true)[1]))


def two_view_errors(cam, camera0, p1, p2, inl, Rt, tt, threshold, seed, refine, bundle=False, fov_sigma=0.0,
                    fov_check=0.0):
    """findOmniEssential (+ recoverOmniPose) on one pair: ray / rot / tdir (deg), precision / recall (NaN on failure).
    bundle: then the two-view gold standard, bundleAdjustOmni of the two frames on the inliers (a scene point per
    correspondence, squared reprojection error in pixels, lens and pose free, no parallax cut); the precision and
    recall stay those of findOmniEssential's mask. fov_sigma: findOmniEssential's fovPriorSigma (camera0.fov the
    prior; the bundle adjustment gets the same prior); fov_check: its fovPriorCheck."""
    try:
        E, c, mask = cvomni.findOmniEssential(p1, p2, camera0, threshold=threshold, seed=seed, refine=refine,
                                              fovPriorSigma=fov_sigma, fovPriorCheck=fov_check)
        n, R, t, _ = cvomni.recoverOmniPose(E, p1, p2, c, mask)
        m = mask.astype(bool)
        if bundle:
            k = int(m.sum())
            frames = np.r_[np.zeros(k), np.ones(k)].astype(np.int32)
            tracks = np.r_[np.arange(k), np.arange(k)].astype(np.int32)
            res = cvomni.bundleAdjustOmni(frames, tracks, np.vstack([p1[m], p2[m]]), c, [np.eye(3), R],
                                          [np.zeros(3), np.ravel(t)], loss=cvomni.BA_LOSS_SQUARED,
                                          threshold=threshold, minTrackLength=2, minTriangulationAngle=0.0,
                                          fovPrior=camera0.fov, fovPriorSigma=fov_sigma)
            c, R, t = res.camera, res.R_cw[1], np.ravel(res.t_cw[1])  # frame 0 keeps the identity (the gauge)
            t = t / np.linalg.norm(t)
    except (ValueError, RuntimeError):
        return dict(ray=float("nan"), rot=float("nan"), tdir=float("nan"), precision=float("nan"),
                    recall=float("nan"))
    return dict(ray=_ray_max(c, cam), rot=C.rotation_error_deg(R, Rt), tdir=C.direction_error_deg(t, tt),
                precision=float((m & inl).sum() / max(m.sum(), 1)), recall=float((m & inl).sum() / max(inl.sum(), 1)))


def run_trial(cam, sigma, ratio, seed, frames, threshold, work: Path, build=None, step_deg=10.0):
    """One trial: errors of every method, each a dict of ray / rot / tdir (/ precision / recall); step_deg as in
    make_sequence."""
    poses, pairs = make_sequence(cam, frames, sigma, ratio, seed, step_deg=step_deg)
    camera0 = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    res = {m: [] for m in METHODS}
    secs = {m: 0.0 for m in METHODS}
    for k, (i, j, p1, p2, inl) in enumerate(pairs):
        Rt, tt = _relative(poses, i, j)
        for name, refine, sigma in (("paper", False, 0.0), ("refined", True, 0.0),
                                    ("refined-fov-prior", True, FOV_PRIOR_SIGMA)):
            t0 = time.perf_counter()
            res[name].append(two_view_errors(cam, camera0, p1, p2, inl, Rt, tt, threshold, seed + k, refine,
                                             fov_sigma=sigma))
            secs[name] += time.perf_counter() - t0
    lst = C.write_pairs(work, [(i, j, p1, p2) for i, j, p1, p2, _ in pairs])
    t0 = time.perf_counter()
    tool = C.run_sequence_tool(lst, camera0, work / "sequence.json", approaches=(3,), ba_from=3,
                               threshold=threshold, seed=seed, refine=True, oracle=cam, build=build)
    secs["many-view"] = tool["bundle_adjustment"].get("seconds", float("nan"))
    secs["oracle"] = sum(o.get("seconds", 0.0) for o in tool["oracle"])
    ba = tool["bundle_adjustment"]
    if ba["ok"]:
        bc = C.camera_from_json(ba["camera"])
        Rs = [np.array(p["R_cw"]) for p in ba["poses"]]
        ts = [np.array(p["t_cw"]) for p in ba["poses"]]
        ray = _ray_max(bc, cam)
        for i, j, *_ in pairs:
            Rt, tt = _relative(poses, i, j)
            R = Rs[j] @ Rs[i].T
            t = ts[j] - R @ ts[i]
            res["many-view"].append(dict(ray=ray, rot=C.rotation_error_deg(R, Rt), tdir=C.direction_error_deg(t, tt)))
    else:
        res["many-view"].append(dict(ray=float("nan"), rot=float("nan"), tdir=float("nan")))
    # The maximum-likelihood floor: the same adjustment started from the true lens and poses (tracks of all matches,
    # the thresholds remove the outliers).
    t0 = time.perf_counter()
    try:
        p1s = [p[2] for p in pairs]
        p2s = [p[3] for p in pairs]
        fid, tid, pix = cvomni.buildTracks(p1s, p2s)
        ba_thr = max(3.0, 3.0 * threshold)
        bt = cvomni.bundleAdjustOmni(fid, tid, pix, cam, [P[0] for P in poses], [P[1] for P in poses],
                                     threshold=ba_thr, lossScale=threshold)
        ray = _ray_max(bt.camera, cam)
        for i, j, *_ in pairs:
            Rt, tt = _relative(poses, i, j)
            R = bt.R_cw[j] @ bt.R_cw[i].T
            t = bt.t_cw[j] - R @ bt.t_cw[i]
            res["many-view-from-truth"].append(dict(ray=ray, rot=C.rotation_error_deg(R, Rt),
                                                    tdir=C.direction_error_deg(t, tt)))
    except ValueError:
        res["many-view-from-truth"].append(dict(ray=float("nan"), rot=float("nan"), tdir=float("nan")))
    secs["many-view-from-truth"] = time.perf_counter() - t0
    oba = tool.get("oracle_bundle_adjustment", {"ok": False})
    secs["oracle-many-view"] = oba.get("seconds", float("nan"))
    if oba["ok"]:
        Rs = [np.array(p["R_cw"]) for p in oba["poses"]]
        ts = [np.array(p["t_cw"]) for p in oba["poses"]]
        for i, j, *_ in pairs:
            Rt, tt = _relative(poses, i, j)
            R = Rs[j] @ Rs[i].T
            t = ts[j] - R @ ts[i]
            res["oracle-many-view"].append(dict(ray=0.0, rot=C.rotation_error_deg(R, Rt),
                                                tdir=C.direction_error_deg(t, tt)))
    else:
        res["oracle-many-view"].append(dict(ray=0.0, rot=float("nan"), tdir=float("nan")))
    for (i, j, *_), o in zip(pairs, tool["oracle"]):
        Rt, tt = _relative(poses, i, j)
        if o["ok"]:
            res["oracle"].append(dict(ray=0.0, rot=C.rotation_error_deg(np.array(o["R"]), Rt),
                                      tdir=C.direction_error_deg(np.array(o["t"]), tt)))
        else:
            res["oracle"].append(dict(ray=0.0, rot=float("nan"), tdir=float("nan")))
    return res, secs


def trial_seed(k, sigma, ratio, seed=0):
    """The data seed of trial k of a setting (noise sigma px, outlier ratio)."""
    return seed + 1000 * k + int(100 * sigma) * 7 + int(100 * ratio) * 13


def run(out: Path, trials=5, frames=10, noise_levels=NOISE_LEVELS, outlier_ratios=OUTLIER_RATIOS,
        threshold=1.0, seed=0, build=None, log=print, rotations=ROTATIONS, two_view_pairs=TWO_VIEW_PAIRS):
    """The three sweeps; returns the rows [{sweep, noise, outliers, method, ray, rot, tdir, precision, recall}]
    (the rotation sweep's rows also have rotation, degrees; each of its trials has two_view_pairs pairs)."""
    cam = true_camera()
    settings = [("noise", s, NOISE_SWEEP_OUTLIERS) for s in noise_levels] + \
               [("outliers", OUTLIER_SWEEP_NOISE, r) for r in outlier_ratios]
    rows = []
    cache = {}
    for sweep, sigma, ratio in settings:
        key = (sigma, ratio)
        if key not in cache:
            log(f"  noise {sigma:g} px, outliers {100 * ratio:g} %: {trials} trial(s)")
            per = {m: [] for m in METHODS}
            secs = {m: 0.0 for m in METHODS}
            for k in range(trials):
                r, sc = run_trial(cam, sigma, ratio, trial_seed(k, sigma, ratio, seed), frames, max(threshold, 3.0 * sigma),
                                  out / "work" / f"n{sigma:g}_o{ratio:g}_t{k}", build)
                for m in METHODS:
                    # a trial's value is the median over its pairs; the reported value the median over trials
                    per[m].append({q: C.nanmedian([e.get(q) for e in r[m]])
                                   for q in ("ray", "rot", "tdir", "precision", "recall")})
                    secs[m] += sc[m]
            cache[key] = (per, secs)
        per, secs = cache[key]
        for m in METHODS:
            row = dict(sweep=sweep, noise=sigma, outliers=ratio, method=m, trials=trials,
                       seconds_per_trial=secs[m] / trials)
            for q in ("ray", "rot", "tdir", "precision", "recall"):
                row[q] = C.nanmedian([t[q] for t in per[m]])
            rows.append(row)
    sigma, ratio = TWO_VIEW_NOISE, TWO_VIEW_OUTLIERS
    for rot in rotations:
        log(f"  two views, rotation {rot:g} deg ({sigma:g} px, {100 * ratio:g} % outliers): {trials} trial(s)")
        per = {m: [] for m in TWO_VIEW_METHODS}
        secs = {m: 0.0 for m in TWO_VIEW_METHODS}
        for k in range(trials):
            r, sc = run_two_view_trial(cam, rot, sigma, ratio, trial_seed(k, sigma, ratio, seed) + int(rot) * 17,
                                       two_view_pairs, max(threshold, 3.0 * sigma))
            for m in TWO_VIEW_METHODS:
                per[m].append({q: C.nanmedian([e.get(q) for e in r[m]])
                               for q in ("ray", "rot", "tdir", "precision", "recall")})
                secs[m] += sc[m]
        for m in TWO_VIEW_METHODS:
            row = dict(sweep="rotation", noise=sigma, outliers=ratio, rotation=rot, method=m, trials=trials,
                       pairs_per_trial=two_view_pairs, seconds_per_trial=secs[m] / trials)
            for q in ("ray", "rot", "tdir", "precision", "recall"):
                row[q] = C.nanmedian([t[q] for t in per[m]])
            rows.append(row)
    return rows


def plot(rows, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 3, figsize=(11, 9))
    style = {"paper": ("tab:red", "o"), "refined": ("tab:green", "^"), "refined-fov-prior": ("tab:olive", "v"),
             "many-view": ("tab:purple", "s"),
             "many-view-from-truth": ("tab:pink", "D"), "oracle": ("0.4", "d"), "oracle-many-view": ("k", "*"),
             "gold-standard": ("tab:cyan", "P")}
    for r_, (sweep, xkey, xlabel) in enumerate((("noise", "noise", f"pixel noise sigma (px), "
                                                f"{100 * NOISE_SWEEP_OUTLIERS:g} % outliers"),
                                               ("outliers", "outliers", f"outlier ratio, "
                                                f"{OUTLIER_SWEEP_NOISE:g} px noise"),
                                               ("rotation", "rotation", f"two views: rotation (deg), "
                                                f"{TWO_VIEW_NOISE:g} px, {100 * TWO_VIEW_OUTLIERS:g} % outliers"))):
        for c_, (q, ylabel) in enumerate((("ray", "ray-angle error, max over field (deg)"),
                                          ("rot", "rotation error (deg)"), ("tdir", "translation direction (deg)"))):
            ax = axes[r_][c_]
            for m in (TWO_VIEW_METHODS if sweep == "rotation" else METHODS):
                if m.startswith("oracle") and q == "ray":
                    continue
                sel = [r for r in rows if r["sweep"] == sweep and r["method"] == m]
                x = [r[xkey] * (100 if xkey == "outliers" else 1) for r in sel]
                y = [max(r[q], 1e-6) if r[q] is not None and math.isfinite(r[q]) else np.nan for r in sel]
                ax.plot(x, y, marker=style[m][1], color=style[m][0], label=m)
            ax.set_yscale("log")
            ax.set_xlabel(xlabel.replace("outlier ratio", "outlier ratio (%)"), fontsize=8)
            ax.set_ylabel(ylabel, fontsize=8)
            ax.grid(True, which="both", alpha=0.3)
    axes[0][1].legend(fontsize=7)
    axes[2][1].legend(fontsize=7)
    fig.suptitle("cvomni: accuracy vs noise and outliers, and of two views vs rotation (183 deg, 300 points, "
                 "medians over trials)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path.name


def write_report(out: Path, rows, trials, frames, total, command) -> Path:
    two_view_pairs = next((r["pairs_per_trial"] for r in rows if r["sweep"] == "rotation"), 0)
    cam = true_camera()
    lines = ["# cvomni: accuracy vs noise and outliers", "",
             f"Command: `{command}`. Total time {total:.0f} s.", "",
             f"Synthetic: {cam.fov:g}-degree division lens (a = {cam.a:.4f}, b = {cam.b:.4f}, radius "
             f"{cam.radius:g} px), {frames} views moved like a hand-held camera: centres on a circle of radius "
             f"{CIRCLE_RADIUS:g} m, 10 degrees apart, looking outwards with pan, tilt and roll of up to 15 degrees "
             "(in an 8 x 3 x 8 m room of points), 300 correspondences per consecutive pair kept as a tracker "
             f"keeps its features; {trials} trial(s) per setting (fixed seeds), each the median over its "
             f"{frames - 1} pairs; the table gives the median over trials. Noise sweep at "
             f"{100 * NOISE_SWEEP_OUTLIERS:g} % outliers, outlier sweep at {OUTLIER_SWEEP_NOISE:g} px noise "
             "(both pass through the accuracy target's setting, 1 px and 30 %). Inlier threshold max(1 px, 3 sigma) "
             "for every method. Ray-angle error: max over the view "
             f"field; refined-fov-prior: refined with the field-of-view prior (fovPriorSigma={FOV_PRIOR_SIGMA:g} "
             "degree about the true view angle, as omni_calibrate's default --fov-sigma); many-view: bundle adjustment of the sequence (images only, no field-of-view prior); "
             "many-view-from-truth: the same adjustment started from the true lens and poses, the "
             "maximum-likelihood estimate these data allow (many-view at its level: the error is the data's, not "
             "the estimator's); oracle: the true lens and the essential "
             "matrix of its rays (findEssentialWithLens: the robust loop, then the pose refined on the inliers with "
             "the lens fixed); oracle-many-view: the bundle adjustment with the true lens held fixed.", "",
             f"Two views vs rotation: independent pairs of general motion at {TWO_VIEW_NOISE:g} px and "
             f"{100 * TWO_VIEW_OUTLIERS:g} % outliers, a rotation of the given angle about a random axis and a "
             f"translation of {TWO_VIEW_BASELINE:g} m in a random direction, 300 correspondences of points at depths "
             f"of 2-8 m spread evenly over the first view, {two_view_pairs} pairs per trial; gold-standard: the two-view "
             "bundle adjustment of the true correspondences alone (lens and pose free), the floor of two views of "
             "these data. The lens of one pair is observed through its rotation: the consecutive views of the "
             "sequence above turn by about 10 degrees.", ""]
    header = ["noise (px)", "outliers (%)", "method", "ray-angle (deg)", "rotation (deg)", "translation (deg)",
              "precision", "recall", "time / trial (s)"]
    titles = {"noise": "vs pixel noise", "outliers": "vs outlier ratio", "rotation": "two views vs rotation"}
    for sweep in ("noise", "outliers", "rotation"):
        lines += [f"## {titles[sweep]}", ""]
        table = []
        for r in rows:
            if r["sweep"] != sweep:
                continue
            table.append(([f"{r['rotation']:g}"] if sweep == "rotation" else []) +
                         [f"{r['noise']:g}", f"{100 * r['outliers']:g}", r["method"],
                          "—" if r["method"].startswith("oracle") else C.fmt(r["ray"]), C.fmt(r["rot"]), C.fmt(r["tdir"]),
                          C.fmt(r["precision"]), C.fmt(r["recall"]), C.fmt(r["seconds_per_trial"], 2)])
        lines += [C.md_table((["rotation (deg)"] if sweep == "rotation" else []) + header, table), ""]
    f = plot(rows, out / "accuracy_vs_noise_outliers.png")
    lines += [f"![{f}]({f})", ""]
    path = out / "noise_report.md"
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m cvomni.bench noise",
                                description="Accuracy vs pixel noise (0-2 px) and vs outlier ratio (0-60 %) on "
                                            "synthetic correspondences of a 183-degree lens, and of two views vs "
                                            "their rotation (5-40 degrees).")
    p.add_argument("--quick", action="store_true", help="2 trials, 6 views")
    p.add_argument("--tiny", action="store_true", help="1 trial, 4 views, two settings per sweep (smoke test)")
    p.add_argument("--trials", type=int, default=None, help="trials per setting (default 5)")
    p.add_argument("--out", default="bench_noise_out")
    p.add_argument("--build", default=None, help="build folder with bin/perf_sequence_accuracy")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    trials, frames = (1, 4) if args.tiny else (2, 6) if args.quick else (5, 10)
    if args.trials is not None:
        if args.trials < 1:
            p.error("--trials must be >= 1")
        trials = args.trials
    noise_levels = (0.0, 1.0) if args.tiny else NOISE_LEVELS
    ratios = (0.0, 0.30) if args.tiny else OUTLIER_RATIOS
    rotations = (5.0, 20.0) if args.tiny else ROTATIONS
    two_view_pairs = 3 if args.tiny else 10 if args.quick else TWO_VIEW_PAIRS
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        C.find_executable("perf_sequence_accuracy", args.build)
    except FileNotFoundError as e:
        print(f"cvomni.bench noise: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    rows = run(out, trials=trials, frames=frames, noise_levels=noise_levels, outlier_ratios=ratios,
               seed=args.seed, build=args.build, log=lambda m: print(m, file=sys.stderr, flush=True),
               rotations=rotations, two_view_pairs=two_view_pairs)
    total = time.perf_counter() - t0
    cmd = "python -m cvomni.bench noise " + " ".join(argv if argv is not None else sys.argv[2:])
    path = write_report(out, rows, trials, frames, total, cmd.strip())
    (out / "noise_summary.json").write_text(json.dumps(
        [{k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in r.items()} for r in rows],
        indent=1))
    print(f"cvomni.bench noise: report written to {path} ({total:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
