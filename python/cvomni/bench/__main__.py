"""python -m cvomni.bench [noise | speed | threshold] [--quick | --tiny] [--out DIR] ... (see cvomni.bench)."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "noise":
        from . import noise
        return noise.main(argv[1:])
    if argv and argv[0] == "speed":
        from . import speed
        return speed.main(argv[1:])
    if argv and argv[0] == "threshold":
        from . import threshold
        return threshold.main(argv[1:])
    if argv and argv[0] == "paper":
        argv = argv[1:]
    p = argparse.ArgumentParser(prog="python -m cvomni.bench",
                                description="The experiments of Micusik and Pajdla (CVPR 2003, section 5) on "
                                            "rendered sequences; `python -m cvomni.bench noise --help` for the "
                                            "accuracy-vs-noise/outliers benchmark.")
    p.add_argument("--quick", action="store_true", help="fewer frames, smaller images (about 2 minutes)")
    p.add_argument("--tiny", action="store_true", help="a smoke test: 384 px, 4 frames, turntable, ground-truth correspondences only")
    p.add_argument("--out", default="bench_out", help="output folder (report.md, *.png, summary.json)")
    p.add_argument("--experiments", default=None,
                   help="comma-separated subset of turntable,side,forward,u-shape (default all; --tiny: turntable)")
    p.add_argument("--sources", default=None, help="comma-separated subset of gt,images (default both; --tiny: gt)")
    p.add_argument("--build", default=None, help="build folder holding bin/omni_render and "
                                                 "bin/perf_sequence_accuracy (default: the one of this package)")
    p.add_argument("--no-perspective", action="store_true", help="skip figure 12")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    import cvomni.render as crender

    from . import paper, report
    s = paper.tiny_settings() if args.tiny else paper.quick_settings() if args.quick else paper.Settings()
    s.seed = args.seed
    if args.sources:
        s.sources = tuple(x.strip() for x in args.sources.split(",") if x.strip())
    bad = [x for x in s.sources if x not in ("gt", "images")]
    if bad:
        p.error(f"unknown source(s) {bad}: expected gt, images")
    exps = (args.experiments.split(",") if args.experiments else
            ["turntable"] if args.tiny else list(paper.EXPERIMENTS))
    exps = [e.strip() for e in exps if e.strip()]
    bad = [e for e in exps if e not in paper.EXPERIMENTS]
    if bad:
        p.error(f"unknown experiment(s) {bad}: expected {', '.join(paper.EXPERIMENTS)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.build:
        import os
        os.environ.setdefault("CVOMNI_RENDER", str(Path(args.build) / "bin" / "omni_render"))
    try:
        crender.find_renderer()
    except FileNotFoundError as e:
        _log(f"cvomni.bench: {e}")
        return 2
    t0 = time.perf_counter()
    results, views = [], {}
    for exp in exps:
        for src in s.sources:
            _log(f"cvomni.bench: {exp} / {src} ({time.perf_counter() - t0:.0f} s)")
            try:
                res = paper.run_experiment(exp, src, out, s, build=args.build, log=_log)
            except (RuntimeError, ValueError) as e:
                _log(f"cvomni.bench: {exp}/{src} failed: {e}")
                continue
            results.append(res)
            # Figure 12 from the first experiment, with the lens calibrated from the images when they are a
            # source (the whole pipeline, as in the paper), otherwise from the ground-truth correspondences.
            fig12_source = "images" if "images" in s.sources else "gt"
            if not args.no_perspective and not views and src == fig12_source:
                v = paper.perspective_views(res, out, s, build=args.build)
                if v is not None:
                    v["source"] = src
                    views[exp] = v
    if not results:
        _log("cvomni.bench: every experiment failed")
        return 1
    total = time.perf_counter() - t0
    cmd = "python -m cvomni.bench " + " ".join(shlex.quote(a) for a in argv)
    path = report.write_report(out, results, views, s, total, cmd.strip())
    paper.dump_summary(out / "summary.json", results, s, views)
    _log(f"cvomni.bench: report written to {path} ({total:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
