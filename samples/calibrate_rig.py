#!/usr/bin/env python3
"""Self-calibrate a rig of fisheye cameras from its images, print each lens and each camera's pose in the rig, and
write the 360-degree panorama of the first frame.

The rig folder holds one sub-folder per camera, RIG/<camera>/<frame>.png (the same frame name = the same instant),
and optionally RIG/<camera>/mask.png (non-zero = usable pixels). Without a folder, a rig is rendered first
(omni_render --rig ring4, one instant). When the folder comes from omni_render (ground_truth.json one level up), the
estimate is compared with the truth.

  PYTHONPATH=build/python .venv/bin/python samples/calibrate_rig.py --fov 220 --out /tmp/rig
  PYTHONPATH=build/python .venv/bin/python samples/calibrate_rig.py RIG --fov 200 --out /tmp/rig
"""

import argparse
import json
import subprocess
from pathlib import Path

import cv2
import numpy as np

import cvomni
from cvomni.calibrate import find_executable


def angle_deg(R):
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rig", nargs="?", help="the rig folder (default: render ring4 into OUT/render)")
    ap.add_argument("--fov", type=float, default=220.0, help="every camera's nominal view angle, degrees")
    ap.add_argument("--out", default="rig_out", help="folder of calib.json and panorama.png")
    ap.add_argument("--size", type=int, default=640, help="the rendered images' size (without a rig folder)")
    ap.add_argument("--build", default=None, help="the build folder holding bin/omni_render")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    rig = Path(args.rig) if args.rig else None
    if rig is None:
        render = find_executable("omni_render", args.build)
        subprocess.run([render, "--rig", "ring4", "--frames", "1", "--width", str(args.size), "--spp", "2",
                        "--quiet", "--out", str(out / "render")], check=True)
        rig = out / "render" / "images"

    res = cvomni.calibrateRigImages(rig, args.fov, progress=lambda p: p.kind == cvomni.CALIBRATE_WARNING and
                                    print("warning:", p.message))
    cvomni.writeRigCalibration(res, out / "calib.json")

    truth = rig.parent / "ground_truth.json"
    print(f"{'camera':8} {'model':9} {'view angle':>10} {'centre':>16} {'rotation':>9} {'centre in the rig':>26}"
          + ("  lens error  rotation error" if truth.is_file() else ""))
    for k, c in enumerate(res.rig.cameras):
        centre = -c.R_cr.T @ c.t_cr  # the camera's optical centre in the rig frame (camera 0's), baseline units
        line = (f"{c.name:8} {c.camera.model:9} {c.camera.fov:9.2f}d ({c.camera.center[0]:6.1f}, "
                f"{c.camera.center[1]:6.1f}) {angle_deg(c.R_cr):8.2f}d ({centre[0]:7.3f}, {centre[1]:7.3f}, "
                f"{centre[2]:7.3f})")
        if not c.extrinsicKnown:
            line += "  (no overlap: pose unknown)"
        if truth.is_file():
            true = cvomni.readCamera(str(truth), index=k)
            R_t = np.asarray(json.loads(truth.read_text())["rig"][k]["R_cr"])
            line += f"  {cvomni.maxRayAngleBetween(true, c.camera):8.3f}d  {angle_deg(c.R_cr @ R_t.T):10.3f}d"
        print(line)
    print(f"RMS {res.rig.finalRms:.3f} px over {res.rig.numInliers} observations; {out / 'calib.json'}")

    # The panorama of the first frame: every camera's image, its lens, its rotation, its mask.
    f = 0
    cams = [k for k, c in enumerate(res.rig.cameras) if c.extrinsicKnown and res.images[k][f]]
    images = [cv2.imread(res.images[k][f]) for k in cams]
    h = max(images[i].shape[0] for i in range(len(cams)))
    pano = cvomni.stitchPanorama(images, [res.rig.cameras[k].camera for k in cams],
                                 [res.rig.cameras[k].R_cr for k in cams], (2 * h, h),
                                 masks=[res.masks[k] for k in cams])
    cv2.imwrite(str(out / "panorama.png"), pano)
    print(f"panorama of frame {res.frameNames[f]}: {out / 'panorama.png'} ({2 * h}x{h})")


if __name__ == "__main__":
    main()
