"""The paper's experiments (Micusik and Pajdla, CVPR 2003, section 5) on rendered sequences with ground truth.

For each experiment (turntable, side, forward, u-shape) and each source of correspondences (the renderer's exact
correspondences with pixel noise and outliers, and/or SIFT matches of the images), the estimates compared are:

- (1) a, b and E per pair from all correspondences (calibrateSequence, approach 1);
- (2) the median a, b of (1), then E per pair (approach 2);
- (3) 9-then-15-point RANSAC per pair, the median a, b, then E per pair robustly (approach 3, the paper's best);
- refined: findOmniEssential with the non-linear refinement per pair, median lens, its per-pair motions;
- bundle adjustment of the sequence started from (3) (bundleAdjustSequence), from the images alone and with
  omni_calibrate's default field-of-view prior (1 degree: forward motion leaves the lens unobservable from the
  epipolar geometry, the epipolar lines are the radial lines that every radial model keeps, and nearly so from
  the tracks);
- oracle: the true lens, the essential matrix from the rays (findEssentialWithLens), its motions;
- Fitzgibbon [6]: the one-parameter division model of a perspective camera (cvomni.fitzgibbon), per pair, the
  median lambda and focal length; it has no rays past 90 degrees.

Everything written to the report is computed here from the runs; nothing is typed in.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import time
from pathlib import Path

import numpy as np

import cvomni
import cvomni.render as crender
from cvomni import fitzgibbon as fz

from . import common as C

EXPERIMENTS = ("turntable", "side", "forward", "u-shape")


@dataclasses.dataclass
class Settings:
    width: int = 640
    spp: int = 2
    frames: dict = dataclasses.field(default_factory=lambda: {"turntable": 36, "side": 10, "forward": 10,
                                                              "u-shape": 15})
    steps: dict = dataclasses.field(default_factory=lambda: {"turntable": 10.0, "side": 0.15, "forward": 0.15,
                                                             "u-shape": 0.25})
    fov: float = 183.0
    b_r2: float = -0.10         # b R^2 of the rendered lens (R the view-field radius in model units)
    noise: float = 0.5          # pixel noise of the ground-truth correspondences
    outliers: float = 0.10      # outlier fraction of the ground-truth correspondences
    points: int = 400           # correspondences per pair from the renderer
    threshold: float = 1.0      # inlier threshold, pixels
    ls_fov_tolerance: float = 1.0  # fovTolerance of the least-squares approaches (1), (2) (the library's 0.25
                                   # rejects most of their noisy estimates)
    sources: tuple = ("gt", "images")
    fitzgibbon_prior_focal: bool = True  # Fitzgibbon's focal length from the fov prior (from F it is degenerate
                                         # for these motions: optical axes parallel or meeting)
    max_features: int = 2500    # SIFT keypoints per image for matchFeatures
    persp_size: int = 512       # side of the 120-degree perspective views (figure 12)
    fov_sigma: float = 1.0      # degrees: the field-of-view prior of the second bundle adjustment (as omni_calibrate
                                # --fov-sigma); 0: only the images-only one
    seed: int = 0


def quick_settings() -> Settings:
    return Settings(width=384, spp=1, frames={"turntable": 8, "side": 5, "forward": 5, "u-shape": 7},
                    points=300, max_features=1500, persp_size=320)


def tiny_settings() -> Settings:
    return Settings(width=384, spp=1, frames={"turntable": 4, "side": 3, "forward": 3, "u-shape": 4},
                    points=150, sources=("gt",), persp_size=160)


# ----------------------------------------------------------------------------------------------------- running


def _render_cached(folder: Path, exp: str, s: Settings, log=print, **kw):
    """The render of `exp` in `folder`, reused only when it was made with the same settings (a stamp file)."""
    settings = dict(exp=exp, width=s.width, spp=s.spp, frames=s.frames[exp], step=s.steps[exp], fov=s.fov,
                    b_r2=s.b_r2, noise=s.noise, outliers=s.outliers, points=s.points, seed=s.seed)
    settings.update(kw)
    stamp = json.dumps(settings, sort_keys=True)
    stamp_file = folder / "bench_settings.json"
    if (folder / "ground_truth.json").is_file() and stamp_file.is_file() and stamp_file.read_text() == stamp:
        return crender.load(folder)
    if folder.exists():
        import shutil
        shutil.rmtree(folder)
    log(f"  rendering {exp} ({kw.get('frames') or s.frames[exp]} frames, {kw.get('width') or s.width} px"
        f"{', ' + kw['model'] if 'model' in kw else ''})")
    seq = _render(folder, exp, s, **kw)
    stamp_file.write_text(stamp)
    return seq


def _render(folder: Path, exp: str, s: Settings, model="division", frames=None, fov=None, width=None, noise=True):
    radius = 0.48 * (width or s.width)
    b = s.b_r2 / (radius / 1000.0) ** 2
    kw = dict(motion=exp, frames=frames or s.frames[exp], step=s.steps[exp], width=width or s.width,
              model=model, spp=s.spp, seed=s.seed, points=s.points, fov=fov or s.fov, threads=0)
    if model in ("division", "equidistant"):
        kw.update(radius=radius, b=b)
    if noise:
        kw.update(match_noise=s.noise, outliers=s.outliers)
    if exp == "turntable":
        kw.update(turntable_radius=0.3)
    return crender.render(folder, **kw)


def _image_matches(seq, s: Settings):
    """SIFT matches of consecutive frames (cvomni.matchFeatures) with the view field detected in frame 0."""
    img0 = seq.image(0)
    center, radius = cvomni.detectViewField(img0)
    pairs = []
    t0 = time.perf_counter()
    prev = img0
    for k in range(1, len(seq)):
        img = seq.image(k)
        p1, p2 = cvomni.matchFeatures(prev, img, maxFeatures=s.max_features, center=center, radius=radius)
        pairs.append((k - 1, k, p1, p2))
        prev = img
    return (center, radius), pairs, time.perf_counter() - t0


def _estimate_pairs(pairs, camera0, s: Settings, refine: bool):
    """findOmniEssential + recoverOmniPose per pair: [(a, b, R, t, inliers, seconds) or None]."""
    out = []
    for k, (i, j, p1, p2) in enumerate(pairs):
        t0 = time.perf_counter()
        try:
            E, cam, mask = cvomni.findOmniEssential(p1, p2, camera0, threshold=s.threshold, seed=s.seed + k,
                                                    refine=refine)
            if E is None or np.asarray(E).size != 9:
                raise ValueError("no model")
            n, R, t, m = cvomni.recoverOmniPose(E, p1, p2, cam, mask)
            out.append(dict(a=cam.a, b=cam.b, R=np.asarray(R), t=np.asarray(t).ravel(), inliers=int(n),
                            seconds=time.perf_counter() - t0))
        except (ValueError, RuntimeError):
            out.append(None)
    return out


def _fitzgibbon_pairs(pairs, camera0, s: Settings):
    out = []
    for k, (i, j, p1, p2) in enumerate(pairs):
        t0 = time.perf_counter()
        try:
            r = fz.fitzgibbon_calibrate(p1, p2, camera0.center, camera0.radius, camera0.fov,
                                        threshold=s.threshold, seed=s.seed + k, max_iters=300,
                                        focal=fz.prior_focal(camera0.fov) if s.fitzgibbon_prior_focal else None)
            out.append(dict(lam=r.camera.lam, focal=r.camera.focal, R=r.R, t=r.t, inliers=int(r.mask.sum()),
                            usable=int(r.usable.sum()), seconds=time.perf_counter() - t0))
        except ValueError:
            out.append(None)
    return out


def _pair_errors(seq, pair_ij, estimates):
    """Per pair rotation, translation-direction and motion-direction errors (degrees) of [(R, t) or None]."""
    rows = []
    for (i, j), e in zip(pair_ij, estimates):
        if e is None:
            rows.append(dict(rot=float("nan"), tdir=float("nan"), mdir=float("nan")))
            continue
        R, t = seq.relative_pose(i, j)
        rows.append(dict(rot=C.rotation_error_deg(e[0], R), tdir=C.direction_error_deg(e[1], t),
                         mdir=C.direction_error_deg(C.motion_direction(*e), C.motion_direction(R, t))))
    return rows


def _trajectory(seq, R_cw, t_cw, posed=None):
    idx = [k for k in range(len(R_cw)) if posed is None or posed[k]]
    if len(idx) < 3:
        return None
    est = C.centres([R_cw[k] for k in idx], [t_cw[k] for k in idx])
    true = np.array([seq.center(k) for k in idx])
    al, rms, pct = C.align_trajectory(est, true)
    return dict(frames=idx, aligned=al, true=true, rms=rms, rms_pct=pct)


def _chain(pair_ij, estimates, n):
    """Chains unit-translation relative motions of consecutive pairs into world-to-camera poses (as
    chainRelativePoses does), for the estimates computed in Python."""
    R_cw = [np.eye(3)] + [None] * (n - 1)
    t_cw = [np.zeros(3)] + [None] * (n - 1)
    posed = [1] + [0] * (n - 1)
    for (i, j), e in zip(pair_ij, estimates):
        if e is None or not posed[i] or j != i + 1:
            continue
        R, t = e
        R_cw[j] = R @ R_cw[i]
        t_cw[j] = R @ t_cw[i] + np.asarray(t).ravel()
        posed[j] = 1
    R_cw = [r if r is not None else np.eye(3) for r in R_cw]
    t_cw = [t if t is not None else np.zeros(3) for t in t_cw]
    return R_cw, t_cw, posed


def _short_error(text: str) -> str:
    """The message of a cv::Exception without OpenCV's "OpenCV(x) file:line: error: (-n:kind)" frame."""
    text = " ".join(text.strip().split())
    text = re.sub(r"(in function '[^']*' > )?OpenCV\([^)]*\) \S+:\d+: error: \([^)]*\) ", "", text)
    text = re.sub(r" in function '[^']*'$", "", text)
    return text if len(text) <= 400 else text[:400].rsplit(" ", 1)[0] + " ..."


