"""Accuracy sweeps over a grid, as a Dask task graph: ``python -m cvomni.sweep``.

The grid is the product of the lens (b R^2 and the field of view, radius 480 px: the division lens of
``cvomni.bench noise``), the motion (two views: the rotation between them; sequences: the step along the circle
between consecutive views), the pixel noise, the outlier ratio and the trials. Each task is one trial of the
synthetic benchmarks of ``cvomni.bench.noise``, with their seeds (``trial_seed``), thresholds and methods:

- ``two-view``: ``run_two_view_trial``, ``--pairs`` independent pairs of general motion (methods paper, refined,
  refined-fov-prior, gold-standard);
- ``sequence``: ``run_trial``, a hand-held sequence of ``--frames`` views (the two-view methods per consecutive
  pair, the bundle adjustment of the sequence, its floor from the truth and the oracles; needs the C++ helper
  ``perf_sequence_accuracy`` of the build, found as ``--build`` / ``$CVOMNI_BUILD`` say).

A task's value of a method is the median over its pairs of the ray-angle error (max over the view field),
rotation and translation-direction errors (degrees) and the inlier precision / recall. Every task writes
``DIR/tasks/<kind>-<hash>.json`` atomically (hash of its parameters and of the code version), so a rerun with the
same or a larger grid computes only what is missing. At the end the finished tasks of the grid are gathered into
``DIR/results.csv`` (a row per task and method; also ``results.parquet`` when pyarrow is installed),
``DIR/summary.csv`` (medians over the trials) and the plots ``DIR/sweep_<kind>.png`` (each swept axis with the
others at the reference setting: b R^2 -0.1, 183 degrees, 20 degrees of rotation, 10 degrees of step, 1 px, 30 %).

    python -m cvomni.sweep --quick --workers 2 --out DIR
    python -m cvomni.sweep --noise 0,1,2 --outliers 0.3 --trials 20 --scheduler tcp://host:8786 --out DIR

Exit status: 0 when every task finished, 1 when some failed (the others are gathered), 2 for bad arguments or a
folder locked by another run.
"""

from __future__ import annotations

import argparse
import csv
import functools
import io
import json
import math
import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["KINDS", "QUICK", "DEFAULT", "REFERENCE", "grid", "trial", "make_tasks", "gather", "summarize",
           "write_tables", "plot", "main"]

KINDS = ("two-view", "sequence")
RADIUS = 480.0  # px: the lens of cvomni.bench noise
AXES = ("b_r2", "fov", "rotation", "step", "noise", "outliers")
FLAGS = {"b_r2": "--b-r2", "fov": "--fov", "rotation": "--rotation", "step": "--step", "noise": "--noise",
         "outliers": "--outliers"}
REFERENCE = dict(b_r2=-0.10, fov=183.0, rotation=20.0, step=10.0, noise=1.0, outliers=0.30)
METRICS = ("ray", "rot", "tdir", "precision", "recall")
COLUMNS = ("kind", "b_r2", "fov", "rotation", "step", "noise", "outliers", "trial", "seed", "pairs", "frames",
           "method", "ray", "rot", "tdir", "precision", "recall", "seconds", "key")
# The full grid (python -m cvomni.sweep): the benchmark's levels times three lenses and two fields of view.
DEFAULT = dict(kinds=KINDS, b_r2=(-0.3, -0.1, 0.0), fov=(183.0, 200.0), rotation=(5.0, 10.0, 20.0, 40.0),
               step=(10.0,), noise=(0.0, 0.5, 1.0, 1.5, 2.0), outliers=(0.0, 0.15, 0.30, 0.45, 0.60), trials=5,
               pairs=40, frames=10)
# --quick: 144 tasks of 0.5-1.5 s each (96 two-view, 48 sequence trials: a few minutes on 2 workers).
QUICK = dict(kinds=KINDS, b_r2=(-0.1, 0.0), fov=(183.0,), rotation=(5.0, 20.0), step=(10.0,),
             noise=(0.5, 1.0, 2.0), outliers=(0.0, 0.30), trials=4, pairs=10, frames=6)


def _bench():
    from .bench import noise  # noqa: PLC0415 - numpy and the compiled part, loaded when a task runs
    return noise


