"""omniLensUncertainty against the errors of findOmniEssential on the noise benchmark's two-view pairs.

Pairs of the rotation sweep (noise.make_two_views: a rotation of R degrees about a random axis, a 0.26 m baseline,
300 correspondences at 2-8 m, 1 px noise, the outlier ratio given), estimated by findOmniEssential (refine, threshold
3 px, fovPriorSigma as given) and recoverOmniPose; per pair z = (view angle - true view angle) / fovStdDev, a
standard normal when the reported deviation is right (RMS 1, |z| < 1 in 68 %, < 2 in 95 %), and the largest ray-angle
error over the view field against rayAngleStdDev.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_two_view_lens_std.py [--rotations 5 10 20 40]
        [--pairs 200] [--outliers 0.3] [--fov-sigma S] [--seed 7]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import cvomni
from cvomni.bench import noise as N


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rotations", type=float, nargs="+", default=[5.0, 10.0, 20.0, 40.0])
    p.add_argument("--pairs", type=int, default=200)
    p.add_argument("--outliers", type=float, default=0.3)
    p.add_argument("--fov-sigma", type=float, default=0.0)
    p.add_argument("--seed", type=int, default=7)
    a = p.parse_args(argv)
    if a.pairs < 1 or not 0 <= a.outliers < 1:
        p.error("--pairs must be >= 1 and --outliers in [0, 1)")
    cam = N.true_camera()
    camera0 = cvomni.OmniCamera.fromViewField(center=cam.center, radius=cam.radius, fov=cam.fov)
    print(f"{a.pairs} pairs per rotation, 1 px, {100 * a.outliers:.0f} % outliers, fovPriorSigma {a.fov_sigma:g}")
    print(f"{'rot deg':>7} {'fov sd':>7} {'z RMS':>6} {'|z|<1':>6} {'|z|<2':>6} {'ray err':>8} {'ray sd':>7} "
          f"{'err<2sd':>7}")
    for rot in a.rotations:
        rng = np.random.default_rng(a.seed)
        z, sd, err, rsd = [], [], [], []
        for k in range(a.pairs):
            p1, p2, _, _, _ = N.make_two_views(cam, rot, 1.0, a.outliers, rng)
            E, est, mask = cvomni.findOmniEssential(p1, p2, camera0, threshold=3.0, seed=k, fovPriorSigma=a.fov_sigma)
            if E is None:
                continue
            _, R, t, _ = cvomni.recoverOmniPose(E, p1, p2, est, mask)
            u = cvomni.omniLensUncertainty(p1, p2, est, R, t, mask, fovPriorSigma=a.fov_sigma)
            z.append((est.fov - cam.fov) / u.fovStdDev)
            sd.append(u.fovStdDev)
            err.append(N._ray_max(est, cam))
            rsd.append(u.rayAngleStdDev)
        z, err, rsd = np.array(z), np.array(err), np.array(rsd)
        print(f"{rot:7.1f} {np.median(sd):7.3f} {np.sqrt(np.mean(z ** 2)):6.2f} {np.mean(abs(z) < 1):6.0%} "
              f"{np.mean(abs(z) < 2):6.0%} {np.median(err):8.3f} {np.median(rsd):7.3f} {np.mean(err < 2 * rsd):7.0%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