def _ba_method(seq, ij, ba: dict, name: str) -> dict:
    """A bundle adjustment entry of perf_sequence_accuracy as a method: its lens, the relative motions of its poses."""
    m = dict(name=name, ok=ba["ok"])
    if not ba["ok"]:
        m["error"] = _short_error(ba.get("error", ""))
        return m
    m["camera"] = C.camera_from_json(ba["camera"])
    Rs = [np.array(p["R_cw"]) for p in ba["poses"]]
    ts = [np.array(p["t_cw"]) for p in ba["poses"]]
    est = []
    for i, j in ij:
        R = Rs[j] @ Rs[i].T
        t = ts[j] - R @ ts[i]
        est.append((R, t / max(np.linalg.norm(t), 1e-300)))
    m["pairs"] = _pair_errors(seq, ij, est)
    m["trajectory"] = _trajectory(seq, Rs, ts)
    m["seconds"] = ba["seconds"]
    m["rms"] = (ba["initial_rms"], ba["final_rms"])
    m["valid_pairs"] = len(ij)
    return m


def run_experiment(exp: str, source: str, root: Path, s: Settings, build=None, log=print) -> dict:
    """Renders (once per experiment) and evaluates every approach on one source of correspondences."""
    rdir = root / "renders" / exp
    t0 = time.perf_counter()
    seq = _render_cached(rdir, exp, s, log=log)
    t_render = time.perf_counter() - t0
    truth = seq.true_camera()
    n = len(seq)
    ij = [(k, k + 1) for k in range(n - 1)]
    t_match = 0.0
    if source == "gt":
        camera0 = seq.view_field_camera()
        pairs = []
        for i, j in ij:
            c = seq.correspondences(i, j, noisy=True)
            pairs.append((i, j, c.points1, c.points2))
    else:
        (center, radius), pairs, t_match = _image_matches(seq, s)
        camera0 = cvomni.OmniCamera.fromViewField(center=tuple(center), radius=float(radius), fov=s.fov)
    work = root / "work" / f"{exp}_{source}"
    lst = C.write_pairs(work, pairs)
    log(f"  {exp}/{source}: {len(pairs)} pairs, median {int(np.median([len(p[2]) for p in pairs]))} "
        "correspondences; sequence approaches + bundle adjustment")
    t1 = time.perf_counter()
    tool = C.run_sequence_tool(lst, camera0, work / "sequence.json", threshold=s.threshold, seed=s.seed,
                               refine=False, oracle=truth, ls_fov_tolerance=s.ls_fov_tolerance,
                               fov_sigma=s.fov_sigma, build=build)
    t_tool = time.perf_counter() - t1
    t1 = time.perf_counter()
    refined = _estimate_pairs(pairs, camera0, s, refine=True)
    t_refined = time.perf_counter() - t1
    t1 = time.perf_counter()
    fitz = _fitzgibbon_pairs(pairs, camera0, s)
    t_fitz = time.perf_counter() - t1

    methods = {}
    # the paper's three approaches
    names = {1: "(1) per-pair a, b, E", 2: "(2) median a, b, then E", 3: "(3) 9+15 RANSAC, median a, b, E"}
    for entry in tool["approaches"]:
        key = f"approach{entry['approach']}"
        m = dict(name=names[entry["approach"]], ok=entry["ok"])
        if entry["ok"]:
            cam = C.camera_from_json(entry["camera"])
            m["camera"] = cam
            m["pair_ab"] = [(p["a"], p["b"]) if p["valid"] else (np.nan, np.nan) for p in entry["pairs"]]
            est = [(np.array(p["R"]), np.array(p["t"])) if p["valid"] else None for p in entry["pairs"]]
            m["pairs"] = _pair_errors(seq, ij, est)
            m["trajectory"] = _trajectory(seq, [np.array(p["R_cw"]) for p in entry["poses"]],
                                          [np.array(p["t_cw"]) for p in entry["poses"]],
                                          [p["posed"] for p in entry["poses"]])
            m["seconds"] = entry["seconds"]
            m["valid_pairs"] = sum(p["valid"] for p in entry["pairs"])
            if entry["approach"] == 1:  # every pair keeps its own lens: the ray errors of the pair lenses
                pair_cams = [C.with_lens(camera0, a, b) for a, b in m["pair_ab"] if np.isfinite(a)]
                m["pair_ray_max"] = [np.nanmax(C.ray_angle_profile(pc.theta, truth)[1]) for pc in pair_cams if pc]
        else:
            m["error"] = _short_error(entry["error"])
        methods[key] = m
    # refined, per pair
    m = dict(name="refined (LM per pair), median a, b", ok=any(r is not None for r in refined))
    if m["ok"]:
        ab = np.array([(r["a"], r["b"]) for r in refined if r is not None])
        m["camera"] = C.with_lens(camera0, np.median(ab[:, 0]), np.median(ab[:, 1]))
        m["pair_ab"] = [(r["a"], r["b"]) if r else (np.nan, np.nan) for r in refined]
        est = [(r["R"], r["t"]) if r else None for r in refined]
        m["pairs"] = _pair_errors(seq, ij, est)
        m["trajectory"] = _trajectory(seq, *_chain(ij, est, n))
        m["seconds"] = t_refined
        m["valid_pairs"] = int(sum(r is not None for r in refined))
    methods["refined"] = m
    # bundle adjustment, from the images alone and with the field-of-view prior (omni_calibrate's default)
    for key, entry, name in (("ba", "bundle_adjustment", "bundle adjustment (from (3))"),
                             ("ba_fov", "bundle_adjustment_fov",
                              f"bundle adjustment + {s.fov_sigma:g} deg fov prior")):
        if entry == "bundle_adjustment_fov" and not s.fov_sigma > 0:
            continue
        methods[key] = _ba_method(seq, ij, tool.get(entry, {"ok": False, "error": "not run"}), name)
    # oracle
    orc = tool.get("oracle", [])
    m = dict(name="oracle (true lens)", ok=any(o["ok"] for o in orc), camera=truth)
    est = [(np.array(o["R"]), np.array(o["t"])) if o["ok"] else None for o in orc]
    m["pairs"] = _pair_errors(seq, ij, est)
    m["trajectory"] = _trajectory(seq, *_chain(ij, est, n))
    m["seconds"] = sum(o.get("seconds", 0) for o in orc)
    m["valid_pairs"] = int(sum(o["ok"] for o in orc))
    methods["oracle"] = m
    # Fitzgibbon
    m = dict(name="Fitzgibbon [6] (division model, < 90 deg)", ok=any(f is not None for f in fitz))
    if m["ok"]:
        lf = np.array([(f["lam"], f["focal"]) for f in fitz if f is not None])
        m["fitz_camera"] = fz.DivisionCamera(lam=float(np.median(lf[:, 0])), focal=float(np.median(lf[:, 1])),
                                             center=tuple(camera0.center), radius=camera0.radius)
        est = [(f["R"], f["t"]) if f else None for f in fitz]
        m["pairs"] = _pair_errors(seq, ij, est)
        m["trajectory"] = _trajectory(seq, *_chain(ij, est, n))
        m["seconds"] = t_fitz
        m["valid_pairs"] = int(sum(f is not None for f in fitz))
        m["usable_fraction"] = float(np.median([f["usable"] / len(p[2]) for f, p in zip(fitz, pairs) if f]))
    methods["fitzgibbon"] = m

    # ray-angle profiles
    for key, m in methods.items():
        if not m.get("ok"):
            continue
        if key == "fitzgibbon":
            r, err = C.ray_angle_profile(m["fitz_camera"].theta, truth)
        elif m.get("camera") is not None:
            r, err = C.ray_angle_profile(m["camera"].theta, truth)
        else:
            continue
        m["ray_r"], m["ray_err"] = r, err
        m["ray_bins"] = C.binned_max(r, err, truth.radius)
    return dict(experiment=exp, source=source, seq=seq, truth=truth, camera0=camera0, methods=methods,
                pairs_n=[len(p[2]) for p in pairs], ij=ij,
                times=dict(render=t_render, match=t_match, sequence_tool=t_tool, refined=t_refined,
                           fitzgibbon=t_fitz))