def grid(kinds, b_r2, fov, rotation, step, noise, outliers, trials, pairs, frames, seed=0) -> list:
    """The parameters of every task (dicts of JSON values), in a fixed order."""
    out = []
    for kind in kinds:
        motions = [("rotation", r) for r in rotation] if kind == "two-view" else [("step", s) for s in step]
        for b in b_r2:
            for f in fov:
                for mname, m in motions:
                    for s in noise:
                        for o in outliers:
                            for k in range(trials):
                                p = dict(kind=kind, b_r2=float(b), fov=float(f), noise=float(s), outliers=float(o),
                                         trial=k, seed=int(seed))
                                p[mname] = float(m)
                                if kind == "two-view":
                                    p["pairs"] = int(pairs)
                                else:
                                    p["frames"] = int(frames)
                                out.append(p)
    return out


def trial_seed(p: dict) -> int:
    """The data seed of a task: that of cvomni.bench noise for the same setting and trial."""
    N = _bench()
    s = N.trial_seed(p["trial"], p["noise"], p["outliers"], p["seed"])
    return s + int(p["rotation"]) * 17 if p["kind"] == "two-view" else s


def trial(params: dict, output: Path, build=None) -> None:
    """One task: one trial of the benchmark with these parameters; writes ``output`` (JSON) atomically."""
    from .bench import common as C  # noqa: PLC0415
    from .tasks import atomic_write_text  # noqa: PLC0415
    N = _bench()
    p = params
    cam = N.true_camera(fov=p["fov"], radius=RADIUS, b_r2=p["b_r2"])
    threshold = max(1.0, 3.0 * p["noise"])
    seed = trial_seed(p)
    t0 = time.perf_counter()
    if p["kind"] == "two-view":
        res, secs = N.run_two_view_trial(cam, p["rotation"], p["noise"], p["outliers"], seed, p["pairs"], threshold)
        methods = N.TWO_VIEW_METHODS
    elif p["kind"] == "sequence":
        work = Path(tempfile.mkdtemp(prefix=f".{output.stem}.", suffix=".work", dir=output.parent))
        try:
            res, secs = N.run_trial(cam, p["noise"], p["outliers"], seed, p["frames"], threshold, work, build,
                                    step_deg=p["step"])
        finally:
            shutil.rmtree(work, ignore_errors=True)
        methods = N.METHODS
    else:
        raise ValueError(f"unknown task kind {p['kind']!r} (one of {', '.join(KINDS)})")
    rows = []
    for m in methods:
        row = {"method": m, "seconds": secs.get(m, float("nan"))}
        for q in METRICS:
            row[q] = C.nanmedian([e.get(q) for e in res[m]])
        rows.append(row)
    doc = {"params": p, "seed": seed, "rows": [{k: _json_num(v) for k, v in r.items()} for r in rows],
           "seconds": time.perf_counter() - t0}
    atomic_write_text(output, json.dumps(doc, indent=1) + "\n")


