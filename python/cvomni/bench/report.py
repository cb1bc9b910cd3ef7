"""Plots (matplotlib, Agg) and the Markdown report of the paper's experiments."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import common as C  # noqa: E402
from .paper import summary_numbers  # noqa: E402

ORDER = ("approach1", "approach2", "approach3", "refined", "ba", "ba_fov", "oracle", "fitzgibbon")
STYLE = {"approach1": ("tab:blue", "x"), "approach2": ("tab:cyan", "+"), "approach3": ("tab:red", "o"),
         "refined": ("tab:green", "^"), "ba": ("tab:purple", "s"), "ba_fov": ("tab:pink", "D"), "oracle": ("0.4", "d"),
         "fitzgibbon": ("tab:orange", "v")}


def _keys(methods):
    """The methods of ORDER that an experiment has (the fov-prior adjustment is optional)."""
    return [k for k in ORDER if k in methods]


def _save(fig, path: Path):
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path.name


def plot_ab(res, path: Path):
    """Figure 7: (a, b) of every pair, per-pair least squares vs RANSAC vs refined, the medians, the truth."""
    fig, ax = plt.subplots(figsize=(5, 4))
    m = res["methods"]
    for key, label in (("approach1", "all correspondences (1)"), ("approach3", "9+15 RANSAC (3)"),
                       ("refined", "refined")):
        if m[key].get("ok") and m[key].get("pair_ab"):
            ab = np.array(m[key]["pair_ab"], dtype=float)
            c, mk = STYLE[key]
            ax.scatter(ab[:, 0], ab[:, 1], c=c, marker=mk, s=25, label=label)
            if m[key].get("camera") is not None:
                ax.scatter([m[key]["camera"].a], [m[key]["camera"].b], c=c, marker="*", s=150, edgecolors="k")
    ax.scatter([res["truth"].a], [res["truth"].b], c="k", marker="P", s=160, label="truth")
    ax.set_xlabel("a")
    ax.set_ylabel("b")
    ax.set_title(f"{res['experiment']} ({res['source']}): a, b per pair (stars: medians)")
    ax.legend(fontsize=7)
    return _save(fig, path)


def plot_trajectories(res, path: Path):
    """Figures 8 and 11: the chained trajectories (top view, x-z), aligned to the truth by a similarity."""
    m = res["methods"]
    keys = [k for k in ("approach1", "approach2", "approach3", "refined", "ba", "ba_fov", "fitzgibbon")
            if k in m and m[k].get("ok") and m[k].get("trajectory")]
    n = max(1, len(keys))
    fig, axes = plt.subplots(1, n, figsize=(2.6 * n, 2.9), squeeze=False)
    for ax, key in zip(axes[0], keys):
        tr = m[key]["trajectory"]
        ax.plot(tr["true"][:, 0], tr["true"][:, 2], "k-", lw=1, label="truth")
        ax.plot(tr["aligned"][:, 0], tr["aligned"][:, 2], "-", color=STYLE[key][0], marker=".", ms=4,
                label="estimate")
        ax.plot(tr["aligned"][0, 0], tr["aligned"][0, 2], "o", mfc="none", mec="r")
        ax.plot(tr["aligned"][-1, 0], tr["aligned"][-1, 2], "x", c="r")
        ax.set_title(f"{key}\nRMS {tr['rms_pct']:.1f} % of path", fontsize=8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.tick_params(labelsize=6)
    axes[0][0].legend(fontsize=6)
    fig.suptitle(f"{res['experiment']} ({res['source']}): trajectories, x-z (m)", fontsize=9)
    return _save(fig, path)


def plot_motion_direction(res, path: Path):
    """Figures 9b and 10b: angle between the true and estimated motion direction, per pair."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for key in _keys(res["methods"]):
        m = res["methods"][key]
        if m.get("ok") and m.get("pairs"):
            e = [p["mdir"] for p in m["pairs"]]
            c, mk = STYLE[key]
            ax.plot(range(len(e)), e, marker=mk, color=c, lw=0.8, ms=4, label=key)
    ax.set_yscale("log")
    ax.set_xlabel("pair")
    ax.set_ylabel("motion direction error (deg)")
    ax.set_title(f"{res['experiment']} ({res['source']}): per-pair motion direction error", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    return _save(fig, path)


def plot_theta(res, path: Path):
    """theta(r) of every estimate against the truth, and the ray-angle error over the view field."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.5))
    truth = res["truth"]
    r = np.linspace(0, truth.radius, 241)
    ax1.plot(r, np.degrees(truth.theta(r)), "k-", lw=2.5, label="truth")
    for key in _keys(res["methods"]):
        m = res["methods"][key]
        if not m.get("ok") or "ray_err" not in m or key == "oracle":
            continue
        th = m["fitz_camera"].theta(r) if key == "fitzgibbon" else m["camera"].theta(r)
        c, _ = STYLE[key]
        ax1.plot(r, np.degrees(th), color=c, lw=1, label=key)
        ax2.plot(m["ray_r"], np.maximum(m["ray_err"], 1e-6), color=c, lw=1, label=key)
    ax1.axhline(90, color="0.6", ls=":", lw=1)
    ax1.set_xlabel("r (px)")
    ax1.set_ylabel("theta (deg)")
    ax1.legend(fontsize=6)
    ax2.set_yscale("log")
    ax2.set_xlabel("r (px)")
    ax2.set_ylabel("ray-angle error (deg)")
    fig.suptitle(f"{res['experiment']} ({res['source']}): theta(r) and its error", fontsize=9)
    return _save(fig, path)


def plot_perspective(views, path: Path):
    """Figure 12: 120-degree perspective views: Fitzgibbon's model, ours, the true lens, a direct render."""
    fig, axes = plt.subplots(1, 4, figsize=(13, 4.0))
    items = (("fitzgibbon", "Fitzgibbon [6]"), ("ours", f"ours ({views['ours_name']})"), ("true", "true lens"),
             ("reference", "direct pinhole render"))
    for ax, (key, title) in zip(axes, items):
        ax.imshow(views[key])
        if key != "reference":
            title += f"\nNCC {views['ncc_' + key]:.3f}, {100 * views['coverage_' + key]:.0f} % covered"
            ln = views.get("lines", {}).get(key)
            if ln and ln["edges"]:
                for q in ln["curves"]:
                    ax.plot(q[:, 0] - 0.5, q[:, 1] - 0.5, "-", color="yellow", lw=0.8)
                title += f"\nroom edges off straight by <= {ln['max']:.2f} px"
        ax.set_title(title, fontsize=8)
        ax.axis("off")
    return _save(fig, path)


def write_report(out: Path, results: list, views: dict, settings, total_seconds: float, command: str) -> Path:
    """report.md and the PNG plots in out/."""
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# cvomni accuracy benchmark: the experiments of Micusik and Pajdla (CVPR 2003, section 5)", ""]
    lines += [f"Command: `{command}`. Total time {total_seconds:.0f} s.", ""]
    lines += ["Rendered with `omni_render` (room scene), "
              f"{settings.fov:g}-degree division lens with b R^2 = {settings.b_r2:g}, {settings.width} px images, "
              f"{settings.spp} spp. Sources: `gt` = the renderer's exact correspondences with "
              f"{settings.noise:g} px Gaussian noise and {100 * settings.outliers:g} % outliers; `images` = "
              "cvomni.matchFeatures (SIFT) on the rendered images, the view field from cvomni.detectViewField. "
              f"Inlier threshold {settings.threshold:g} px. Approaches (1) and (2) (the least-squares QEP over "
              "each pair's correspondences that pass the outlier pre-test: over gross outliers it is meaningless) run "
              f"with findOmniEssential's fovTolerance = {settings.ls_fov_tolerance:g} instead "
              "of the default 0.25, which rejects most of their noisy estimates.", ""]
    lines += ["Methods: (1), (2), (3) the paper's three approaches (calibrateSequence, the paper's estimate: "
              "no refinement); *refined* findOmniEssential with the non-linear refinement per pair, median lens; "
              "*ba* bundle adjustment from (3) (bundleAdjustSequence; it needs tracks of three views, which "
              "the images' matches form and the renderer's correspondences, drawn anew for every pair, do not)" +
              (f", from the images alone and with omni_calibrate's {settings.fov_sigma:g}-degree field-of-view "
               "prior (forward translation leaves a family of lenses with nearly the same reprojection error, "
               "so from the images alone the adjustment can settle on a wrong member of it; the prior picks "
               "the one with the stated field of view)"
               if settings.fov_sigma > 0 else "") + "; *oracle* the true lens and the essential "
              "matrix from its rays; *fitzgibbon* the one-parameter division model of a perspective camera "
              "(reference [6]) on the correspondences inside the prior's 90-degree radius, median lambda" +
              (", its focal length from the field-of-view prior (f = 1 / theta_m; estimating it from F is "
               "degenerate when the optical axes are parallel or meet, as in all four motions)"
               if settings.fitzgibbon_prior_focal else ", median focal length from F") + ". Rotation and translation-direction errors are per consecutive pair (median / max); "
              "the ray-angle error is |theta_est(r) - theta_true(r)| over the view field (\"r <= x R\": the part "
              "of it where the model has rays); trajectories are "
              "aligned to the truth by a similarity (RMS in % of the path length). An em dash: not available "
              "(a model with no ray there, or a failed method).", ""]
    for res in results:
        exp, src = res["experiment"], res["source"]
        tag = f"{exp}_{src}".replace("-", "")
        rows = summary_numbers(res)
        lines += [f"## {exp} — {src}", ""]
        lines += [f"{len(res['ij'])} consecutive pairs, {int(np.median(res['pairs_n']))} correspondences per pair "
                  f"(median). True lens a = {res['truth'].a:.4f}, b = {res['truth'].b:.4f}. Times: " +
                  ", ".join(f"{k} {v:.1f} s" for k, v in res["times"].items()) + ".", ""]
        header = ["method", "pairs ok", "a", "b", "ray err median (deg)", "ray err max (deg)", "rot median (deg)",
                  "rot max (deg)", "t-dir median (deg)", "t-dir max (deg)", "traj. RMS (%)", "time (s)"]
        table = []
        for key in _keys(rows):
            r = rows[key]
            if not r["ok"]:
                table.append([r["name"], "0"] + ["—"] * 10)
                continue
            a, b = (r.get("a"), r.get("b")) if key != "fitzgibbon" else (None, None)
            cov = r.get("ray_coverage")
            where = f" (r <= {cov:.2f} R)" if cov is not None and cov < 1 else ""
            table.append([r["name"], r["valid_pairs"], C.fmt(a, 4), C.fmt(b, 4), C.fmt(r["ray_median"]) + where,
                          C.fmt(r["ray_max"]) + where, C.fmt(r["rot_median"]), C.fmt(r["rot_max"]),
                          C.fmt(r["tdir_median"]), C.fmt(r["tdir_max"]), C.fmt(r["traj_rms_pct"], 2),
                          C.fmt(r["seconds"], 2)])
        lines += [C.md_table(header, table), ""]
        fails = [f"{rows[k]['name']}: {rows[k]['error']}" for k in _keys(rows) if not rows[k]["ok"]]
        if fails:
            lines += ["Failed: " + "; ".join(fails), ""]
        fzr = rows["fitzgibbon"]
        if fzr["ok"]:
            lines += [f"Fitzgibbon: median lambda = {fzr['lam']:.4f}, focal = {fzr['focal']:.4f} (radius units); "
                      f"{100 * fzr['usable']:.0f} % of the correspondences are inside the 90-degree radius and "
                      "usable.", ""]
        a1 = rows["approach1"]
        if a1["ok"] and a1.get("pair_ray_max_median") is not None:
            lines += [f"Approach (1) pair lenses: median over pairs of the max ray-angle error "
                      f"{C.fmt(a1['pair_ray_max_median'])} deg.", ""]
        lines += ["Largest ray-angle error (deg) by r / R:", ""]
        bins = C.RADIUS_BINS
        header = ["method"] + [f"{bins[k]:g}-{bins[k + 1]:g}" for k in range(len(bins) - 1)]
        table = [[rows[k]["name"]] + [C.fmt(x) for x in rows[k]["ray_bins"]] for k in _keys(rows)
                 if rows[k]["ok"] and rows[k].get("ray_bins") and k != "oracle"]
        lines += [C.md_table(header, table), ""]
        figs = [plot_ab(res, out / f"{tag}_ab.png"), plot_trajectories(res, out / f"{tag}_trajectory.png"),
                plot_motion_direction(res, out / f"{tag}_motion_direction.png"),
                plot_theta(res, out / f"{tag}_theta.png")]
        lines += [f"![{f}]({f})" for f in figs] + [""]
    if views:
        lines += ["## Perspective reprojection (figure 12)", ""]
        for exp, v in views.items():
            f = plot_perspective(v, out / f"{exp.replace('-', '')}_perspective120.png")
            lines += [f"Frame 0 of `{exp}` undistorted to a 120-degree perspective view ({v['size']} px) with "
                      f"Fitzgibbon's model and with ours ({v['ours_name']}), both calibrated from the "
                      f"`{v.get('source', 'gt')}` correspondences, against a direct pinhole render of the "
                      "same pose: NCC over the pixels both views cover "
                      f"(Fitzgibbon {C.fmt(v['ncc_fitzgibbon'])}, ours {C.fmt(v['ncc_ours'])}, true lens "
                      f"{C.fmt(v['ncc_true'])}).", ""]
            ln = v.get("lines")
            if ln:
                names = (("fitzgibbon", "Fitzgibbon [6]"), ("ours", f"ours ({v['ours_name']})"),
                         ("true", "true lens"))
                lines += ["Straight lines: the room's edges (straight in 3D) projected into the fisheye frame by "
                          "the true lens and mapped into the perspective view by each model (yellow in the "
                          "figure); the largest distance of a mapped edge from its fitted straight line (px of the "
                          f"{v['size']} px view; the true lens is the check of the measure):", "",
                          C.md_table(["model", "edges in view", "max deviation (px)", "median over edges (px)"],
                                     [[title, ln[k]["edges"], C.fmt(ln[k]["max"]), C.fmt(ln[k]["median"])]
                                      for k, title in names if k in ln]), ""]
            lines += [f"![{f}]({f})", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
