"""omni_calibrate from images alone on several rendered 183-degree turntables (the setting of
tests/test_e2e_calibration.py: 448 px, 10 degrees a frame, b = -1, 2 spp), per render seed and frame count: the
largest ray-angle error over the view field, rotation error and translation-direction error of the pairs.
The end-to-end test checks one of these renders; this shows the spread over renders.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_turntable_renders.py [--seeds 0 1 2 3 4] [--frames 6 8]
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import cvomni.render
from cvomni.calibrate import calibrate_folder, load_json, pair_errors, ray_angle_errors

SETTING = dict(step=10.0, width=448, fov=183.0, b=-1.0, spp=2)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--frames", type=int, nargs="+", default=[6, 8])
    args = ap.parse_args(argv)
    print("frames  seed   lens max (deg)   rotation max (deg)   translation max (deg)   seconds")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for frames in args.frames:
            for seed in args.seeds:
                t0 = time.perf_counter()
                folder = Path(tmp) / f"r{frames}_{seed}"
                cvomni.render.render(folder, motion="turntable", frames=frames, seed=seed, **SETTING)
                calib = calibrate_folder(folder / "images", SETTING["fov"], Path(tmp) / f"c{frames}_{seed}.json")
                gt = load_json(folder / "ground_truth.json")
                lens = float(ray_angle_errors(calib["camera"], gt["camera"], step=2.0).max())
                pe = pair_errors(calib, gt)
                rot = max(e["rotation_deg"] for e in pe)
                tra = max(e["translation_deg"] for e in pe)
                rows.append((lens, rot, tra))
                print(f"{frames:6d}  {seed:4d}   {lens:14.3f}   {rot:18.3f}   {tra:21.3f}   {time.perf_counter() - t0:7.1f}",
                      flush=True)
    worst = np.max(np.array(rows), axis=0)
    print(f"worst over {len(rows)} renders: lens {worst[0]:.3f} deg, rotation {worst[1]:.3f} deg, "
          f"translation {worst[2]:.3f} deg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
