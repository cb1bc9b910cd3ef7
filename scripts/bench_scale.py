#!/usr/bin/env python3
"""Scale of cvomni: time and peak memory of findOmniEssential on 12 500 .. 100 000 correspondences and
of detectViewField / undistortImage on 1024 .. 4096 px images. Each measurement runs in a fresh Python process,
which reports its own CPU time, wall time, resident memory before the call and peak resident memory after it
(VmRSS and VmHWM of /proc/self/status, the peak reset to the current RSS just before the call), so the figures do
not mix. Not ru_maxrss: a child starts with its parent's peak there (execve keeps the old memory's peak), so a
measurement run from a big process reported that process's memory.

    PYTHONPATH=build/python .venv/bin/python scripts/bench_scale.py [--quick] [--json out.json]

Prints a Markdown table; "per unit" columns make linear growth visible (CPU seconds per 10^5 points, per
megapixel of output). --quick measures only the two smallest sizes (used by the smoke test).
"""

import argparse
import json
import os
import subprocess
import sys
import textwrap

CHILD = textwrap.dedent(r"""
    import json, resource, sys, time
    import numpy as np
    import cvomni
    kind, size = sys.argv[1], int(sys.argv[2])
    def status_mb(key):
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024.0
        raise RuntimeError(f"no {key} in /proc/self/status")
    def cpu():
        r = resource.getrusage(resource.RUSAGE_SELF)
        return r.ru_utime + r.ru_stime
    def usage():
        return cpu(), status_mb("VmHWM")
    def start():
        # The peak so far is the setup's (the test image, its temporaries): reset it to the current RSS (Linux
        # >= 4.0), so that the peak after the call minus the RSS before it is what the call itself added.
        try:
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")
        except OSError:
            pass  # then the peak is the process's whole life's, and "RSS added" an upper bound
        return cpu(), status_mb("VmRSS")
    if kind == "essential":
        # the correspondences come from the parent (an .npz), so that the peak memory is the estimator's
        d = np.load(sys.argv[3])
        px1, px2, a_true = d["px1"], d["px2"], float(d["a"])
        prior = cvomni.OmniCamera.fromViewField(center=tuple(d["center"]), radius=float(d["radius"]), fov=float(d["fov"]))
        cpu0, rss0 = start(); w0 = time.perf_counter()
        E, c, mask = cvomni.findOmniEssential(px1, px2, prior, seed=1)
        wall = time.perf_counter() - w0; cpu1, rss1 = usage()
        extra = dict(inliers=int(mask.sum()), a_err=abs(c.a / a_true - 1))
    else:
        img = np.zeros((size, size, 3), np.uint8)
        yy, xx = np.ogrid[0:size, 0:size]
        inside = (xx + 0.5 - size / 2) ** 2 + (yy + 0.5 - size / 2) ** 2 < (0.48 * size) ** 2
        img[inside] = np.random.default_rng(0).integers(40, 255, (int(inside.sum()), 3), dtype=np.uint8)
        cam = cvomni.OmniCamera.fromViewField(center=(size / 2, size / 2), radius=0.48 * size, fov=190.0)
        cpu0, rss0 = start(); w0 = time.perf_counter()
        if kind == "viewfield":
            center, radius = cvomni.detectViewField(img)
            extra = dict(radius_err=abs(radius - 0.48 * size))
        elif kind == "equirect":
            out = cvomni.undistortImage(img, cam, cvomni.UNDISTORT_EQUIRECTANGULAR, (2 * size, size))
            extra = dict(out_mpix=out.shape[0] * out.shape[1] / 1e6)
        else:
            out = cvomni.undistortImage(img, cam, cvomni.UNDISTORT_PERSPECTIVE, (size, size), fov=100.0)
            extra = dict(out_mpix=out.shape[0] * out.shape[1] / 1e6)
        wall = time.perf_counter() - w0; cpu1, rss1 = usage()
    print(json.dumps(dict(kind=kind, size=size, cpu=cpu1 - cpu0, wall=wall, rss_before_mb=rss0, rss_peak_mb=rss1, **extra)))
""")

