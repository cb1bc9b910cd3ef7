#!/usr/bin/env python3
"""The fit error of every camera file format cvomni writes: each format and each lens model it holds, written from
a division lens by cvomni.exportCamera (convertCamera's least-squares fit of the rays over the view field, then the
file read back and its rays compared with the lens's over the view field, up to the angle the format's tool maps).

Lenses: a harder 183-degree division lens with b R^2 = -0.14 (1280 x 960, radius 470 px) and the demo's lens
(samples/demo.py: 512 x 512, 183 degrees, b = -1 in the paper's units, radius 0.48 x 512 px).

    PYTHONPATH=build/python .venv/bin/python scripts/bench_interop.py [--markdown]
"""

import argparse
import tempfile
import time
from pathlib import Path

import cvomni


def hard_lens():
    radius, scale = 470.0, 1000.0
    cam = cvomni.OmniCamera.fromFieldOfView(center=(640.5, 480.25), radius=radius, fov=183.0,
                                            b=-0.14 / (radius / scale) ** 2, scale=scale)
    cam.width, cam.height = 1280, 960
    return cam


def demo_lens():
    size = 512
    cam = cvomni.OmniCamera.fromFieldOfView(center=(size / 2, size / 2), radius=0.48 * size, fov=183.0, b=-1.0)
    cam.width, cam.height = size, size
    return cam


def rows(cam, folder):
    out = []
    for fmt in cvomni.cameraFileFormats():
        if fmt == "cvomni":
            continue
        for model in cvomni.cameraFileFormatModels(fmt):
            t0 = time.perf_counter()
            r = cvomni.exportCamera(cam, folder / f"{fmt}_{model}", fmt, model=model)
            out.append((fmt, model, r["maxAngularErrorDeg"], r["heldAngleDeg"], time.perf_counter() - t0))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true", help="print markdown tables")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        for name, cam in (("hard lens (183 deg, b R^2 = -0.14)", hard_lens()),
                          ("demo lens (183 deg, b = -1, 512 px)", demo_lens())):
            bR2 = cam.b * (cam.radius / cam.scale) ** 2
            print(f"\n{name}: b R^2 = {bR2:.4f}, view field {cam.fov / 2:.2f} deg off axis")
            if args.markdown:
                print("\n| format | model | max angular error (deg) | rays held up to (deg) | time (s) |")
                print("|---|---|---|---|---|")
            for fmt, model, err, held, dt in rows(cam, Path(d)):
                if args.markdown:
                    print(f"| {fmt} | {model} | {err:.4f} | {held:.2f} | {dt:.2f} |")
                else:
                    print(f"  {fmt:15s} {model:12s} error {err:8.4f} deg  held {held:6.2f} deg  {dt:5.2f} s")


if __name__ == "__main__":
    main()