def perspective_views(result: dict, root: Path, s: Settings, build=None) -> dict | None:
    """Figure 12: frame 0 undistorted to a 120-degree perspective view with our model (the bundle-adjusted
    camera, else approach (3)) and with Fitzgibbon's, next to a direct pinhole render of the same pose; the NCC
    of each view with the direct render over the pixels both have."""
    seq = result["seq"]
    exp = result["experiment"]
    m = result["methods"]
    ours = m["ba"].get("camera") if m["ba"].get("ok") else None
    ours_name = "bundle adjustment"
    if ours is None and m["approach3"].get("ok"):
        ours, ours_name = m["approach3"]["camera"], "approach (3)"
    if ours is None or not m["fitzgibbon"].get("ok"):
        return None
    size = s.persp_size
    ref_dir = root / "renders" / f"{exp}_pinhole120"
    ref = _render_cached(ref_dir, exp, s, log=lambda m: None, model="pinhole", frames=1, fov=120.0, width=size,
                         noise=False)
    ref_img = ref.image(0).astype(np.float64)
    img = seq.image(0)
    our_view = cvomni.undistortImage(img, ours, cvomni.UNDISTORT_PERSPECTIVE, (size, size), fov=120.0).astype(np.float64)
    true_view = cvomni.undistortImage(img, result["truth"], cvomni.UNDISTORT_PERSPECTIVE, (size, size),
                                      fov=120.0).astype(np.float64)
    # Fitzgibbon's: rays of the perspective view through the division model (front hemisphere only)
    K = cvomni.perspectiveCameraMatrix((size, size), 120.0)
    u, v = np.meshgrid(np.arange(size) + 0.5, np.arange(size) + 0.5)
    d = np.column_stack([(u.ravel() - K[0, 2]) / K[0, 0], (v.ravel() - K[1, 2]) / K[1, 1], np.ones(u.size)])
    px = m["fitzgibbon"]["fitz_camera"].raysToPixels(d)
    fz_view = _bilinear(img.astype(np.float64), px).reshape(size, size, -1)

    def ncc(a, b):
        ga, gb = a.mean(axis=2), b.mean(axis=2)
        sel = (ga > 0) & (gb > 0)
        if sel.sum() < 100:
            return float("nan"), 0.0
        x, y = ga[sel] - ga[sel].mean(), gb[sel] - gb[sel].mean()
        return float(x @ y / math.sqrt((x @ x) * (y @ y))), float(sel.mean())

    out = dict(ours_name=ours_name, size=size)
    for key, view in (("true", true_view), ("ours", our_view), ("fitzgibbon", fz_view)):
        out[key] = view.astype(np.uint8)
        out[f"ncc_{key}"], out[f"coverage_{key}"] = ncc(view, ref_img)
    out["reference"] = ref_img.astype(np.uint8)
    # Straight 3D edges (the room's twelve) through each model's undistortion: max deviation from a straight line
    K = np.asarray(K, dtype=float)
    models = {"true": result["truth"].pixelsToRays, "ours": ours.pixelsToRays,
              "fitzgibbon": m["fitzgibbon"]["fitz_camera"].pixelsToRays}
    out["lines"] = line_straightness(seq, 0, result["truth"], models, K, size)
    return out


