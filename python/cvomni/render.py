"""Rendered fisheye sequences with exact ground truth, from Python: runs the ``omni_render`` program (the Embree
renderer of render/) and reads what it writes.

``render(out, ...)`` takes the command line's flags as keyword arguments and returns a ``Sequence``;
``load(out)`` opens a folder written earlier (a ``RigSequence`` for ``render(out, rig="ring4"|"dual"|FILE)``). A
``Sequence`` gives the ground truth (``ground_truth.json``),
the world-to-camera poses (X_cam = R_cw X_world + t_cw), the relative motion of a pair in the library's
convention (X_j = R X_i + t, |t| = 1), and the correspondences (``u1 v1 u2 v2 X Y Z``) as numpy arrays.

Example::

    import cvomni, cvomni.render
    seq = cvomni.render.render("out", frames=6, width=512, spp=2)
    c = seq.correspondences(0, 1)
    E, cam, mask = cvomni.findOmniEssential(c.points1, c.points2, seq.view_field_camera())

The program is found through ``$CVOMNI_RENDER`` (its path), else ``$CVOMNI_BUILD/bin``, else the ``bin``
folder of the build tree this package sits in (``<build>/python/cvomni`` -> ``<build>/bin``), else
``build/bin`` of the source tree, else the PATH.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sysconfig
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Optional, Sequence as _Seq

import numpy as np

__all__ = ["find_renderer", "render", "load", "Sequence", "RigSequence", "Correspondences"]


def find_renderer(executable: str | os.PathLike | None = None) -> str:
    """Path of ``omni_render``: ``executable`` or ``$CVOMNI_RENDER`` when given (an error if it is not an
    executable), else the build folders and the PATH; raises FileNotFoundError naming the places it looked."""
    explicit = [(executable, "executable"), (os.environ.get("CVOMNI_RENDER") or None, "$CVOMNI_RENDER")]
    for path, what in explicit:
        if path is not None:
            if Path(path).is_file() and os.access(path, os.X_OK):
                return str(path)
            raise FileNotFoundError(f"{what} = {path} is not an executable file")
    candidates = []
    if os.environ.get("CVOMNI_BUILD"):
        candidates.append(Path(os.environ["CVOMNI_BUILD"]) / "bin" / "omni_render")
    here = Path(__file__).resolve().parent
    candidates.append(here.parent.parent / "bin" / "omni_render")
    candidates.append(Path(sysconfig.get_path("scripts")) / "omni_render")  # pip install .
    candidates.append(here.parent.parent / "build" / "bin" / "omni_render")
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    found = shutil.which("omni_render")
    if found:
        return found
    raise FileNotFoundError("omni_render not found (looked in " + ", ".join(str(c) for c in candidates) +
                            " and PATH); build it with `make build` or set CVOMNI_RENDER")


def _vec(v, n: int, name: str) -> str:
    a = np.asarray(v, dtype=float).ravel()
    if a.size != n or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be {n} finite numbers (got {v!r})")
    return ",".join(repr(float(x)) for x in a)


def render(out: str | os.PathLike, *, scene: str = "room", motion: str = "turntable", frames: int = 36,
           step: Optional[float] = None, width: int = 1024, height: Optional[int] = None, model: str = "division",
           fov: Optional[float] = None, radius: Optional[float] = None, b: float = 0.0, center=None, spp: int = 2,
           seed: int = 0, points: int = 500, all_pairs: bool = False, match_noise: float = 0.0,
           outliers: float = 0.0, noise: Optional[float] = None, vignette: Optional[float] = None,
           glare: Optional[float] = None, jpeg: Optional[int] = None, affine=None, preset: Optional[str] = None,
           motion_blur: Optional[float] = None, rig: str | os.PathLike | None = None,
           axis: Optional[str] = None, turntable_radius: Optional[float] = None, turntable_center=None,
           start_angle: Optional[float] = None, start=None, heading: Optional[float] = None,
           scene_file: str | os.PathLike | None = None, texture_dir: str | os.PathLike | None = None,
           texture_cache: str | os.PathLike | None = None, markers: Iterable = (), threads: int = 0,
           quiet: bool = True, extra_args: _Seq[str] = (), executable=None,
           timeout: Optional[float] = None) -> "Sequence":
    """Renders a sequence into ``out`` with ``omni_render`` (flags as in ``omni_render --help``; ``None`` keeps the
    program's default) and returns it loaded. ``markers`` is a list of (x, y, z) or (x, y, z, radius).

    ``match_noise`` / ``outliers`` perturb the correspondences of correspondences_noisy/ (``--match-noise``,
    ``--outliers``). The photometric flags change the images only: ``noise`` the sensor-noise sigma in 8-bit
    levels (``--noise``), ``vignette`` S in [0, 1], ``glare``, ``jpeg`` the JPEG quality (images/*.jpg);
    ``motion_blur`` the exposure as a fraction of the frame step (``--motion-blur``).
    ``rig`` renders a rig (``--rig``: "ring4", "dual" or a rig file, render/README.md "Rigs") and returns a
    ``RigSequence``; ``fov`` None keeps the built-in rig's (220 or 200 degrees).
    ``affine`` is the 2x2 OmniCamera affine of an elliptic view field (4 numbers, row-major). ``preset="realistic"``
    is ``omni_render --preset realistic`` (room-photo, JPEG 85, vignetting, noise, a clipped 190-degree field);
    with it, ``height`` (None) and the other photometric keywords left None keep the preset's values.

    Raises ValueError with the program's message when it refuses the input (bad parameters, a missing file, an
    unwritable folder), RuntimeError when it fails otherwise."""
    cmd = [find_renderer(executable), "--out", str(out), "--scene", str(scene), "--motion", str(motion),
           "--frames", str(int(frames)), "--width", str(int(width)),
           "--model", str(model), "--b", repr(float(b)), "--spp", str(int(spp)), "--seed", str(int(seed)),
           "--points", str(int(points)), "--match-noise", repr(float(match_noise)),
           "--outliers", repr(float(outliers)), "--threads", str(int(threads))]
    if height is not None or preset is None:
        cmd += ["--height", str(int(height or width))]
    if preset is not None:
        cmd += ["--preset", str(preset)]
    if jpeg is not None:
        if isinstance(jpeg, bool) or not isinstance(jpeg, (int, np.integer)):
            raise TypeError(f"jpeg must be an int quality in 1..100 (got {jpeg!r})")
        cmd += ["--jpeg", str(int(jpeg))]
    if affine is not None:
        cmd += ["--affine", _vec(affine, 4, "affine")]
    opt = {"--step": step, "--fov": fov, "--radius": radius, "--axis": axis, "--turntable-radius": turntable_radius,
           "--start-angle": start_angle, "--heading": heading, "--scene-file": scene_file,
           "--texture-dir": texture_dir, "--texture-cache": texture_cache, "--noise": noise, "--rig": rig,
           "--vignette": vignette, "--glare": glare, "--motion-blur": motion_blur}
    for flag, value in opt.items():
        if value is not None:
            cmd += [flag, repr(float(value)) if isinstance(value, (int, float)) else os.fspath(value)]
    if center is not None:
        cmd += ["--center", _vec(center, 2, "center")]
    if turntable_center is not None:
        cmd += ["--turntable-center", _vec(turntable_center, 3, "turntable_center")]
    if start is not None:
        cmd += ["--start", _vec(start, 3, "start")]
    for m in markers:
        m = np.asarray(m, dtype=float).ravel()
        if m.size not in (3, 4):
            raise ValueError(f"a marker is (x, y, z) or (x, y, z, radius) (got {m.tolist()!r})")
        cmd += ["--marker", _vec(m, m.size, "marker")]
    if all_pairs:
        cmd.append("--all-pairs")
    if quiet:
        cmd.append("--quiet")
    cmd += [str(a) for a in extra_args]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.replace("\r", "\n").splitlines() if ln.strip()]
        msg = next((ln.split("error:", 1)[1].strip() for ln in reversed(lines) if "error:" in ln), None)
        if proc.returncode == 2 or proc.returncode == 105 or msg:
            # 2: omni_render refused the input; CLI11 uses its own codes for unparsable flags.
            raise ValueError(msg or "\n".join(lines[-3:]) or f"omni_render failed with code {proc.returncode}")
        raise RuntimeError(f"omni_render failed with code {proc.returncode}: " + "\n".join(lines[-5:]))
    return load(out)


@dataclass
class Correspondences:
    """Points of one pair: ``points1``, ``points2`` (N, 2) pixels, ``X`` (N, 3) world points; for the noisy
    files also ``inlier`` (N,) bool."""
    points1: np.ndarray
    points2: np.ndarray
    X: np.ndarray
    inlier: Optional[np.ndarray] = None

    def __len__(self) -> int:
        return len(self.points1)


class Sequence:
    """A rendered output folder (see architecture.md, "Files")."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        gt_path = self.root / "ground_truth.json"
        if not gt_path.is_file():
            raise ValueError(f"{gt_path} does not exist: not a complete omni_render output folder")
        with open(gt_path, encoding="utf-8") as f:
            self.ground_truth = json.load(f)

    @property
    def camera(self) -> dict:
        """The "camera" object: model, a, b, scale, center, radius, affine (fisheye), fov_deg, width, height."""
        return self.ground_truth["camera"]

    @property
    def frames(self) -> list:
        return self.ground_truth["frames"]

    def __len__(self) -> int:
        return len(self.frames)

    @property
    def pairs(self) -> list:
        """(i, j) of the pairs with correspondence files."""
        return [(p["i"], p["j"]) for p in self.ground_truth["pairs"]]

    def pose(self, k: int):
        """World-to-camera pose of frame k: (R_cw (3, 3), t_cw (3,)), X_cam = R_cw X_world + t_cw."""
        f = self.frames[k]
        return np.array(f["R_cw"], dtype=float), np.array(f["t_cw"], dtype=float)

    def center(self, k: int) -> np.ndarray:
        """Optical centre of frame k in the world."""
        R, t = self.pose(k)
        return -R.T @ t

    def relative_pose(self, i: int, j: int):
        """(R, t) with X_j = R X_i + t in the library's convention, t scaled to unit length (|t| = 1; t = 0 when
        the centres coincide)."""
        Ri, ti = self.pose(i)
        Rj, tj = self.pose(j)
        R = Rj @ Ri.T
        t = tj - R @ ti
        n = np.linalg.norm(t)
        return R, (t / n if n > 0 else t)

    def correspondences(self, i: int, j: int, noisy: bool = False) -> Correspondences:
        """The exact correspondences of pair (i, j), or with noisy=True those with pixel noise and outliers."""
        entry = next((p for p in self.ground_truth["pairs"] if p["i"] == i and p["j"] == j), None)
        if entry is None:
            raise ValueError(f"no correspondences for the pair ({i}, {j}); pairs: {self.pairs}")
        if noisy and "noisy_file" not in entry:
            raise ValueError("this sequence was rendered without --match-noise/--outliers")
        return _load_correspondences(self.root / entry["noisy_file" if noisy else "file"], noisy)

    def image_path(self, k: int) -> Path:
        return self.root / self.frames[k]["image"]

    def depth_path(self, k: int) -> Path:
        return self.root / self.frames[k]["depth"]

    def image(self, k: int) -> np.ndarray:
        """Frame k as an (H, W, 3) uint8 RGB array (needs Pillow, which matplotlib brings)."""
        from PIL import Image  # noqa: PLC0415 - optional dependency
        with Image.open(self.image_path(k)) as im:
            return np.asarray(im.convert("RGB")).copy()

    def view_field_camera(self):
        """The paper's starting camera for this sequence, cvomni.OmniCamera.fromViewField(center, radius, fov)
        (a0 = theta_m / R, b0 = 0): what findOmniEssential takes as camera0."""
        from . import OmniCamera  # noqa: PLC0415 - the compiled part of the package
        c = self.camera
        cam = OmniCamera.fromViewField(center=tuple(c["center"]), radius=c["radius"], fov=c["fov_deg"])
        if "affine" in c:
            cam.affine = np.array(c["affine"], dtype=float)
        return cam

    def true_camera(self):
        """The camera the sequence was rendered with, as a cvomni.OmniCamera (fisheye models only)."""
        from . import OmniCamera  # noqa: PLC0415
        c = self.camera
        if c["model"] not in ("division", "equidistant"):
            raise ValueError(f"the {c['model']} model is not an OmniCamera")
        cam = OmniCamera(a=c["a"], b=c["b"], center=tuple(c["center"]), radius=c["radius"], fov=c["fov_deg"],
                         scale=c["scale"])
        if "affine" in c:
            cam.affine = np.array(c["affine"], dtype=float)
        return cam


def _load_correspondences(path: Path, noisy: bool) -> Correspondences:
    cols = 8 if noisy else 7
    data = np.loadtxt(path, ndmin=2) if path.stat().st_size else np.zeros((0, cols))
    data = data.reshape(-1, cols)
    return Correspondences(points1=np.ascontiguousarray(data[:, 0:2]), points2=np.ascontiguousarray(data[:, 2:4]),
                           X=np.ascontiguousarray(data[:, 4:7]), inlier=data[:, 7].astype(bool) if noisy else None)


class RigSequence:
    """A rendered rig folder (``omni_render --rig``; render/README.md, "Rigs"): cameras with their lenses and
    extrinsics (X_cam = R_cr X_rig + t_cr, the first camera in name order is the rig frame), the rig's pose per frame
    (X_rig = R_rw X_world + t_rw), the masks of the rig body, and the correspondences between views
    (camera, frame)."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        gt_path = self.root / "ground_truth.json"
        if not gt_path.is_file():
            raise ValueError(f"{gt_path} does not exist: not a complete omni_render output folder")
        with open(gt_path, encoding="utf-8") as f:
            self.ground_truth = json.load(f)
        if "rig" not in self.ground_truth:
            raise ValueError(f"{gt_path} is not a rig's ground truth (no \"rig\"); use cvomni.render.Sequence")
        self._cams = {c["name"]: c for c in self.ground_truth["rig"]}

    @property
    def names(self) -> list:
        """The cameras' names, in name order (the first is the rig frame)."""
        return [c["name"] for c in self.ground_truth["rig"]]

    @property
    def frames(self) -> list:
        return self.ground_truth["frames"]

    def __len__(self) -> int:
        return len(self.frames)

    def _camera(self, name: str) -> dict:
        if name not in self._cams:
            raise ValueError(f"no camera {name!r} in the rig (cameras: {self.names})")
        return self._cams[name]

    def camera(self, name: str) -> dict:
        """The "camera" object of a camera (as the single-camera ground truth's)."""
        return self._camera(name)["camera"]

    def extrinsics(self, name: str):
        """(R_cr (3, 3), t_cr (3,)) of a camera: X_cam = R_cr X_rig + t_cr."""
        c = self._camera(name)
        return np.array(c["R_cr"], dtype=float), np.array(c["t_cr"], dtype=float)

    def rig_pose(self, k: int):
        """(R_rw, t_rw) of frame k: X_rig = R_rw X_world + t_rw."""
        f = self.frames[k]
        return np.array(f["R_rw"], dtype=float), np.array(f["t_rw"], dtype=float)

    def pose(self, name: str, k: int):
        """World-to-camera pose of a camera at frame k: (R_cw, t_cw) = (R_cr R_rw, R_cr t_rw + t_cr)."""
        R_cr, t_cr = self.extrinsics(name)
        R_rw, t_rw = self.rig_pose(k)
        return R_cr @ R_rw, R_cr @ t_rw + t_cr

    @property
    def pairs(self) -> list:
        """(camera_i, frame_i, camera_j, frame_j) of the pairs with correspondence files."""
        return [(p["camera_i"], p["frame_i"], p["camera_j"], p["frame_j"]) for p in self.ground_truth["pairs"]]

    def correspondences(self, camera_i: str, frame_i: int, camera_j: str, frame_j: int,
                        noisy: bool = False) -> Correspondences:
        """The correspondences between view (camera_i, frame_i) (points1) and view (camera_j, frame_j) (points2)."""
        key = (camera_i, frame_i, camera_j, frame_j)
        entry = next((p for p in self.ground_truth["pairs"]
                      if (p["camera_i"], p["frame_i"], p["camera_j"], p["frame_j"]) == key), None)
        if entry is None:
            raise ValueError(f"no correspondences for the views {key}; pairs: {self.pairs}")
        if noisy and "noisy_file" not in entry:
            raise ValueError("this rig was rendered without --match-noise/--outliers")
        return _load_correspondences(self.root / entry["noisy_file" if noisy else "file"], noisy)

    def image_path(self, name: str, k: int) -> Path:
        self._camera(name)
        return self.root / next(v["image"] for v in self.frames[k]["views"] if v["camera"] == name)

    def depth_path(self, name: str, k: int) -> Path:
        self._camera(name)
        return self.root / next(v["depth"] for v in self.frames[k]["views"] if v["camera"] == name)

    def mask_path(self, name: str) -> Path:
        return self.root / self._camera(name)["mask"]

    def mask(self, name: str) -> np.ndarray:
        """The camera's usable pixels, (H, W) bool (in the view field, not the rig body); needs Pillow."""
        from PIL import Image  # noqa: PLC0415 - optional dependency
        with Image.open(self.mask_path(name)) as im:
            return np.asarray(im.convert("L")) > 0

    def true_camera(self, name: str):
        """A camera's lens as a cvomni.OmniCamera: cvomni.readCamera(ground_truth.json, index=its place)."""
        from . import readCamera  # noqa: PLC0415 - the compiled part of the package
        self._camera(name)
        return readCamera(str(self.root / "ground_truth.json"), index=self.names.index(name))


def load(out: str | os.PathLike) -> "Sequence | RigSequence":
    """Opens a folder written by omni_render: a RigSequence for a rig, a Sequence otherwise."""
    gt = Path(out) / "ground_truth.json"
    if gt.is_file():
        with open(gt, encoding="utf-8") as f:
            if "rig" in json.load(f):
                return RigSequence(out)
    return Sequence(out)
