"""The whole chain from a folder of fisheye images to a calibrated camera, and its evaluation against ground truth.

``calibrate_folder`` runs the library's chain (``cvomni.calibrateImages``: images -> view field -> SIFT matches ->
the paper's sequence approach -> bundle adjustment), writes calib.json as ``omni_calibrate`` does, and returns it
parsed. The other functions compare a calibration with the ground truth written by ``omni_render``
(ground_truth.json): the rays of a "camera" object through the library's OmniCamera (``camera_of``), the motions in
plain numpy with the formulas of the contract:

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
import tempfile
import time
from pathlib import Path

import numpy as np

from . import _cvomni
from .folder_lock import FolderLock
from .tasks import atomic_write_bytes, check_output_target

__all__ = [
    "CalibrationError",
    "find_executable",
    "calibrate_folder",
    "load_json",
    "camera_of",
    "rays_of_pixels",
    "theta_of_radius",
    "ray_angle_errors",
    "rotation_angle_deg",
    "vector_angle_deg",
    "relative_motion",
    "pair_errors",
]


class CalibrationError(RuntimeError, ValueError):
    """A calibration that failed: bad input (a ValueError, as the library raises it) or images that do not
    calibrate (a RuntimeError, as calibrate_folder raised when it ran the command-line tool)."""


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


def _printer(quiet: bool, timeout: float | None):
    """The progress callable of calibrate_folder: omni_calibrate's lines on stderr unless quiet, and the timeout."""
    start = time.monotonic()

    def report(p):
        if timeout is not None and time.monotonic() - start > timeout:
            raise TimeoutError(f"calibrate_folder: the calibration took more than {timeout} s")
        if quiet:
            return
        if p.kind == _cvomni.CALIBRATE_WARNING:
            print(f"omni_calibrate: warning: {p.message}", file=sys.stderr)
        elif p.kind == _cvomni.CALIBRATE_ITEM:
            if p.line and (not p.timed or p.force or p.item in (1, p.count)):
                print(f"  {p.item}/{p.count if p.count > 0 else '?'} {p.message}", file=sys.stderr)
        else:
            print(f"omni_calibrate: {p.message}", file=sys.stderr)

    return report


def _write_undistorted(result, folder: Path) -> None:
    """omni_calibrate --undistort's views of every frame: a perspective view of 100 degrees along the axis (the
    short side square) and the whole sphere (2:1), PNG (EXR for float images)."""
    os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")
    try:
        import cv2
    except ImportError as e:
        raise ImportError("calibrate_folder(undistort=...) needs OpenCV's Python package (cv2) to read and write the "
                          "images; install opencv-python-headless, or run omni_calibrate --undistort") from e
    folder.mkdir(parents=True, exist_ok=True)
    w, h = result.imageSize
    s = min(w, h)
    views = (("perspective", _cvomni.PERSPECTIVE, (s, s), 100.0), ("equirect", _cvomni.EQUIRECTANGULAR, (2 * s, s), 0.0))
    for frame in result.frames:
        image = cv2.imread(frame.path, cv2.IMREAD_ANYDEPTH | cv2.IMREAD_ANYCOLOR)
        if image is None:
            raise CalibrationError(f"cannot read '{frame.path}'")
        for kind, mode, size, fov in views:
            out = _cvomni.undistortImage(image, result.camera, mode, size, fov=fov)
            ext = ".exr" if out.dtype in (np.float32, np.float64) else ".png"
            if out.dtype == np.float64:
                out = out.astype(np.float32)
            elif out.dtype not in (np.uint8, np.uint16, np.float32):
                out = out.astype(np.uint16)
            ok, data = cv2.imencode(ext, out)
            if not ok:
                raise CalibrationError(f"cannot encode the {kind} view of '{frame.path}'")
            atomic_write_bytes(folder / f"{Path(frame.path).stem}_{kind}{ext}", data.tobytes(), "undistort")