def room_edges(seq):
    """The twelve edges of the room box of the render's ground truth, as (start, end) world points (metres)."""
    room = seq.ground_truth.get("scene", {}).get("room")
    if not room:
        return []
    xs, ys, zs = room["x"], room["y"], room["z"]
    corners = [np.array([x, y, z], dtype=float) for x in xs for y in ys for z in zs]
    edges = []
    for a in range(8):
        for b in range(a + 1, 8):
            if np.count_nonzero(corners[a] != corners[b]) == 1:  # differ in one coordinate: an edge
                edges.append((corners[a], corners[b]))
    return edges


def line_straightness(seq, frame, truth, models, K, size, samples=600, min_points=20):
    """Figure 12's "straight lines": every room edge is sampled, projected into fisheye frame `frame` by the true
    lens, and mapped to the perspective view (camera matrix K, size x size px, looking along the optical axis) by
    each model's pixel -> ray; the largest distance (px) of the mapped points from their total-least-squares line,
    per model: dict(max, median, edges, curves). The true lens maps them exactly straight (the check of the
    measure); a model that misrepresents the lens bends them."""
    R_cw, t_cw = seq.pose(frame)
    edges = room_edges(seq)
    out = {}
    for name, to_rays in models.items():
        devs, curves = [], []
        for A, B in edges:
            X = A[None, :] + np.linspace(0.0, 1.0, samples)[:, None] * (B - A)[None, :]
            Xc = X @ R_cw.T + t_cw
            px, ok = truth.raysToPixels(Xc, return_mask=True)
            ok = ok.astype(bool) & (np.linalg.norm(px - np.asarray(truth.center), axis=1) < truth.radius)
            if ok.sum() < min_points:
                continue
            d = np.asarray(to_rays(px[ok]), dtype=float)
            with np.errstate(invalid="ignore", divide="ignore"):
                fin = np.all(np.isfinite(d), axis=1) & (d[:, 2] > 1e-9)
                q = (d[fin] / d[fin, 2:3]) @ K.T
            q = q[:, :2]
            q = q[np.all((q >= 0) & (q <= size), axis=1)]
            if len(q) < min_points or np.ptp(q, axis=0).max() < 0.1 * size:
                continue
            c = q - q.mean(axis=0)
            normal = np.linalg.svd(c, full_matrices=False)[2][1]
            devs.append(float(np.max(np.abs(c @ normal))))
            curves.append(q)
        out[name] = dict(max=C.nanmax(devs), median=C.nanmedian(devs), edges=len(devs), curves=curves)
    return out


