"""Rendered datasets over a grid, as a Dask task graph: ``python -m cvomni.dataset``.

The grid is the product of scenes, motions, lenses (model, field of view, b) and seeds; each task renders one
sequence with ``cvomni.render.render`` (the ``omni_render`` program: images, depth, correspondences and the ground
truth of ``ground_truth.json``) and adds the optical flow between consecutive frames computed from the ground
truth (``flow/%06d_%06d.npy``, see ``flow_from_ground_truth``). Each sequence is rendered into a temporary folder
beside its final place and renamed to ``DIR/sequences/<scene>-<motion>-<hash>`` when complete (hash of its
parameters and of the code version), so a rerun renders only what is missing and a killed run resumes. At the
end every finished sequence of the grid is listed in ``DIR/index.csv`` (and ``index.parquet`` when pyarrow is
installed) and the first frame of each is shown in ``DIR/contact_sheet.png``.

    python -m cvomni.dataset --quick --workers 2 --out DIR
    python -m cvomni.dataset --motions turntable,forward --fov 183,200,220 --b=-0.1,0 --seeds 0-99 --frames 30 \\
        --width 1024 --scheduler tcp://host:8786 --out /shared/fisheye_set

Exit status: 0 when every task finished, 1 when some failed, 2 for bad arguments or a folder locked by another
run.
"""

from __future__ import annotations

import argparse
import functools
import io
import json
import math
import signal
import sys
import time
from pathlib import Path

__all__ = ["SCENES", "MOTIONS", "MODELS", "QUICK", "DEFAULT", "grid", "render_task", "flow_from_ground_truth",
           "make_tasks", "gather", "contact_sheet", "main"]

SCENES = ("room", "empty")
MOTIONS = ("turntable", "side", "forward", "u-shape")
MODELS = ("division", "equidistant")
INDEX_COLUMNS = ("key", "path", "scene", "motion", "model", "fov", "b", "seed", "frames", "width", "height", "spp",
                 "points", "flow", "a", "radius", "pairs", "seconds")
DEFAULT = dict(scenes=("room",), motions=MOTIONS, models=("division",), fov=(183.0, 200.0), b=(-0.1, 0.0),
               seeds=tuple(range(4)), frames=12, width=512, spp=2, points=500)
# --quick: 8 sequences of 4 frames at 160 px (about 1-2 s each).
QUICK = dict(scenes=("room",), motions=("turntable", "forward"), models=("division",), fov=(183.0, 200.0),
             b=(0.0,), seeds=(0, 1), frames=4, width=160, spp=1, points=200)
OCCLUSION_TOLERANCE = 0.03  # relative difference of the depths beyond which a point is hidden in the other frame


def grid(scenes, motions, models, fov, b, seeds, frames, width, spp, points, flow=True) -> list:
    """The parameters of every sequence (equidistant lenses only with b = 0), in a fixed order."""
    out = []
    for sc in scenes:
        for mo in motions:
            for md in models:
                for f in fov:
                    for bb in ((0.0,) if md == "equidistant" else b):
                        for s in seeds:
                            out.append(dict(scene=sc, motion=mo, model=md, fov=float(f), b=float(bb), seed=int(s),
                                            frames=int(frames), width=int(width), spp=int(spp), points=int(points),
                                            flow=bool(flow)))
    return out