def calibrate_folder(images: str | os.PathLike, fov: float, out: str | os.PathLike, *, undistort=None,
                     approach: int = 3, bundle: bool = True, seed: int = 0, threshold: float | None = None,
                     max_features: int = 0, center=None, radius=None, fov_sigma: float = 1.0, fov_check: float = 3.0,
                     guided_matching: bool = True, root_sift: bool = True, rim_views: bool = False,
                     quiet: bool = True,
                     build=None, timeout: float | None = None) -> dict:
    """Calibrates a folder of images with ``cvomni.calibrateImages``, writes calib.json to ``out`` (as
    ``omni_calibrate`` writes it: the same numbers for the same options) and returns it parsed.

    Parameters are those of the command line (see ``omni_calibrate --help``; fov_sigma is --fov-sigma, fov_check
    --fov-check; threshold None, the default, is --threshold auto; guided_matching, root_sift and rim_views are
    --[no-]guided-matching, --[no-]root-sift and --[no-]rim-views; undistort a folder for the undistorted views,
    which needs cv2). quiet=False prints omni_calibrate's progress on stderr. build is not used (the calibration runs
    in this process); timeout (seconds) raises TimeoutError at the first progress report after it. Raises
    CalibrationError (a RuntimeError and a ValueError) with the library's message when the calibration fails; then
    nothing is written. ``out`` and the undistorted views replace regular files only (ValueError for a device, a FIFO,
    a folder or a dangling link), and the undistort folder is locked while it is written (FolderLockedError when
    another run holds it)."""
    if (center is None) != (radius is None):
        raise ValueError("center and radius go together (the view field given instead of detected)")
    view_field = {} if center is None else {"center": (float(center[0]), float(center[1])), "radius": float(radius)}
    check_output_target(out, "out")  # before the work, as omni_calibrate checks --out
    try:
        result = _cvomni.calibrateImages(
            os.fspath(images), float(fov), fovSigma=float(fov_sigma), fovCheck=float(fov_check),
            approach=int(approach), bundle=bool(bundle), seed=int(seed),
            threshold=None if threshold is None or threshold == 0 else float(threshold),
            maxFeatures=int(max_features), guidedMatching=bool(guided_matching), rootSift=bool(root_sift),
            rimViews=bool(rim_views), progress=_printer(quiet, timeout), **view_field)
    except ValueError as e:
        raise CalibrationError(str(e)) from e
    if undistort is not None:
        # the folder's lock, as omni_calibrate --undistort takes it: a second writer is refused
        with FolderLock(undistort, tool="calibrate_folder"):
            _write_undistorted(result, Path(undistort))
    text = result.json()
    atomic_write_bytes(out, text.encode("utf-8"), "out")
    return json.loads(text)


def camera_of(cam: dict) -> _cvomni.OmniCamera:
    """The OmniCamera of a "camera" object of calib.json or ground_truth.json (division: a, b, scale, center,
    radius, affine; other models: read as the file would be, by readCamera)."""
    if cam.get("model", "division") in ("division", "equidistant") and "a" in cam:
        c = _cvomni.OmniCamera.fromViewField(np.asarray(cam["center"], dtype=float).reshape(2),
                                             float(cam.get("radius", 1.0)), 180.0, float(cam.get("scale", 1000.0)))
        c.a, c.b = float(cam["a"]), float(cam["b"])
        if 0 < float(cam.get("fov_deg", 0)) < 360:
            c.fov = float(cam["fov_deg"])
        if "affine" in cam:
            c.affine = np.asarray(cam["affine"], dtype=float).reshape(2, 2)
        return c
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "camera.json"
        path.write_text(json.dumps({"camera": cam}), encoding="utf-8")
        return _cvomni.readCamera(str(path))


def theta_of_radius(cam: dict, r_px) -> np.ndarray:
    """theta (radians) at distances r_px (pixels, after the affine) from the centre (OmniCamera.theta)."""
    return camera_of(cam).theta(np.asarray(r_px, dtype=float))


def rays_of_pixels(cam: dict, pixels) -> np.ndarray:
    """Unit rays (N x 3) of pixels (N x 2) under a camera given as the "camera" object of calib.json or
    ground_truth.json (OmniCamera.pixelsToRays of camera_of(cam))."""
    return camera_of(cam).pixelsToRays(np.asarray(pixels, dtype=float).reshape(-1, 2))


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