SIZES = {
    "essential": [12500, 25000, 50000, 100000],
    "viewfield": [1024, 2048, 4096],
    "equirect": [1024, 2048, 4096],
    "perspective": [1024, 2048, 4096],
}


def correspondences(n, path):
    """n matches of a 195-degree division lens (2048 px), 0.5 px noise, 30 % outliers, saved to path (.npz)."""
    import numpy as np

    import cvomni

    cam = cvomni.OmniCamera.fromFieldOfView(center=(1024.0, 1024.0), radius=1000.0, fov=195.0, b=-0.5)
    rng = np.random.default_rng(n)
    r = cam.radius * np.sqrt(rng.uniform(0, 0.97, 3 * n))
    ph = rng.uniform(0, 2 * np.pi, 3 * n)
    px1 = np.stack([cam.center[0] + r * np.cos(ph), cam.center[1] + r * np.sin(ph)], axis=1)
    ang = np.radians(10.0)
    R = np.array([[np.cos(ang), 0, np.sin(ang)], [0, 1, 0], [-np.sin(ang), 0, np.cos(ang)]])
    t = np.array([0.6, 0.1, -0.2]) / np.linalg.norm([0.6, 0.1, -0.2])
    X2 = (cam.pixelsToRays(px1) * rng.uniform(2, 8, (3 * n, 1))) @ R.T + t
    px2, ok = cam.raysToPixels(X2, return_mask=True)
    ok = ok.astype(bool) & (np.hypot(px2[:, 0] - cam.center[0], px2[:, 1] - cam.center[1]) < 0.985 * cam.radius)
    px1, px2 = px1[ok][:n], px2[ok][:n]
    assert len(px1) == n
    px1 = px1 + rng.normal(0, 0.5, px1.shape)
    px2 = px2 + rng.normal(0, 0.5, px2.shape)
    k = int(0.3 * n)
    px2[:k] = np.asarray(cam.center) + rng.uniform(-700, 700, (k, 2))
    np.savez(path, px1=px1, px2=px2, a=cam.a, center=np.asarray(cam.center), radius=cam.radius, fov=cam.fov)


def measure(kind, size):
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "matches.npz")
        if kind == "essential":
            correspondences(size, data)
        proc = subprocess.run([sys.executable, "-c", CHILD, kind, str(size), data], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    if proc.returncode != 0:
        raise RuntimeError(f"{kind} {size} failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def per_unit(r):
    if r["kind"] == "essential":
        return r["cpu"] / (r["size"] / 1e5), "CPU s / 1e5 pts"
    mpix = r.get("out_mpix", r["size"] ** 2 / 1e6)
    return r["cpu"] / mpix, "CPU s / Mpix"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="only the two smallest sizes of each measurement")
    ap.add_argument("--only", choices=sorted(SIZES), action="append", help="measure only these kinds")
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args()
    results = []
    print("| what | size | CPU s | wall s | peak RSS MB | RSS added MB | per unit | notes |")
    print("|---|---|---|---|---|---|---|---|")
    for kind, sizes in SIZES.items():
        if args.only and kind not in args.only:
            continue
        for size in sizes[:2] if args.quick else sizes:
            r = measure(kind, size)
            results.append(r)
            u, unit = per_unit(r)
            notes = ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}" for k, v in r.items()
                              if k not in ("kind", "size", "cpu", "wall", "rss_before_mb", "rss_peak_mb"))
            print(f"| {kind} | {size} | {r['cpu']:.2f} | {r['wall']:.2f} | {r['rss_peak_mb']:.0f} | "
                  f"{r['rss_peak_mb'] - r['rss_before_mb']:.0f} | {u:.3f} {unit} | {notes} |", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    return results


if __name__ == "__main__":
    main()
