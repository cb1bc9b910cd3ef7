"""The whole chain from a folder of fisheye images to a calibrated camera, and its evaluation against ground truth.

``calibrate_folder`` runs the command-line tool ``omni_calibrate`` (images -> view field -> SIFT matches ->
the paper's sequence approach -> bundle adjustment -> calib.json) and returns the parsed calib.json. The other
functions compare a calibration with the ground truth written by ``omni_render`` (ground_truth.json), in plain
numpy with the formulas of the contract, independently of the C++ library:

- the division model theta = a r / (1 + b r^2), r = |A (u - c)| / scale, ray = (sin(theta) x / |x|, cos(theta));
- relative motion X_j = R X_i + t, |t| = 1, from world-to-camera poses X_cam = R_cw X_world + t_cw.

``python -m cvomni.calibrate ARGS`` runs ``omni_calibrate ARGS`` (``--help`` lists them).

Example::

    from cvomni.calibrate import calibrate_folder, load_json, ray_angle_errors, pair_errors
    calib = calibrate_folder("render/images", fov=183, out="calib.json")
    gt = load_json("render/ground_truth.json")
    err = ray_angle_errors(calib["camera"], gt["camera"])      # degrees, over the true view field
    print(np.median(err), err.max())
    for p in pair_errors(calib, gt):
        print(p["i"], p["j"], p["rotation_deg"], p["translation_deg"])
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np

__all__ = [
    "find_executable",
    "calibrate_folder",
    "load_json",
    "rays_of_pixels",
    "theta_of_radius",
    "ray_angle_errors",
    "rotation_angle_deg",
    "vector_angle_deg",
    "relative_motion",
    "pair_errors",
]


def find_executable(name: str, build: str | os.PathLike | None = None) -> str:
    """Path of a cvomni program (``omni_calibrate``, ``omni_render``, ``omni_convert``): ``<build>/bin/<name>`` when
    build is given, else ``$CVOMNI_BUILD/bin``, else the ``bin`` folder next to this package's build folder
    (``<build>/python``), else the commands folder of this Python environment (where ``pip install .`` puts them),
    else ``build/bin`` of the source tree, else the PATH. Raises FileNotFoundError naming the places it looked."""
    candidates = []
    if build is not None:
        candidates.append(Path(build) / "bin" / name)
    if os.environ.get("CVOMNI_BUILD"):
        candidates.append(Path(os.environ["CVOMNI_BUILD"]) / "bin" / name)
    here = Path(__file__).resolve().parent  # <build>/python/cvomni or <source>/python/cvomni
    candidates.append(here.parent.parent / "bin" / name)
    candidates.append(Path(sysconfig.get_path("scripts")) / name)
    candidates.append(here.parent.parent / "build" / "bin" / name)
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    found = shutil.which(name)
    if found:
        return found
    raise FileNotFoundError(f"{name} not found (looked in {', '.join(str(c) for c in candidates)} and PATH); "
                            f"build it with `make build` or pass build=")


def load_json(path: str | os.PathLike) -> dict:
    """Reads a JSON file (calib.json, ground_truth.json)."""
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def calibrate_folder(images: str | os.PathLike, fov: float, out: str | os.PathLike, *, undistort=None,
                     approach: int = 3, bundle: bool = True, seed: int = 0, threshold: float | None = None,
                     max_features: int = 0, center=None, radius=None, fov_sigma: float = 1.0, fov_check: float = 3.0,
                     guided_matching: bool = True, root_sift: bool = True, rim_views: bool = False,
                     quiet: bool = True,
                     build=None, timeout: float | None = None) -> dict:
    """Runs ``omni_calibrate`` on a folder of images and returns the parsed calib.json.

    Parameters are those of the command line (see ``omni_calibrate --help``; fov_sigma is --fov-sigma, fov_check
    --fov-check; threshold None, the default, is --threshold auto; guided_matching, root_sift and rim_views are
    --[no-]guided-matching, --[no-]root-sift and --[no-]rim-views). Raises RuntimeError with the tool's
    error message when it fails (the tool then writes nothing)."""
    cmd = [find_executable("omni_calibrate", build), "--images", str(images), "--fov", repr(float(fov)),
           "--out", str(out), "--approach", str(int(approach)), "--seed", str(int(seed)),
           "--threshold", "auto" if threshold is None or threshold == 0 else repr(float(threshold)),
           "--max-features", str(int(max_features)),
           "--fov-sigma", repr(float(fov_sigma)), "--fov-check", repr(float(fov_check))]
    cmd.append("--bundle" if bundle else "--no-bundle")
    cmd.append("--guided-matching" if guided_matching else "--no-guided-matching")
    cmd.append("--root-sift" if root_sift else "--no-root-sift")
    cmd.append("--rim-views" if rim_views else "--no-rim-views")
    if undistort is not None:
        cmd += ["--undistort", str(undistort)]
    if center is not None or radius is not None:
        if center is None or radius is None:
            raise ValueError("center and radius go together (the view field given instead of detected)")
        cmd += ["--center", repr(float(center[0])), repr(float(center[1])), "--radius", repr(float(radius))]
    if quiet:
        cmd.append("--quiet")
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"omni_calibrate failed (exit {proc.returncode}): {proc.stderr.strip()}")
    return load_json(out)


def _camera_fields(cam: dict):
    a, b = float(cam["a"]), float(cam["b"])
    scale = float(cam.get("scale", 1000.0))
    c = np.asarray(cam["center"], dtype=float).reshape(2)
    A = np.asarray(cam.get("affine", np.eye(2)), dtype=float).reshape(2, 2)
    return a, b, scale, c, A


def theta_of_radius(cam: dict, r_px) -> np.ndarray:
    """theta (radians) at distances r_px (pixels, after the affine) from the centre: a r / (1 + b r^2)."""
    a, b, scale, _, _ = _camera_fields(cam)
    r = np.asarray(r_px, dtype=float) / scale
    return a * r / (1.0 + b * r * r)


def rays_of_pixels(cam: dict, pixels) -> np.ndarray:
    """Unit rays (N x 3) of pixels (N x 2) under a camera given as the "camera" object of calib.json or
    ground_truth.json: x = A (u - c), theta = theta(|x|), ray = (sin(theta) x / |x|, cos(theta))."""
    _, _, _, c, A = _camera_fields(cam)
    x = (np.asarray(pixels, dtype=float).reshape(-1, 2) - c) @ A.T
    rpx = np.linalg.norm(x, axis=1)
    th = theta_of_radius(cam, rpx)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.where(rpx[:, None] > 0, x / rpx[:, None], 0.0)
    return np.column_stack([np.sin(th)[:, None] * d, np.cos(th)])


def ray_angle_errors(est: dict, true: dict, step: float = 4.0, image_size=None) -> np.ndarray:
    """Angles (degrees) between the estimated and the true ray of every pixel of a grid (spacing step px) inside
    the true view field |u - c| <= radius: the lens error over the view field, centre error included. With
    image_size (width, height), only the pixels inside the image too (a view field clipped by the sensor)."""
    c = np.asarray(true["center"], dtype=float)
    R = float(true["radius"])
    g = np.arange(-R, R + 1e-9, step)
    uu, vv = np.meshgrid(c[0] + g, c[1] + g)
    px = np.column_stack([uu.ravel(), vv.ravel()])
    px = px[np.linalg.norm(px - c, axis=1) <= R]
    if image_size is not None:
        w, h = float(image_size[0]), float(image_size[1])
        px = px[(px[:, 0] >= 0) & (px[:, 0] <= w) & (px[:, 1] >= 0) & (px[:, 1] <= h)]
    r1, r2 = rays_of_pixels(est, px), rays_of_pixels(true, px)
    return vector_angle_deg(r1, r2)


def vector_angle_deg(v1, v2) -> np.ndarray:
    """Angle in degrees between vectors (row-wise), robust near 0 and 180 degrees (atan2 of |cross| and dot)."""
    v1 = np.atleast_2d(np.asarray(v1, dtype=float))
    v2 = np.atleast_2d(np.asarray(v2, dtype=float))
    cross = np.linalg.norm(np.cross(v1, v2), axis=1)
    dot = np.sum(v1 * v2, axis=1)
    out = np.degrees(np.arctan2(cross, dot))
    return out if out.size > 1 else float(out[0])


def rotation_angle_deg(Ra, Rb) -> float:
    """The angle (degrees) of the rotation Ra Rb^T."""
    D = np.asarray(Ra, dtype=float) @ np.asarray(Rb, dtype=float).T
    return float(np.degrees(np.arccos(np.clip((np.trace(D) - 1.0) / 2.0, -1.0, 1.0))))


def relative_motion(R_cw_i, t_cw_i, R_cw_j, t_cw_j):
    """The motion X_j = R X_i + t from frame i to frame j, with t of unit length (zero stays zero)."""
    Ri, Rj = np.asarray(R_cw_i, dtype=float), np.asarray(R_cw_j, dtype=float)
    R = Rj @ Ri.T
    t = np.asarray(t_cw_j, dtype=float) - R @ np.asarray(t_cw_i, dtype=float)
    n = np.linalg.norm(t)
    return R, (t / n if n > 0 else t)


def pair_errors(calib: dict, gt: dict) -> list[dict]:
    """Per pair of calib.json: the true rotation angle, the rotation error (angle of R_est R_true^T) and the
    translation direction error (angle between t_est and t_true), in degrees."""
    frames = {int(f["index"]): f for f in gt["frames"]}
    out = []
    for p in calib["pairs"]:
        i, j = int(p["i"]), int(p["j"])
        Rt, tt = relative_motion(frames[i]["R_cw"], frames[i]["t_cw"], frames[j]["R_cw"], frames[j]["t_cw"])
        Re, te = np.asarray(p["R"], dtype=float), np.asarray(p["t"], dtype=float)
        out.append({"i": i, "j": j, "inliers": int(p["inliers"]),
                    "true_rotation_deg": rotation_angle_deg(Rt, np.eye(3)),
                    "rotation_deg": rotation_angle_deg(Re, Rt),
                    "translation_deg": float(vector_angle_deg(te, tt))})
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m cvomni.calibrate ARGS``: runs ``omni_calibrate ARGS`` (found as find_executable finds it) in
    this process's place and returns its exit code; 2 with a message when the program is not found."""
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        exe = find_executable("omni_calibrate")
    except FileNotFoundError as e:
        print(f"python -m cvomni.calibrate: {e}", file=sys.stderr)
        return 2
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        return subprocess.call([exe, *args])
    except KeyboardInterrupt:  # the program got the same SIGINT and cleans up after itself
        return 130


if __name__ == "__main__":
    sys.exit(main())