def _json_num(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


def version() -> str:
    """The code version in the task names: the package version and the source of the trial code."""
    from .bench import common, noise  # noqa: PLC0415
    from .tasks import code_version  # noqa: PLC0415
    return code_version(noise, common, trial, trial_seed, grid)


def make_tasks(params_list, out: Path, ver: str | None = None) -> list:
    from .tasks import Task, task_key  # noqa: PLC0415
    ver = ver or version()
    folder = Path(out) / "tasks"
    tasks = []
    for p in params_list:
        key = task_key(p["kind"], p, ver)
        tasks.append(Task(kind=p["kind"], params=p, version=ver, output=folder / f"{key}.json"))
    return tasks


def gather(tasks) -> list:
    """The rows (COLUMNS) of every finished task, in the order of the tasks."""
    rows = []
    for t in tasks:
        if not t.output.exists():
            continue
        try:
            with open(t.output, encoding="utf-8") as f:
                doc = json.load(f)
        except ValueError as e:
            raise ValueError(f"{t.output} is not a task output ({e}): delete it and run again") from None
        p = doc["params"]
        for r in doc["rows"]:
            row = {c: p.get(c) for c in COLUMNS}
            row.update(seed=doc["seed"], key=t.key)
            for q in METRICS + ("seconds",):
                v = r.get(q)
                row[q] = float("nan") if v is None else v
            row["method"] = r["method"]
            rows.append(row)
    return rows


def summarize(rows) -> list:
    """Medians over the trials of each setting and method (NaN values left out), with the number of trials."""
    import numpy as np  # noqa: PLC0415
    groups = {}
    setting = ("kind",) + AXES + ("pairs", "frames", "method")
    for r in rows:
        groups.setdefault(tuple(r[c] for c in setting), []).append(r)
    out = []
    for key, rs in groups.items():
        row = dict(zip(setting, key))
        row["trials"] = len(rs)
        for q in METRICS + ("seconds",):
            v = np.asarray([x[q] for x in rs], dtype=float)
            v = v[np.isfinite(v)]
            row[q] = float(np.median(v)) if v.size else float("nan")
        out.append(row)
    return out


def _csv_bytes(rows, columns) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow(["" if r.get(c) is None else (repr(r[c]) if isinstance(r[c], float) else r[c])
                    for c in columns])
    return buf.getvalue().encode()


def write_tables(rows, out: Path, name: str = "results", columns=COLUMNS) -> list:
    """out/<name>.csv, and out/<name>.parquet when pyarrow is installed; both written atomically."""
    from .tasks import atomic_write_bytes  # noqa: PLC0415
    paths = [atomic_write_bytes(Path(out) / f"{name}.csv", _csv_bytes(rows, columns))]
    try:
        import pyarrow as pa  # noqa: PLC0415
        import pyarrow.parquet as pq  # noqa: PLC0415
    except ImportError:
        return paths
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    buf = pa.BufferOutputStream()
    pq.write_table(table, buf)
    paths.append(atomic_write_bytes(Path(out) / f"{name}.parquet", buf.getvalue().to_pybytes()))
    return paths


def _nearest(values, ref):
    return min(values, key=lambda v: (abs(v - ref), v))


def plot(summary, out: Path) -> list:
    """out/sweep_<kind>.png for each kind with a swept axis: a row per axis of more than one value (the others at
    the grid's values nearest the reference setting), a column per error, a line per method."""
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib import ticker  # noqa: PLC0415
    from .tasks import atomic_write_bytes  # noqa: PLC0415
    labels = {"b_r2": "b R^2", "fov": "field of view (deg)", "rotation": "rotation between the views (deg)",
              "step": "step between views (deg on the circle)", "noise": "pixel noise sigma (px)",
              "outliers": "outlier ratio"}
    paths = []
    for kind in KINDS:
        rows = [r for r in summary if r["kind"] == kind]
        if not rows:
            continue
        axes_k = [a for a in AXES if not (kind == "two-view" and a == "step") and
                  not (kind == "sequence" and a == "rotation")]
        values = {a: sorted({r[a] for r in rows}) for a in axes_k}
        swept = [a for a in axes_k if len(values[a]) > 1]
        if not swept:
            continue
        ref = {a: _nearest(values[a], REFERENCE[a]) for a in axes_k}
        methods = list(dict.fromkeys(r["method"] for r in rows))
        fig, axs = plt.subplots(len(swept), 3, figsize=(11, 2.9 * len(swept)), squeeze=False)
        for i, a in enumerate(swept):
            sel = [r for r in rows if all(r[b] == ref[b] for b in axes_k if b != a)]
            for j, (q, ylabel) in enumerate((("ray", "ray-angle error (deg)"), ("rot", "rotation error (deg)"),
                                             ("tdir", "translation direction (deg)"))):
                ax = axs[i][j]
                for m in methods:
                    if m.startswith("oracle") and q == "ray":
                        continue  # the true lens: no lens error
                    pts = sorted((r[a], r[q]) for r in sel if r["method"] == m)
                    if not pts:
                        continue
                    ax.plot([x for x, _ in pts], [max(y, 1e-6) if math.isfinite(y) else float("nan")
                                                  for _, y in pts], marker="o", ms=3, label=m)
                ax.set_yscale("log")
                # plain labels: the default mathtext ones make the figure several times slower to draw
                ax.yaxis.set_major_formatter(ticker.LogFormatter(labelOnlyBase=True))
                ax.yaxis.set_minor_formatter(ticker.LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.5)))
                ax.tick_params(labelsize=7)
                ax.set_xlabel(labels[a], fontsize=8)
                ax.set_ylabel(ylabel, fontsize=8)
                ax.grid(True, which="both", alpha=0.3)
            others = ", ".join(f"{b} {ref[b]:g}" for b in axes_k if b != a)
            axs[i][0].set_title(others, fontsize=7, loc="left")
        axs[0][2].legend(fontsize=6)
        fig.suptitle(f"cvomni sweep, {kind}: medians over trials", fontsize=10)
        fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12 / len(swept) ** 0.5, top=1 - 0.1 / len(swept) ** 0.5,
                            wspace=0.3, hspace=0.55)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=80)
        plt.close(fig)
        paths.append(atomic_write_bytes(Path(out) / f"sweep_{kind}.png", buf.getvalue()))
    return paths