def _bilinear(img, px):
    h, w = img.shape[:2]
    x = px[:, 0] - 0.5
    y = px[:, 1] - 0.5
    ok = np.isfinite(x) & np.isfinite(y) & (x >= 0) & (y >= 0) & (x <= w - 1) & (y <= h - 1)
    out = np.zeros((px.shape[0], img.shape[2]))
    x0 = np.floor(x[ok]).astype(int)
    y0 = np.floor(y[ok]).astype(int)
    x1 = np.minimum(x0 + 1, w - 1)
    y1 = np.minimum(y0 + 1, h - 1)
    fx = (x[ok] - x0)[:, None]
    fy = (y[ok] - y0)[:, None]
    out[ok] = ((1 - fx) * (1 - fy) * img[y0, x0] + fx * (1 - fy) * img[y0, x1] + (1 - fx) * fy * img[y1, x0]
               + fx * fy * img[y1, x1])
    return out


def summary_numbers(result: dict) -> dict:
    """The per-method summary (JSON-friendly) of one experiment."""
    rows = {}
    for key, m in result["methods"].items():
        if not m.get("ok"):
            rows[key] = dict(name=m["name"], ok=False, error=m.get("error", ""))
            continue
        pr = m.get("pairs", [])
        cam = m.get("camera")
        row = dict(name=m["name"], ok=True, valid_pairs=m.get("valid_pairs"),
                   a=cam.a if cam is not None else None, b=cam.b if cam is not None else None,
                   rot_median=C.nanmedian([p["rot"] for p in pr]), rot_max=C.nanmax([p["rot"] for p in pr]),
                   tdir_median=C.nanmedian([p["tdir"] for p in pr]), tdir_max=C.nanmax([p["tdir"] for p in pr]),
                   mdir_median=C.nanmedian([p["mdir"] for p in pr]),
                   ray_max=C.nanmax(m["ray_err"]) if "ray_err" in m else None,
                   ray_median=C.nanmedian(m["ray_err"]) if "ray_err" in m else None,
                   # the part of the view field (r / R) where the model has rays (Fitzgibbon's may end inside it)
                   ray_coverage=(float(np.max(m["ray_r"][np.isfinite(m["ray_err"])]) / m["ray_r"][-1])
                                 if "ray_err" in m and np.any(np.isfinite(m["ray_err"])) else None),
                   ray_bins=m.get("ray_bins"),
                   traj_rms_pct=m["trajectory"]["rms_pct"] if m.get("trajectory") else None,
                   seconds=m.get("seconds"))
        if "fitz_camera" in m:
            row.update(lam=m["fitz_camera"].lam, focal=m["fitz_camera"].focal, usable=m.get("usable_fraction"))
        if "pair_ray_max" in m:
            row["pair_ray_max_median"] = C.nanmedian(m["pair_ray_max"])
        rows[key] = row
    return rows


def to_json(obj):
    if isinstance(obj, dict):
        return {k: to_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_json(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return to_json(obj.tolist())
    return obj


def dump_summary(path: Path, results: list, settings: Settings, views: dict | None = None):
    data = dict(settings=dataclasses.asdict(settings),
                experiments=[dict(experiment=r["experiment"], source=r["source"],
                                  truth=dict(a=r["truth"].a, b=r["truth"].b), pairs_n=r["pairs_n"],
                                  times=r["times"], methods=summary_numbers(r)) for r in results])
    # figure 12: NCC with the direct render and the straightness of the room's edges, per model
    data["perspective"] = {exp: dict(source=v.get("source"), ours=v["ours_name"],
                                     **{f"ncc_{k}": v[f"ncc_{k}"] for k in ("true", "ours", "fitzgibbon")},
                                     lines={k: dict(max=ln["max"], median=ln["median"], edges=ln["edges"])
                                            for k, ln in v.get("lines", {}).items()})
                           for exp, v in (views or {}).items()}
    path.write_text(json.dumps(to_json(data), indent=1))
