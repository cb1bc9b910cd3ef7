#!/usr/bin/env python3
"""How often the rig self-calibration from images fails, over render seeds: a rig rendered small (320 px, 1 sample per
pixel, the sizes of tests/test_e2e_rig.py) with --seed 0..N-1, calibrated by omni_calibrate --rig, and every camera's
lens error (the largest ray-angle error over the true view field, degrees) printed one line per seed, then the count of
seeds with a camera off by more than --bound degrees.

Cases: ring4 (one frame, --fov 220) and dual (3 frames of a u-shape, step 0.1, --fov 200). The renders are kept in
WORK and reused (a second build can be compared on the same images with --tag).

    PYTHONPATH=build/python .venv/bin/python scripts/bench_rig_seeds.py --work /tmp/rig_seeds --rig dual --seeds 8
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

CASES = {"ring4": {"frames": 1, "fov": 220, "extra": []},
         "dual": {"frames": 3, "fov": 200, "extra": ["--motion", "u-shape", "--step", "0.1"]}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", required=True, help="folder of the renders and calibrations")
    ap.add_argument("--rig", choices=sorted(CASES), default="ring4")
    ap.add_argument("--seeds", type=int, default=8, help="seeds 0..N-1")
    ap.add_argument("--build", default="build", help="the build folder whose bin/ and python/ are used")
    ap.add_argument("--tag", default="", help="a name for this build's calibrations (the renders are shared)")
    ap.add_argument("--bound", type=float, default=5.0, help="degrees: a camera off by more is a failure")
    a = ap.parse_args()
    build = Path(a.build).resolve()
    sys.path.insert(0, str(build / "python"))
    import cvomni

    case = CASES[a.rig]
    root = Path(a.work) / a.rig
    failures = 0
    for seed in range(a.seeds):
        out = root / f"render{seed}"
        if not (out / "ground_truth.json").exists():
            subprocess.run([str(build / "bin/omni_render"), "--rig", a.rig, "--frames", str(case["frames"]), "--width",
                            "320", "--spp", "1", "--seed", str(seed), "--quiet", "--out", str(out), *case["extra"]],
                           check=True, stdout=subprocess.DEVNULL)
        calib = root / f"calib{seed}{a.tag}.json"
        p = subprocess.run([str(build / "bin/omni_calibrate"), "--rig", str(out / "images"), "--fov", str(case["fov"]),
                            "--out", str(calib)], capture_output=True, text=True)
        if p.returncode:
            print(f"seed {seed}: omni_calibrate failed: {p.stderr.strip().splitlines()[-1]}", flush=True)
            failures += 1
            continue
        gt = str(out / "ground_truth.json")
        n = len(json.loads(Path(gt).read_text())["rig"])
        lens = [cvomni.maxRayAngleBetween(cvomni.readCamera(gt, index=k), cvomni.readCamera(str(calib), index=k))
                for k in range(n)]
        failures += max(lens) > a.bound
        print(f"seed {seed}: " + " ".join(f"{v:6.2f}" for v in lens), flush=True)
    print(f"{a.rig}: {failures} of {a.seeds} seeds with a camera off by more than {a.bound:g} degrees")


if __name__ == "__main__":
    main()