def flow_from_ground_truth(camera, pose_i, pose_j, depth_i, depth_j=None):
    """The optical flow from frame i to frame j of a rendered sequence, from its ground truth: each pixel centre
    of frame i with a depth (distance along its ray) is lifted to the scene, moved into frame j's camera and
    projected. Returns an (H, W, 2) float32 array of u_j - u_i (pixels, (du, dv)), NaN where frame i sees no
    surface, where the point leaves frame j's view field and, when depth_j is given, where frame j sees another
    surface at that pixel (depths differing by more than OCCLUSION_TOLERANCE relative).

    camera: a cvomni.OmniCamera; pose_*: (R_cw, t_cw) with X_cam = R_cw X_world + t_cw."""
    import numpy as np  # noqa: PLC0415
    depth_i = np.asarray(depth_i, dtype=np.float64)
    if depth_i.ndim != 2:
        raise ValueError(f"depth_i must be an (H, W) array (got shape {depth_i.shape})")
    H, W = depth_i.shape
    flow = np.full((H, W, 2), np.nan, dtype=np.float32)
    vv, uu = np.nonzero(depth_i > 0)
    if uu.size == 0:
        return flow
    px = np.column_stack([uu + 0.5, vv + 0.5])
    rays, ok = camera.pixelsToRays(px, return_mask=True)
    ok = ok.astype(bool)
    rays = rays / np.linalg.norm(rays, axis=1, keepdims=True)
    Ri, ti = (np.asarray(x, dtype=np.float64) for x in pose_i)
    Rj, tj = (np.asarray(x, dtype=np.float64) for x in pose_j)
    Xi = rays * depth_i[vv, uu][:, None]
    Xw = (Xi - ti.ravel()) @ Ri          # R_i^T (X_i - t_i)
    Xj = Xw @ Rj.T + tj.ravel()
    pj, okj = camera.raysToPixels(Xj, return_mask=True)
    ok &= okj.astype(bool) & np.all(np.isfinite(pj), axis=1)
    ok &= np.linalg.norm(pj - np.asarray(camera.center, float), axis=1) <= camera.radius
    ok &= (pj[:, 0] >= 0) & (pj[:, 0] < W) & (pj[:, 1] >= 0) & (pj[:, 1] < H)
    if depth_j is not None:
        depth_j = np.asarray(depth_j, dtype=np.float64)
        cj = np.clip(np.floor(pj[:, 0]).astype(int), 0, W - 1)
        rj = np.clip(np.floor(pj[:, 1]).astype(int), 0, H - 1)
        dj = depth_j[rj, cj]
        dist = np.linalg.norm(Xj, axis=1)
        ok &= np.abs(dj - dist) <= OCCLUSION_TOLERANCE * dist
    flow[vv[ok], uu[ok]] = (pj[ok] - px[ok]).astype(np.float32)
    return flow


def render_task(params: dict, output: Path, threads: int = 1, executable=None) -> None:
    """One task: renders the sequence of ``params`` into ``output`` (a folder, created complete or not at all)
    with its flow, and ``output/sequence.json`` (the task's parameters, the render and flow times)."""
    import numpy as np  # noqa: PLC0415
    from . import render as R  # noqa: PLC0415
    from .exr import read_exr  # noqa: PLC0415
    from .tasks import atomic_folder  # noqa: PLC0415
    p = params
    with atomic_folder(output) as tmp:
        t0 = time.perf_counter()
        seq = R.render(tmp, scene=p["scene"], motion=p["motion"], frames=p["frames"], width=p["width"],
                       model=p["model"], fov=p["fov"], b=p["b"], spp=p["spp"], seed=p["seed"], points=p["points"],
                       threads=threads, executable=executable)
        t_render = time.perf_counter() - t0
        t0 = time.perf_counter()
        flows = []
        if p["flow"]:
            cam = seq.true_camera()
            (tmp / "flow").mkdir()
            depth = [read_exr(seq.depth_path(k)) for k in range(len(seq))]
            for k in range(len(seq) - 1):
                fl = flow_from_ground_truth(cam, seq.pose(k), seq.pose(k + 1), depth[k], depth[k + 1])
                name = f"flow/{k:06d}_{k + 1:06d}.npy"
                np.save(tmp / name, fl)
                flows.append({"i": k, "j": k + 1, "file": name,
                              "valid": float(np.mean(np.isfinite(fl[..., 0])))})
        meta = {"params": p, "render_seconds": t_render, "flow_seconds": time.perf_counter() - t0,
                "flow": flows,
                "flow_convention": "float32 (H, W, 2): (du, dv) from the pixel centre of frame i to its point in "
                                   "frame j; NaN where hidden, outside the view field or without a surface"}
        (tmp / "sequence.json").write_text(json.dumps(meta, indent=1) + "\n")


def version() -> str:
    from .tasks import code_version  # noqa: PLC0415
    from . import render  # noqa: PLC0415
    return code_version(render, render_task, flow_from_ground_truth, grid)


def make_tasks(params_list, out: Path, ver: str | None = None) -> list:
    from .tasks import Task, task_key  # noqa: PLC0415
    ver = ver or version()
    folder = Path(out) / "sequences"
    tasks = []
    for p in params_list:
        kind = f"{p['scene']}-{p['motion']}"
        tasks.append(Task(kind=kind, params=p, version=ver, output=folder / task_key(kind, p, ver)))
    return tasks


