"""The many-view lens over many sequences of the noise benchmark's main setting (the 10-view accuracy target), next to
its floor, and the bundle adjustment's own standard deviations against the errors it makes.

`python -m cvomni.bench noise` gives the 10-view lens error as the median of 5 trials; that median moves by a few
hundredths of a degree with the trials (0.053 deg over its trials 0-4, 0.095 over 0-39). This script runs its
sequences (10 views, 1 px noise, 30 % outliers, the same seeds, noise.trial_seed) for more trials, and per trial:

- many-view: the bundle adjustment of perf_sequence_accuracy (approach 3 with refined pairs, then
  bundleAdjustSequence), as the noise benchmark's many-view method;
- floor: the adjustment started from the true lens and poses (the maximum-likelihood estimate of these data);
- the standard deviations the many-view adjustment reports (BundleAdjustmentResult::fovStdDev, rayAngleStdDev)
  and z = (view angle - true view angle) / fovStdDev, which is a standard normal when they are right.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_sequence_lens.py [--trials 40] [--frames 10]
        [--noise 1.0] [--outliers 0.3] [--fov-sigma S] [--build build]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

import cvomni
from cvomni.bench import common as C
from cvomni.bench import noise as N


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=40)
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("--noise", type=float, default=1.0)
    p.add_argument("--outliers", type=float, default=0.3)
    p.add_argument("--fov-sigma", type=float, default=0.0,
                   help="the field-of-view prior of the many-view adjustment (degrees; 0: none, the default)")
    p.add_argument("--build", default=None, help="build folder with bin/perf_sequence_accuracy")
    a = p.parse_args(argv)
    if a.trials < 1 or a.frames < 3:
        p.error("--trials must be >= 1 and --frames >= 3")
    cam = N.true_camera()
    camera0 = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    threshold = max(1.0, 3.0 * a.noise)
    key = "bundle_adjustment_fov" if a.fov_sigma > 0 else "bundle_adjustment"
    rows = []
    print(f"{a.frames} views, {a.noise:g} px, {100 * a.outliers:.0f} % outliers, fov prior sigma {a.fov_sigma:g} deg; "
          "largest lens error over the view field (deg)")
    print(f"{'trial':>5} {'many-view':>10} {'floor':>8} {'fov err':>8} {'fov sd':>7} {'z':>6} {'ray sd':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for k in range(a.trials):
            seed = N.trial_seed(k, a.noise, a.outliers)
            poses, pairs = N.make_sequence(cam, a.frames, a.noise, a.outliers, seed)
            lst = C.write_pairs(work, [(i, j, p1, p2) for i, j, p1, p2, _ in pairs])
            tool = C.run_sequence_tool(lst, camera0, work / "sequence.json", approaches=(3,), ba_from=3,
                                       threshold=threshold, seed=seed, refine=True, fov_sigma=a.fov_sigma,
                                       build=a.build)
            ba = tool.get(key, {"ok": False})
            fid, tid, pix = cvomni.buildTracks([q[2] for q in pairs], [q[3] for q in pairs])
            bt = cvomni.bundleAdjustOmni(fid, tid, pix, cam, [P[0] for P in poses], [P[1] for P in poses],
                                         threshold=max(3.0, 3.0 * threshold), lossScale=threshold)
            floor = N._ray_max(bt.camera, cam)
            if not ba["ok"]:
                rows.append([np.nan, floor, np.nan, np.nan, np.nan])
                print(f"{k:5d} {'failed':>10} {floor:8.4f}", flush=True)
                continue
            est = C.camera_from_json(ba["camera"])
            fov_sd = ba["fov_std"] if ba["fov_std"] is not None else np.inf
            ray_sd = ba["ray_angle_std"] if ba["ray_angle_std"] is not None else np.inf
            err = est.fov - cam.fov
            rows.append([N._ray_max(est, cam), floor, err, fov_sd, ray_sd])
            print(f"{k:5d} {rows[-1][0]:10.4f} {floor:8.4f} {err:+8.4f} {fov_sd:7.4f} {err / fov_sd:+6.2f} "
                  f"{ray_sd:7.4f}", flush=True)
    r = np.array(rows, float)
    ok = np.isfinite(r[:, 0])
    z = r[ok, 2] / r[ok, 3]
    print(f"\nmedians over {int(ok.sum())} of {len(r)} trials: many-view {np.median(r[ok, 0]):.4f} deg, floor "
          f"{np.nanmedian(r[:, 1]):.4f} deg; reported sd: view angle {np.median(r[ok, 3]):.4f}, ray angle "
          f"{np.median(r[ok, 4]):.4f} deg")
    print(f"z = view-angle error / fovStdDev: RMS {np.sqrt(np.mean(z ** 2)):.2f} (1 when the deviations are right), "
          f"|z| < 1 in {np.mean(np.abs(z) < 1):.0%} (68 %), |z| < 2 in {np.mean(np.abs(z) < 2):.0%} (95 %); "
          f"many-view within 2 ray sd in {np.mean(r[ok, 0] < 2 * r[ok, 4]):.0%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
