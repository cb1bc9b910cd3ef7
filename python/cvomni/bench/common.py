"""What both benchmarks share: error measures, the similarity alignment of trajectories, the C++ helper program
(perf_sequence_accuracy: the sequence approaches, the bundle adjustment and the oracle, which the Python
bindings do not expose yet), and small formatting helpers for the Markdown report."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np

import cvomni
from cvomni.calibrate import find_executable

# Bins of r / R over the view field for the ray-angle tables; the last one reaches the rim.
RADIUS_BINS = (0.0, 0.25, 0.5, 0.75, 0.9, 1.0)


def write_pairs(folder: Path, pairs) -> Path:
    """Writes every (i, j, points1, points2) as folder/%06d_%06d.txt and the list folder/pairs.txt."""
    folder.mkdir(parents=True, exist_ok=True)
    lines = []
    for i, j, p1, p2 in pairs:
        path = folder / f"{i:06d}_{j:06d}.txt"
        np.savetxt(path, np.column_stack([p1, p2]), fmt="%.10f")
        lines.append(f"{i} {j} {path}")
    lst = folder / "pairs.txt"
    lst.write_text("\n".join(lines) + "\n")
    return lst


def run_sequence_tool(pair_list: Path, camera0, out: Path, *, approaches=(1, 2, 3), ba_from=3, threshold=1.0,
                      seed=0, refine=False, oracle=None, ls_fov_tolerance=0.0, fov_sigma=0.0, build=None,
                      timeout=1800) -> dict:
    """Runs perf_sequence_accuracy sequence on the pair list and returns its JSON (see that program)."""
    cmd = [find_executable("perf_sequence_accuracy", build), "sequence", "--pairs", str(pair_list),
           "--camera0", ",".join(repr(float(x)) for x in (camera0.center[0], camera0.center[1], camera0.radius,
                                                          camera0.fov)),
           "--approaches", ",".join(str(a) for a in approaches), "--ba", str(int(ba_from or 0)),
           "--threshold", repr(float(threshold)), "--seed", str(int(seed)), "--refine", "1" if refine else "0",
           "--ls-fov-tolerance", repr(float(ls_fov_tolerance)), "--fov-sigma", repr(float(fov_sigma)),
           "--out", str(out)]
    if oracle is not None:
        cmd += ["--oracle", f"{oracle.a!r},{oracle.b!r}"]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"perf_sequence_accuracy failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
    with open(out, encoding="utf-8") as f:
        return json.load(f)


def camera_from_json(d: dict, scale=None):
    """An OmniCamera from the JSON camera of perf_sequence_accuracy (or None when its fields are not finite)."""
    vals = [d.get("a"), d.get("b"), d.get("radius"), d.get("fov_deg")]
    if any(v is None or not math.isfinite(v) for v in vals):
        return None
    try:
        return cvomni.OmniCamera(a=d["a"], b=d["b"], center=tuple(d["center"]), radius=d["radius"],
                                 fov=min(max(d["fov_deg"], 1e-3), 359.999), scale=scale or d.get("scale", 1000.0))
    except ValueError:
        return None


def with_lens(camera0, a, b):
    """camera0 (centre, radius, scale) with the lens (a, b); fov = the view angle at the radius. None if invalid."""
    try:
        c = cvomni.OmniCamera(a=float(a), b=float(b), center=camera0.center, radius=camera0.radius, fov=180.0,
                              scale=camera0.scale)
        c.fov = min(max(2 * math.degrees(float(c.theta(c.radius))), 1e-3), 359.999)
        c.validate()
        return c
    except (ValueError, TypeError):
        return None


def rotation_error_deg(R_est, R_true) -> float:
    c = (np.trace(np.asarray(R_est).T @ np.asarray(R_true)) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def direction_error_deg(v_est, v_true) -> float:
    a = np.asarray(v_est, dtype=float).ravel()
    b = np.asarray(v_true, dtype=float).ravel()
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0 or not (np.isfinite(na) and np.isfinite(nb)):
        return float("nan")
    return float(np.degrees(np.arccos(np.clip(a @ b / (na * nb), -1.0, 1.0))))


def motion_direction(R, t) -> np.ndarray:
    """Direction in which the optical centre moves, in the first camera's frame: C2 = -R' t."""
    return -np.asarray(R).T @ np.asarray(t, dtype=float).ravel()


def ray_angle_profile(theta_est, cam_true, samples=241):
    """(r_px, error_deg) over the view field: |theta_est(r) - theta_true(r)| for r in [0, R]; theta_est is a
    callable of r in pixels (NaN where it has no ray)."""
    r = np.linspace(0.0, cam_true.radius, samples)
    with np.errstate(invalid="ignore"):
        err = np.degrees(np.abs(np.asarray(theta_est(r), dtype=float) - np.asarray(cam_true.theta(r), dtype=float)))
    return r, err


def binned_max(r, err, radius, bins=RADIUS_BINS):
    """Largest error in each bin of r / radius; NaN when the model has no ray somewhere in the bin."""
    out = []
    x = r / radius
    for k in range(len(bins) - 1):
        sel = (x >= bins[k]) & ((x < bins[k + 1]) if k + 2 < len(bins) else (x <= bins[k + 1]))
        e = err[sel]
        out.append(float(np.max(e)) if e.size and np.all(np.isfinite(e)) else float("nan"))
    return out


def umeyama(src: np.ndarray, dst: np.ndarray, with_scale=True):
    """Similarity (s, R, t) minimising |dst - (s R src + t)|^2 (Umeyama 1991). src, dst: (N, 3)."""
    src = np.asarray(src, float)
    dst = np.asarray(dst, float)
    ms, md = src.mean(0), dst.mean(0)
    xs, xd = src - ms, dst - md
    C = xd.T @ xs / len(src)
    U, S, Vt = np.linalg.svd(C)
    D = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        D[2, 2] = -1
    R = U @ D @ Vt
    var = np.mean(np.sum(xs ** 2, 1))
    s = float(np.trace(np.diag(S) @ D) / var) if with_scale and var > 0 else 1.0
    t = md - s * R @ ms
    return s, R, t


def centres(R_cw, t_cw) -> np.ndarray:
    return np.array([-np.asarray(R).T @ np.asarray(t, float).ravel() for R, t in zip(R_cw, t_cw)])


def align_trajectory(est_c: np.ndarray, true_c: np.ndarray):
    """est_c aligned to true_c by a similarity; returns (aligned (N, 3), RMS error, RMS in % of the path length)."""
    s, R, t = umeyama(est_c, true_c)
    al = (s * (R @ est_c.T)).T + t
    rms = float(np.sqrt(np.mean(np.sum((al - true_c) ** 2, 1))))
    length = float(np.sum(np.linalg.norm(np.diff(true_c, axis=0), axis=1)))
    return al, rms, 100.0 * rms / length if length > 0 else float("nan")


def fmt(x, digits=3) -> str:
    """A number for a Markdown table: NaN/None as an em dash."""
    if x is None:
        return "—"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    x = float(x)
    if not math.isfinite(x):
        return "—"
    if x != 0 and (abs(x) < 10 ** -(digits - 1) or abs(x) >= 1e5):
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}f}"


def md_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(lines)


def nanmedian(v):
    v = np.asarray([x for x in v if x is not None], dtype=float)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else float("nan")


def nanmax(v):
    v = np.asarray([x for x in v if x is not None], dtype=float)
    v = v[np.isfinite(v)]
    return float(np.max(v)) if v.size else float("nan")
