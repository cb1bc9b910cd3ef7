#!/usr/bin/env python3
"""Undistort a fisheye image with a calibration from omni_calibrate: a perspective view in any direction
(also sideways or backwards, past 90 degrees, for a lens that sees that far) and the equirectangular panorama.

Every output pixel has a direction d in the virtual camera; the lens maps it to a fisheye pixel
(OmniCamera.raysToPixels, the closed-form inverse of theta = a r / (1 + b r^2)), which is sampled bilinearly.
(The C++ library does the same with cv::omni::initUndistortMap + cv::remap; omni_calibrate --undistort too.)

  PYTHONPATH=build/python .venv/bin/python samples/undistort.py build/demo/calib.json \
      build/demo/render/images/000000.png --yaw 60 --out /tmp/view
"""

import argparse
import json

import numpy as np
from PIL import Image

import cvomni


def camera_from_calib(path):
    """The OmniCamera of a calib.json."""
    with open(path) as f:
        c = json.load(f)["camera"]
    cam = cvomni.OmniCamera(c["a"], c["b"], c["center"], c["radius"], c["fov_deg"], c["scale"])
    if "affine" in c:  # only written for an elliptic view field
        cam.affine = np.asarray(c["affine"])
    return cam


def remap(image, cam, directions):
    """Samples the fisheye image along directions (H x W x 3, fisheye camera frame); black where unseen."""
    h, w = directions.shape[:2]
    px, ok = cam.raysToPixels(directions.reshape(-1, 3), return_mask=True)
    ok = ok.ravel().astype(bool)
    # Our pixels have their origin at the corner of the top-left pixel: the centre of pixel (0, 0) is (0.5, 0.5).
    x, y = px[:, 0] - 0.5, px[:, 1] - 0.5
    ok &= (x >= 0) & (y >= 0) & (x <= image.shape[1] - 1) & (y <= image.shape[0] - 1)
    x0 = np.clip(np.floor(x).astype(int), 0, image.shape[1] - 2)
    y0 = np.clip(np.floor(y).astype(int), 0, image.shape[0] - 2)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    img = image.astype(np.float64).reshape(image.shape[0], image.shape[1], -1)
    out = ((1 - fx) * (1 - fy) * img[y0, x0] + fx * (1 - fy) * img[y0, x0 + 1] +
           (1 - fx) * fy * img[y0 + 1, x0] + fx * fy * img[y0 + 1, x0 + 1])
    out[~ok] = 0
    return np.clip(out, 0, 255).astype(np.uint8).reshape(h, w, -1).squeeze()


def perspective_directions(size, fov_deg, yaw_deg):
    """A pinhole of horizontal angle fov_deg looking yaw_deg to the right of the optical axis (turned about y)."""
    f = (size / 2) / np.tan(np.radians(fov_deg) / 2)
    u, v = np.meshgrid(np.arange(size) + 0.5, np.arange(size) + 0.5)
    d = np.dstack([(u - size / 2) / f, (v - size / 2) / f, np.ones_like(u)])
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    R = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])  # virtual camera -> fisheye camera
    return d @ R.T


def equirect_directions(height):
    """The whole sphere, longitude across (optical axis at the centre), latitude down (-y up)."""
    w = 2 * height
    lon = ((np.arange(w) + 0.5) / w - 0.5) * 2 * np.pi
    lat = ((np.arange(height) + 0.5) / height - 0.5) * np.pi
    lon, lat = np.meshgrid(lon, lat)
    return np.dstack([np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("calib", help="calib.json written by omni_calibrate")
    ap.add_argument("image", help="a fisheye image of that camera")
    ap.add_argument("--fov", type=float, default=90.0, help="perspective view: horizontal angle, degrees")
    ap.add_argument("--yaw", type=float, default=0.0, help="perspective view: direction, degrees right of the axis")
    ap.add_argument("--size", type=int, default=512, help="perspective side / panorama height, pixels")
    ap.add_argument("--out", default="undistorted", help="output prefix: <out>_perspective.png, <out>_equirect.png")
    args = ap.parse_args()

    cam = camera_from_calib(args.calib)
    image = np.asarray(Image.open(args.image).convert("RGB"))
    persp = remap(image, cam, perspective_directions(args.size, args.fov, args.yaw))
    pano = remap(image, cam, equirect_directions(args.size))
    Image.fromarray(persp).save(args.out + "_perspective.png")
    Image.fromarray(pano).save(args.out + "_equirect.png")
    print(f"wrote {args.out}_perspective.png ({args.fov:g} deg, yaw {args.yaw:g} deg) and {args.out}_equirect.png")


if __name__ == "__main__":
    main()
