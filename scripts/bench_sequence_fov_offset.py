"""The many-view lens when the view angle the user gives is wrong: calibrateSequence + bundleAdjustSequence (as
omni_calibrate runs them) on the noise benchmark's 10-view sequences, with camera0.fov off the true view angle by
D degrees and the field-of-view prior of sigma S degrees in every pair and in the adjustment, with and without its
test against the images (fovPriorCheck).

    PYTHONPATH=build/python .venv/bin/python scripts/bench_sequence_fov_offset.py [--offsets 0 2 5 -5 10]
        [--sigma 1] [--trials 5] [--noise 1] [--outliers 0.3] [--checks 3 0]

Prints per (offset, check): the median over the trials of the largest ray-angle error over the view field, the
median view angle error, and in how many trials the prior was dropped and its median conflict.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import cvomni
from cvomni.bench import noise as N


def run(offset, sigma, check, trials, noise, outliers, threshold):
    cam = N.true_camera()
    rows = []
    for k in range(trials):
        seed = N.trial_seed(k, noise, outliers)
        _, pairs = N.make_sequence(cam, 10, noise, outliers, seed)
        camera0 = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov + offset)
        p1 = [p[2] for p in pairs]
        p2 = [p[3] for p in pairs]
        frames = np.array([[p[0], p[1]] for p in pairs], np.int32)
        try:
            seq = cvomni.calibrateSequence(p1, p2, camera0, pairFrames=frames, threshold=threshold, seed=seed,
                                           fovPriorSigma=sigma)
            ba = cvomni.bundleAdjustSequence(p1, p2, seq, pairFrames=frames, threshold=max(3.0, 3.0 * threshold),
                                             fovPrior=camera0.fov, fovPriorSigma=sigma, fovPriorCheck=check)
            rows.append((N._ray_max(ba.camera, cam), abs(ba.camera.fov - cam.fov), ba.fovPriorDropped,
                         ba.fovPriorConflict))
        except ValueError:
            rows.append((np.nan, np.nan, False, np.nan))
    return np.array(rows, float)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--offsets", type=float, nargs="+", default=[0.0, 2.0, 5.0, -5.0, 10.0],
                   help="camera0.fov minus the true view angle, degrees")
    p.add_argument("--sigma", type=float, default=1.0, help="fovPriorSigma, degrees (0: no prior)")
    p.add_argument("--checks", type=float, nargs="+", default=[3.0, 0.0], help="fovPriorCheck values (0: untested)")
    p.add_argument("--trials", type=int, default=5)
    p.add_argument("--noise", type=float, default=1.0)
    p.add_argument("--outliers", type=float, default=0.3)
    a = p.parse_args(argv)
    if not (a.sigma >= 0 and np.isfinite(a.sigma)) or any(not (c >= 0 and np.isfinite(c)) for c in a.checks):
        p.error("--sigma must be >= 0 and --checks >= 0")
    if a.trials < 1 or a.noise < 0 or not 0 <= a.outliers < 1:
        p.error("need trials >= 1, noise >= 0 and an outlier ratio in [0, 1)")
    threshold = max(1.0, 3.0 * a.noise)
    print(f"10-view sequences, {a.noise:g} px, {100 * a.outliers:.0f} % outliers, {a.trials} trials, "
          f"fov prior sigma {a.sigma:g} deg")
    print("offset  check   ray max (deg)   |fov err| (deg)   dropped   conflict")
    for off in a.offsets:
        for check in a.checks:
            r = run(off, a.sigma, check, a.trials, a.noise, a.outliers, threshold)
            print(f"{off:+6.1f}  {check:5.1f}   {np.nanmedian(r[:, 0]):13.3f}   {np.nanmedian(r[:, 1]):15.3f}   "
                  f"{int(np.nansum(r[:, 2])):3d}/{len(r):<3d}  {np.nanmedian(r[:, 3]):8.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