def _float_list(flag):
    def parse(text):
        try:
            vals = tuple(float(x) for x in text.split(",") if x.strip() != "")
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be comma-separated numbers (got {text!r})") from None
        if not vals:
            raise argparse.ArgumentTypeError(f"{flag} needs at least one value")
        if not all(math.isfinite(v) for v in vals):
            raise argparse.ArgumentTypeError(f"{flag} values must be finite (got {text!r})")
        if len(set(vals)) != len(vals):
            raise argparse.ArgumentTypeError(f"{flag} has a repeated value ({text!r})")
        return vals
    return parse


def _kinds(text):
    vals = tuple(x.strip() for x in text.split(",") if x.strip())
    bad = [v for v in vals if v not in KINDS]
    if bad or not vals or len(set(vals)) != len(vals):
        raise argparse.ArgumentTypeError(f"--kinds takes {', '.join(KINDS)} (comma-separated, once each; got "
                                         f"{text!r})")
    return vals


def parser() -> argparse.ArgumentParser:
    from .cluster import add_cluster_arguments  # noqa: PLC0415
    p = argparse.ArgumentParser(prog="python -m cvomni.sweep", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Values are comma-separated lists; the grid is their product. Without "
                                       "--quick the defaults are the full grid (" +
                                       ", ".join(f"{FLAGS[a]} {','.join(f'{v:g}' for v in DEFAULT[a])}"
                                                 for a in AXES) +
                                       f", --trials {DEFAULT['trials']}, --pairs {DEFAULT['pairs']}, --frames "
                                       f"{DEFAULT['frames']}).")
    p.add_argument("--out", default="sweep_out", help="output folder (default sweep_out)")
    p.add_argument("--quick", action="store_true",
                   help="a small grid (" + ", ".join(f"{FLAGS[a]} {','.join(f'{v:g}' for v in QUICK[a])}"
                                                     for a in AXES) +
                        f", --trials {QUICK['trials']}, --pairs {QUICK['pairs']}, --frames {QUICK['frames']}); "
                        "flags given too override its values")
    p.add_argument("--kinds", type=_kinds, help=f"trials to run: {', '.join(KINDS)} (default both)")
    g = p.add_argument_group("the grid")
    g.add_argument("--b-r2", dest="b_r2", type=_float_list("--b-r2"), metavar="LIST",
                   help="lens distortion b R^2 (R = 480 px / 1000); a list that starts with a minus sign takes "
                        "the = form: --b-r2=-0.3,-0.1,0")
    g.add_argument("--fov", type=_float_list("--fov"), metavar="LIST", help="fields of view (degrees)")
    g.add_argument("--rotation", type=_float_list("--rotation"), metavar="LIST",
                   help="two-view: rotation between the views (degrees, about a random axis)")
    g.add_argument("--step", type=_float_list("--step"), metavar="LIST",
                   help="sequence: degrees along the circle between consecutive views")
    g.add_argument("--noise", type=_float_list("--noise"), metavar="LIST", help="pixel noise sigma (px)")
    g.add_argument("--outliers", type=_float_list("--outliers"), metavar="LIST", help="outlier ratios in [0, 0.9]")
    g.add_argument("--trials", type=int, metavar="N", help="trials per setting")
    g.add_argument("--pairs", type=int, metavar="N", help="two-view: independent pairs per trial")
    g.add_argument("--frames", type=int, metavar="N", help="sequence: views per trial (>= 3)")
    g.add_argument("--seed", type=int, default=0, help="base of the data seeds (default 0)")
    p.add_argument("--build", default=None, help="build folder with bin/perf_sequence_accuracy (sequence trials)")
    add_cluster_arguments(p)
    return p