def gather(tasks, out: Path) -> list:
    """A row (INDEX_COLUMNS) per finished sequence of the grid."""
    rows = []
    for t in tasks:
        if not t.output.is_dir():
            continue
        meta = json.loads((t.output / "sequence.json").read_text())
        gt = json.loads((t.output / "ground_truth.json").read_text())
        cam = gt["camera"]
        row = dict(t.params, key=t.key, path=str(t.output.relative_to(out)), height=cam["height"], a=cam.get("a"),
                   radius=cam["radius"], pairs=len(gt.get("pairs", [])),
                   seconds=meta["render_seconds"] + meta["flow_seconds"])
        rows.append(row)
    return rows


def contact_sheet(rows, out: Path, limit: int = 48):
    """out/contact_sheet.png: the first frame of (up to ``limit``) sequences with their parameters."""
    if not rows:
        return None
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from PIL import Image  # noqa: PLC0415
    from .tasks import atomic_write_bytes  # noqa: PLC0415
    rows = rows[:limit]
    cols = min(6, len(rows))
    nr = math.ceil(len(rows) / cols)
    fig, axs = plt.subplots(nr, cols, figsize=(2.2 * cols, 2.4 * nr), squeeze=False)
    for ax in axs.ravel():
        ax.axis("off")
    for ax, r in zip(axs.ravel(), rows):
        with Image.open(Path(out) / r["path"] / "images" / "000000.png") as im:
            ax.imshow(im.convert("RGB"))
        ax.set_title(f"{r['motion']} {r['model'][:3]} {r['fov']:g} deg\nb {r['b']:g} seed {r['seed']}", fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    return atomic_write_bytes(Path(out) / "contact_sheet.png", buf.getvalue())


def _list(flag, choices):
    def parse(text):
        vals = tuple(x.strip() for x in text.split(",") if x.strip())
        bad = [v for v in vals if v not in choices]
        if not vals or bad or len(set(vals)) != len(vals):
            raise argparse.ArgumentTypeError(f"{flag} takes {', '.join(choices)} (comma-separated, once each; got "
                                             f"{text!r})")
        return vals
    return parse


def _seeds(text):
    out = []
    try:
        for part in text.split(","):
            part = part.strip()
            if not part:
                continue
            lo, sep, hi = part.partition("-")
            if sep:
                lo_i, hi_i = int(lo), int(hi)
                if hi_i < lo_i:
                    raise ValueError
                out.extend(range(lo_i, hi_i + 1))
            else:
                out.append(int(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seeds takes non-negative integers and ranges such as 0-9,20 "
                                         f"(got {text!r})") from None
    if not out or min(out) < 0 or len(set(out)) != len(out):
        raise argparse.ArgumentTypeError(f"--seeds takes distinct non-negative integers (got {text!r})")
    return tuple(out)


def parser() -> argparse.ArgumentParser:
    from .cluster import add_cluster_arguments  # noqa: PLC0415
    from .sweep import _float_list  # noqa: PLC0415
    def flags(d):
        return ", ".join(f"--{k} {','.join(str(x) for x in v) if isinstance(v, tuple) else v}" for k, v in d.items())
    p = argparse.ArgumentParser(prog="python -m cvomni.dataset", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Lists are comma-separated; the grid is their product. Defaults: " +
                                       flags(DEFAULT) + ".")
    p.add_argument("--out", default="dataset_out", help="output folder (default dataset_out)")
    p.add_argument("--quick", action="store_true",
                   help="a small grid (" + flags(QUICK) + "); flags given too override it")
    g = p.add_argument_group("the grid")
    g.add_argument("--scenes", type=_list("--scenes", SCENES), help=f"scenes: {', '.join(SCENES)}")
    g.add_argument("--motions", type=_list("--motions", MOTIONS), help=f"motions: {', '.join(MOTIONS)}")
    g.add_argument("--models", type=_list("--models", MODELS), help=f"lens models: {', '.join(MODELS)}")
    g.add_argument("--fov", type=_float_list("--fov"), metavar="LIST", help="fields of view (degrees)")
    g.add_argument("--b", type=_float_list("--b"), metavar="LIST",
                   help="division-model b (r in thousands of pixels, as omni_render --b); a list that starts with a "
                        "minus sign takes the = form: --b=-0.1,0")
    g.add_argument("--seeds", type=_seeds, metavar="LIST", help="scene seeds, e.g. 0-9 (one sequence each)")
    g.add_argument("--frames", type=int, metavar="N", help="frames per sequence (>= 2)")
    g.add_argument("--width", type=int, metavar="PX", help="image width and height (pixels)")
    g.add_argument("--spp", type=int, metavar="N", help="samples per pixel")
    g.add_argument("--points", type=int, metavar="N", help="correspondences per pair")
    g.add_argument("--no-flow", action="store_true", help="do not compute the optical flow")
    p.add_argument("--render-threads", type=int, default=None, metavar="N",
                   help="omni_render threads per task (default 1 on Dask workers, 0 = all cores when serial)")
    p.add_argument("--renderer", default=None, metavar="PATH", help="the omni_render program (default: found as "
                                                                    "cvomni.render.find_renderer says)")
    add_cluster_arguments(p)
    return p


def parse_args(argv=None):
    from .cluster import check_cluster_arguments, is_serial  # noqa: PLC0415
    p = parser()
    args = p.parse_args(argv)
    check_cluster_arguments(p, args)
    base = QUICK if args.quick else DEFAULT
    for k, v in base.items():
        if getattr(args, k) is None:
            setattr(args, k, v)
    if args.frames < 2:
        p.error(f"--frames must be >= 2 (got {args.frames})")
    if not 16 <= args.width <= 16384:
        p.error(f"--width must be in [16, 16384] pixels (got {args.width})")
    if args.spp < 1:
        p.error(f"--spp must be >= 1 (got {args.spp})")
    if args.points < 0:
        p.error(f"--points must be >= 0 (got {args.points})")
    bad = [f for f in args.fov if not 0 < f < 360]
    if bad:
        p.error(f"--fov values must be in (0, 360) degrees (got {', '.join(f'{v:g}' for v in bad)})")
    if args.render_threads is None:
        args.render_threads = 0 if is_serial(args) else 1
    if args.render_threads < 0:
        p.error(f"--render-threads must be >= 0 (got {args.render_threads})")
    if args.renderer is not None or not (args.scheduler or args.slurm):  # remote workers find their own
        from .render import find_renderer  # noqa: PLC0415
        try:
            find_renderer(args.renderer)
        except FileNotFoundError as e:
            p.error(f"--renderer: {e}")
    return p, args


def main(argv=None) -> int:
    from . import dataset as this  # the importable module (not __main__), so that the workers can load it
    from .cluster import open_client  # noqa: PLC0415
    from .folder_lock import FolderLock, FolderLockedError  # noqa: PLC0415
    from .sweep import write_tables  # noqa: PLC0415
    from .tasks import atomic_write_text, report, run_tasks  # noqa: PLC0415
    p, args = parse_args(argv)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        p.error(f"--out {out}: {e}")
    params = grid(args.scenes, args.motions, args.models, args.fov, args.b, args.seeds, args.frames, args.width,
                  args.spp, args.points, flow=not args.no_flow)
    lock = FolderLock(out, tool="dataset")
    try:
        lock.acquire()
    except FolderLockedError as e:
        print(f"cvomni.dataset: {e}", file=sys.stderr)
        return 2
    old = signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    try:
        ver = this.version()
        tasks = this.make_tasks(params, out, ver)
        atomic_write_text(out / "grid.json", json.dumps({"version": ver, "tasks": [
            dict(t.params, key=t.key) for t in tasks]}, indent=1) + "\n")
        fn = functools.partial(this.render_task, threads=args.render_threads, executable=args.renderer)
        with open_client(args, name="cvomni-dataset") as client:
            stats = run_tasks(tasks, fn, client=client, name="cvomni.dataset", retries=args.retries)
        rows = gather(tasks, out)
        written = write_tables(rows, out, "index", INDEX_COLUMNS)
        sheet = contact_sheet(rows, out)
        written += [sheet] if sheet else []
        return report("cvomni.dataset", stats, written, "sequence(s) rendered")
    finally:
        signal.signal(signal.SIGTERM, old)
        lock.release()


if __name__ == "__main__":
    sys.exit(main())
