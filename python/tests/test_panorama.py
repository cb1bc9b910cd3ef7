"""cvomni.stitchPanorama: a back-to-back pair rendered from a texture of the sphere (the rays from the lens's
formula written again here), stitched, against the texture looked up along each panorama direction."""

import numpy as np
import pytest

import cvomni

SIZE = 320  # fisheye images, SIZE x SIZE
PANO = (640, 320)


def texture(d):
    """A smooth checkerboard of 4-degree cells in longitude / latitude (lat positive up, -y)."""
    lon = np.arctan2(d[..., 0], d[..., 2])
    lat = np.arcsin(np.clip(-d[..., 1], -1, 1))
    k = 180.0 / 4.0
    return 0.5 + 0.4 * np.tanh(4 * np.sin(k * lon) * np.sin(k * lat + 0.3))


def division_rays(a, b, cx, cy, radius, scale=1000.0):
    """theta = a r / (1 + b r^2), r = |u - c| / scale; rays of every pixel centre, and the view-field mask."""
    v, u = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    x, y = u - cx, v - cy
    rho = np.hypot(x, y)
    r = rho / scale
    th = a * r / (1 + b * r * r)
    s = np.where(rho > 0, np.sin(th) / np.maximum(rho, 1e-12), 0)
    return np.stack([s * x, s * y, np.cos(th)], axis=-1), rho <= radius


def rig(fov=200.0, b=(0.0, -0.6)):
    cams, images, rotations = [], [], []
    for k, bk in enumerate(b):
        cam = cvomni.OmniCamera.fromFieldOfView((SIZE / 2, SIZE / 2), SIZE / 2 - 4, fov, bk)
        R_cr = np.array([[np.cos(np.pi * k), 0, -np.sin(np.pi * k)], [0, 1, 0], [np.sin(np.pi * k), 0, np.cos(np.pi * k)]])
        rays, inside = division_rays(cam.a, cam.b, cam.center[0], cam.center[1], cam.radius, cam.scale)
        img = np.where(inside, texture(rays @ R_cr), 0.0).astype(np.float32)  # d_rig = R_cr' d_cam
        cams.append(cam)
        images.append(img)
        rotations.append(R_cr)
    return images, cams, rotations


def direct_panorama():
    w, h = PANO
    v, u = np.mgrid[0:h, 0:w] + 0.5
    lon, lat = (u / w - 0.5) * 2 * np.pi, (v / h - 0.5) * np.pi
    d = np.stack([np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)], axis=-1)
    return texture(d)


def ncc(a, b, m):
    a, b = a[m] - a[m].mean(), b[m] - b[m].mean()
    return float((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum()))


def test_dual_matches_the_scene_and_a_one_degree_error_shows_at_the_seams():
    images, cams, rotations = rig()
    pano, coverage = cvomni.stitchPanorama(images, cams, rotations, PANO, return_coverage=True)
    assert pano.shape == (PANO[1], PANO[0]) and pano.dtype == np.float32
    assert coverage.dtype == np.uint8 and (coverage > 0).all()
    h = PANO[1]
    band = coverage >= 2
    band[: h // 6] = band[-h // 6:] = False  # the checker's cells vanish at the poles
    assert band.sum() > 1000
    assert ncc(pano, direct_panorama(), band) > 0.97
    # camera 1 turned by 1 degree about the vertical: a double image in the band
    t = np.radians(1.0)
    Ry = np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])
    off = cvomni.stitchPanorama(images, cams, [rotations[0], Ry @ rotations[1]], PANO)
    assert ncc(off, pano, band) < 0.95


def test_masks_and_dtypes():
    images, cams, rotations = rig()
    u8 = [np.round(255 * im).astype(np.uint8) for im in images]
    # something else (the rig's body, say) in camera 0's left rim, where camera 1 sees the scene too; masked out
    u8[0][:, :30] = 255
    mask = np.ones((SIZE, SIZE), bool)
    mask[:, :30] = False
    pano, coverage = cvomni.stitchPanorama(u8, cams, rotations, PANO, masks=[mask, None], return_coverage=True)
    assert pano.dtype == np.uint8 and (coverage > 0).all()
    unmasked, band = cvomni.stitchPanorama(u8, cams, rotations, PANO, return_coverage=True)
    band = band >= 2
    h = PANO[1]
    band[: h // 6] = band[-h // 6:] = False
    band[:, PANO[0] // 2:] = False  # camera 0's left (-x) is the seam at longitude -90 degrees
    assert ncc(pano.astype(float), direct_panorama(), band) > 0.97
    assert ncc(unmasked.astype(float), direct_panorama(), band) < 0.9


def test_bad_input_is_a_clear_error():
    images, cams, rotations = rig()
    with pytest.raises(ValueError, match="2 images, 1 cameras"):
        cvomni.stitchPanorama(images, cams[:1], rotations, PANO)
    with pytest.raises(ValueError, match=r"\(2h, h\)"):
        cvomni.stitchPanorama(images, cams, rotations, (600, 320))
    with pytest.raises(ValueError, match=r"R_cr\[1\] must be a rotation"):
        cvomni.stitchPanorama(images, cams, [rotations[0], 2 * rotations[1]], PANO)
    with pytest.raises(ValueError, match=r"R_cr\[0\] must have shape \(3, 3\)"):
        cvomni.stitchPanorama(images, cams, [np.eye(2), rotations[1]], PANO)
    with pytest.raises(TypeError, match=r"images\[1\]"):
        cvomni.stitchPanorama([images[0], images[1].astype(np.int32)], cams, rotations, PANO)
    with pytest.raises(ValueError, match="mask 0 must be CV_8UC1 of its image's size"):
        cvomni.stitchPanorama(images, cams, rotations, PANO, masks=[np.ones((10, 10), bool), None])
    with pytest.raises(ValueError, match="blendWidth"):
        cvomni.stitchPanorama(images, cams, rotations, PANO, blendWidth=-1)