def parse_args(argv=None):
    from .cluster import check_cluster_arguments  # noqa: PLC0415
    p = parser()
    args = p.parse_args(argv)
    check_cluster_arguments(p, args)
    base = QUICK if args.quick else DEFAULT
    for a in ("kinds",) + AXES + ("trials", "pairs", "frames"):
        if getattr(args, a) is None:
            setattr(args, a, base[a])
    if args.trials < 1:
        p.error(f"--trials must be >= 1 (got {args.trials})")
    if args.pairs < 1:
        p.error(f"--pairs must be >= 1 (got {args.pairs})")
    if args.frames < 3:
        p.error(f"--frames must be >= 3 (got {args.frames})")
    checks = {"noise": (lambda v: 0 <= v <= 20, "in [0, 20] px"), "outliers": (lambda v: 0 <= v <= 0.9, "in [0, 0.9]"),
              "rotation": (lambda v: 0 < v < 180, "in (0, 180) degrees"),
              "step": (lambda v: 0 < v < 90, "in (0, 90) degrees"),
              "fov": (lambda v: 0 < v < 360, "in (0, 360) degrees"),
              "b_r2": (lambda v: True, "")}
    for a, (ok, what) in checks.items():
        bad = [v for v in getattr(args, a) if not ok(v)]
        if bad:
            p.error(f"{FLAGS[a]} values must be {what} (got {', '.join(f'{v:g}' for v in bad)})")
    try:
        for b in args.b_r2:
            for f in args.fov:
                try:
                    _bench().true_camera(fov=f, radius=RADIUS, b_r2=b)
                except ValueError as e:
                    p.error(f"--b-r2 {b:g} with --fov {f:g} is not a valid lens: {e}")
    except ImportError as e:  # pragma: no cover - the compiled part is missing
        p.error(f"cvomni is not importable: {e}")
    if args.seed < 0:
        p.error(f"--seed must be >= 0 (got {args.seed})")
    return p, args


def main(argv=None) -> int:
    from . import sweep as this  # the importable module (not __main__), so that the workers can load its functions
    from .cluster import open_client  # noqa: PLC0415
    from .folder_lock import FolderLock, FolderLockedError  # noqa: PLC0415
    from .tasks import atomic_write_text, report, run_tasks  # noqa: PLC0415
    p, args = parse_args(argv)
    if "sequence" in args.kinds and (args.build is not None or not (args.scheduler or args.slurm)):
        # (remote workers find their own unless --build is given)
        from .calibrate import find_executable  # noqa: PLC0415
        try:
            find_executable("perf_sequence_accuracy", args.build)
        except FileNotFoundError as e:
            p.error(f"sequence trials need the build's perf_sequence_accuracy (--build): {e}")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        p.error(f"--out {out}: {e}")
    params = grid(args.kinds, args.b_r2, args.fov, args.rotation, args.step, args.noise, args.outliers, args.trials,
                  args.pairs, args.frames, args.seed)
    lock = FolderLock(out, tool="sweep")
    try:
        lock.acquire()
    except FolderLockedError as e:
        print(f"cvomni.sweep: {e}", file=sys.stderr)
        return 2
    old = signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    try:
        ver = this.version()
        tasks = this.make_tasks(params, out, ver)
        atomic_write_text(out / "grid.json", json.dumps({"version": ver, "tasks": [
            dict(t.params, key=t.key) for t in tasks]}, indent=1) + "\n")
        with open_client(args, name="cvomni-sweep") as client:
            stats = run_tasks(tasks, functools.partial(this.trial, build=args.build), client=client,
                              name="cvomni.sweep", retries=args.retries)
        rows = gather(tasks)
        written = write_tables(rows, out)
        summary = summarize(rows)
        written += write_tables(summary, out, "summary", ("kind",) + AXES + ("pairs", "frames", "method", "trials") +
                                METRICS + ("seconds",))
        written += plot(summary, out)
        return report("cvomni.sweep", stats, written)
    finally:
        signal.signal(signal.SIGTERM, old)
        lock.release()


if __name__ == "__main__":
    sys.exit(main())
