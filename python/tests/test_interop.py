"""readCamera / writeCamera: the files cvomni writes are read by the tools themselves (pycolmap, OpenCV's omnidir
and fisheye modules from opencv-contrib-python-headless) and by reference implementations written again here from
each format's paper or source (double sphere, extended unified, Kannala-Brandt, Mei's unified + radtan, OCamCalib's
cam2world / world2cam, WoodScape's projection.py). Over the part of the view field each target holds, their rays
agree with cvomni's to within the error writeCamera reports plus 0.005 degrees; a control with the principal point
moved by half a pixel (the pixel-convention mistake) fails the same check. Round trips agree to 1e-9, bad files give
errors naming the file and the key, and a failed write leaves nothing behind."""

import json
import math

import numpy as np
import pytest

import cvomni

cv2 = pytest.importorskip("cv2")
TOL = 0.005  # degrees on top of the reported error


@pytest.fixture
def lens():
    """A harder 183-degree division lens, b R^2 = -0.14, a full circle in a 4:3 image."""
    radius, scale = 470.0, 1000.0
    b = -0.14 / (radius / scale) ** 2
    cam = cvomni.OmniCamera.fromFieldOfView(center=(640.5, 480.25), radius=radius, fov=183.0, b=b, scale=scale)
    cam.width, cam.height = 1280, 960
    return cam


def view_field_pixels(cam, n=41):
    """Pixels of a polar grid over the view field, and their cvomni rays."""
    rho = np.linspace(0.0, cam.radius * (1 - 1e-9), n)
    phi = np.linspace(0.0, 2 * np.pi, 4 * n, endpoint=False)
    R, P = np.meshgrid(rho, phi)
    px = np.stack([cam.center[0] + R.ravel() * np.cos(P.ravel()), cam.center[1] + R.ravel() * np.sin(P.ravel())], 1)
    rays, mask = cam.pixelsToRays(px, return_mask=True)
    keep = mask.ravel() > 0
    return px[keep], rays[keep]


def angles_deg(a, b):
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1)))


def off_axis_deg(rays):
    return np.degrees(np.arccos(np.clip(rays[:, 2] / np.linalg.norm(rays, axis=1), -1, 1)))


def held_part(px, rays, limit_deg):
    keep = off_axis_deg(rays) <= limit_deg
    assert keep.sum() > 100
    return px[keep], rays[keep]


def check_rays(reference_rays, cvomni_rays, report):
    err = angles_deg(reference_rays, cvomni_rays)
    assert np.all(np.isfinite(err))
    assert err.max() <= report["maxAngularErrorDeg"] + TOL, (err.max(), report)
    return err.max()


def check_projection(cam, project, px, rays, report):
    """project: rays -> cvomni-convention pixels of the consumer; the ray of that pixel under cvomni is compared."""
    back = cam.pixelsToRays(project(rays))
    return check_rays(back, rays, report)


# ---------------------------------------------------------------------------------------------------------------
# Real consumers


def test_colmap_cameras_txt_is_read_by_pycolmap(lens, tmp_path):
    pycolmap = pytest.importorskip("pycolmap")
    rep = cvomni.exportCamera(lens, tmp_path / "cameras.txt", "colmap")
    assert rep["model"] == "kb" and rep["heldAngleDeg"] <= 90.0
    (tmp_path / "images.txt").write_text("")
    (tmp_path / "points3D.txt").write_text("")
    rec = pycolmap.Reconstruction(str(tmp_path))
    cam = rec.cameras[1]
    assert cam.model.name == "OPENCV_FISHEYE" and (cam.width, cam.height) == (1280, 960)
    px, rays = held_part(*view_field_pixels(lens), min(rep["heldAngleDeg"], 89.0))
    xy = cam.cam_from_img(px)  # COLMAP: pixel centres at +0.5 as cvomni's
    colmap_rays = np.column_stack([xy, np.ones(len(xy))])
    check_rays(colmap_rays, rays, rep)
    # control: the same check fails when the principal point is half a pixel off (OpenCV's convention)
    cam.principal_point_x -= 0.5
    xy = cam.cam_from_img(px)
    assert angles_deg(np.column_stack([xy, np.ones(len(xy))]), rays).max() > rep["maxAngularErrorDeg"] + TOL


def read_omnidir(path):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    K = fs.getNode("camera_matrix").mat()
    D = fs.getNode("distortion_coefficients").mat().reshape(1, 4)
    xi = np.array([[fs.getNode("xi").real()]])
    return K, D, xi


def test_opencv_omnidir_yaml_is_read_by_cv2_omnidir(lens, tmp_path):
    rep = cvomni.exportCamera(lens, tmp_path / "omnidir.yml", "opencv-omnidir")
    assert rep["model"] == "mei" and rep["heldAngleDeg"] == pytest.approx(lens.fov / 2)
    K, D, xi = read_omnidir(tmp_path / "omnidir.yml")
    px, rays = view_field_pixels(lens)

    def project(r):
        out, _ = cv2.omnidir.projectPoints(r.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, float(xi[0, 0]), D)
        return out.reshape(-1, 2) + 0.5  # OpenCV's integer pixel centres -> cvomni's

    check_projection(lens, project, px, rays, rep)
    # undistortPoints returns pinhole coordinates: rays in front only (below 90 degrees)
    pf, rf = held_part(px, rays, 85.0)
    und = cv2.omnidir.undistortPoints((pf - 0.5).reshape(-1, 1, 2), K, D, xi, np.eye(3)).reshape(-1, 2)
    check_rays(np.column_stack([und, np.ones(len(und))]), rf, rep)
    # control
    K2 = K.copy()
    K2[0, 2] += 0.5
    out, _ = cv2.omnidir.projectPoints(rays.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K2, float(xi[0, 0]), D)
    assert angles_deg(lens.pixelsToRays(out.reshape(-1, 2) + 0.5), rays).max() > rep["maxAngularErrorDeg"] + TOL


def test_opencv_fisheye_yaml_is_read_by_cv2_fisheye(lens, tmp_path):
    rep = cvomni.exportCamera(lens, tmp_path / "fisheye.yml", "opencv-fisheye")
    assert rep["model"] == "kb" and rep["heldAngleDeg"] <= 90.0
    fs = cv2.FileStorage(str(tmp_path / "fisheye.yml"), cv2.FILE_STORAGE_READ)
    K, D = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat().reshape(4, 1)
    px, rays = held_part(*view_field_pixels(lens), rep["heldAngleDeg"] - 0.5)

    def project(r):
        out, _ = cv2.fisheye.projectPoints(r.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, D)
        return out.reshape(-1, 2) + 0.5

    check_projection(lens, project, px, rays, rep)
    und = cv2.fisheye.undistortPoints((px - 0.5).reshape(-1, 1, 2), K, D).reshape(-1, 2)
    check_rays(np.column_stack([und, np.ones(len(und))]), rays, rep)


# ---------------------------------------------------------------------------------------------------------------
# Reference implementations, written again from each format's paper or source (projection: ray -> file pixel)


def project_ds(r, fx, fy, cx, cy, xi, alpha):  # Usenko et al. 2018, eq. 40-43
    x, y, z = r.T
    d1 = np.sqrt(x * x + y * y + z * z)
    d2 = np.sqrt(x * x + y * y + (xi * d1 + z) ** 2)
    den = alpha * d2 + (1 - alpha) * (xi * d1 + z)
    return np.column_stack([fx * x / den + cx, fy * y / den + cy])


def project_eucm(r, fx, fy, cx, cy, alpha, beta):  # Khomutenko et al. 2016
    x, y, z = r.T
    d = np.sqrt(beta * (x * x + y * y) + z * z)
    den = alpha * d + (1 - alpha) * z
    return np.column_stack([fx * x / den + cx, fy * y / den + cy])


def project_kb(r, fx, fy, cx, cy, k1, k2, k3, k4):  # Kannala and Brandt 2006, 4 terms
    x, y, z = r.T
    rr = np.hypot(x, y)
    t = np.arctan2(rr, z)
    d = t * (1 + k1 * t**2 + k2 * t**4 + k3 * t**6 + k4 * t**8)
    s = np.where(rr > 0, d / np.maximum(rr, 1e-300), 1.0)
    return np.column_stack([fx * x * s + cx, fy * y * s + cy])


def project_mei(r, xi, fx, fy, cx, cy, k1, k2, p1, p2):  # Mei and Rives 2007: unified sphere, then radtan
    r = r / np.linalg.norm(r, axis=1, keepdims=True)
    mx, my = r[:, 0] / (r[:, 2] + xi), r[:, 1] / (r[:, 2] + xi)
    r2 = mx * mx + my * my
    rad = 1 + k1 * r2 + k2 * r2 * r2
    dx = mx * rad + 2 * p1 * mx * my + p2 * (r2 + 2 * mx * mx)
    dy = my * rad + p1 * (r2 + 2 * my * my) + 2 * p2 * mx * my
    return np.column_stack([fx * dx + cx, fy * dy + cy])


@pytest.mark.parametrize("model", ["kb", "ds", "eucm"])
def test_basalt_file_against_the_papers(lens, tmp_path, model):
    rep = cvomni.exportCamera(lens, tmp_path / "calib.json", "basalt", model=model)
    v = json.loads((tmp_path / "calib.json").read_text())["value0"]
    assert v["T_imu_cam"][0] == {"px": 0.0, "py": 0.0, "pz": 0.0, "qx": 0.0, "qy": 0.0, "qz": 0.0, "qw": 1.0}
    assert v["resolution"] == [[1280, 960]]
    c = v["intrinsics"][0]
    assert c["camera_type"] == {"kb": "kb4", "ds": "ds", "eucm": "eucm"}[model]
    k = c["intrinsics"]
    px, rays = view_field_pixels(lens)
    if model == "kb":
        f = lambda r: project_kb(r, k["fx"], k["fy"], k["cx"], k["cy"], k["k1"], k["k2"], k["k3"], k["k4"])
    elif model == "ds":
        f = lambda r: project_ds(r, k["fx"], k["fy"], k["cx"], k["cy"], k["xi"], k["alpha"])
    else:
        f = lambda r: project_eucm(r, k["fx"], k["fy"], k["cx"], k["cy"], k["alpha"], k["beta"])
    check_projection(lens, lambda r: f(r) + 0.5, px, rays, rep)  # Basalt: integer pixel centres


@pytest.mark.parametrize("model", ["mei", "ds", "eucm", "kb"])
def test_kalibr_camchain_against_the_papers(lens, tmp_path, model):
    yaml = pytest.importorskip("yaml")
    rep = cvomni.exportCamera(lens, tmp_path / "camchain.yaml", "kalibr", model=model)
    c = yaml.safe_load((tmp_path / "camchain.yaml").read_text())["cam0"]  # what Kalibr's ConfigReader loads
    i, d = c["intrinsics"], c["distortion_coeffs"]
    assert c["resolution"] == [1280, 960]
    px, rays = view_field_pixels(lens)
    if model == "mei":
        assert (c["camera_model"], c["distortion_model"]) == ("omni", "radtan")
        f = lambda r: project_mei(r, *i, *d)
    elif model == "ds":
        assert (c["camera_model"], c["distortion_model"]) == ("ds", "none")
        f = lambda r: project_ds(r, i[2], i[3], i[4], i[5], i[0], i[1])
    elif model == "eucm":
        assert (c["camera_model"], c["distortion_model"]) == ("eucm", "none")
        f = lambda r: project_eucm(r, i[2], i[3], i[4], i[5], i[0], i[1])
    else:
        assert (c["camera_model"], c["distortion_model"]) == ("pinhole", "equidistant")
        assert rep["heldAngleDeg"] <= 90.0
        px, rays = held_part(px, rays, 89.0)
        f = lambda r: project_kb(r, *i, *d)
    check_projection(lens, lambda r: f(r) + 0.5, px, rays, rep)


def read_ocam(path):
    lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    pol = [float(x) for x in lines[0].split()[1:]]
    invpol = [float(x) for x in lines[1].split()[1:]]
    xc, yc = (float(x) for x in lines[2].split())
    c, d, e = (float(x) for x in lines[3].split())
    h, w = (int(x) for x in lines[4].split())
    return pol, invpol, xc, yc, c, d, e, h, w


def test_ocamcalib_file_against_scaramuzzas_code(lens, tmp_path):
    rep = cvomni.exportCamera(lens, tmp_path / "calib_results.txt", "ocamcalib")
    text = (tmp_path / "calib_results.txt").read_text()
    assert '#center: "row" and "column", starting from 0 (C convention)' in text
    pol, invpol, xc, yc, c, d, e, h, w = read_ocam(tmp_path / "calib_results.txt")
    assert (h, w) == (960, 1280) and pol[0] < 0
    px, rays = view_field_pixels(lens)
    # cam2world (ocam_functions.cpp): point2D = (row, col), 0-based
    row, col = px[:, 1] - 0.5, px[:, 0] - 0.5
    inv = 1.0 / (c - d * e)
    xp = inv * ((row - xc) - d * (col - yc))
    yp = inv * (-e * (row - xc) + c * (col - yc))
    z = np.polyval(pol[::-1], np.hypot(xp, yp))
    ocam = np.column_stack([xp, yp, z])  # OCamCalib frame: x down the rows, y along the columns, z backwards
    check_rays(np.column_stack([ocam[:, 1], ocam[:, 0], -ocam[:, 2]]), rays, rep)
    # world2cam (the inverse polynomial of the file): within a few hundredths of a degree
    X, Y, Z = rays[:, 1], rays[:, 0], -rays[:, 2]
    nrm = np.hypot(X, Y)
    rho = np.polyval(invpol[::-1], np.arctan(Z / np.maximum(nrm, 1e-12)))
    x, y = X / np.maximum(nrm, 1e-12) * rho, Y / np.maximum(nrm, 1e-12) * rho
    back, inside = lens.pixelsToRays(np.column_stack([x * e + y + yc, x * c + y * d + xc]) + 0.5, return_mask=True)
    inside = inside.ravel() > 0
    # a rim ray's pixel may land a hair past the view field, where the camera has no ray
    assert inside[off_axis_deg(rays) < off_axis_deg(rays).max() - 0.1].all()
    assert angles_deg(back[inside], rays[inside])[nrm[inside] > 1e-9].max() < 0.05


def test_woodscape_file_against_its_projection_py(lens, tmp_path):
    rep = cvomni.exportCamera(lens, tmp_path / "FV.json", "woodscape")
    j = json.loads((tmp_path / "FV.json").read_text())
    i = j["intrinsic"]
    assert i["model"] == "radial_poly" and i["poly_order"] == 4 and (i["width"], i["height"]) == (1280.0, 960.0)
    px, rays = view_field_pixels(lens)

    def project(r):  # WoodScape scripts/calibration/projection.py
        chi = np.hypot(r[:, 0], r[:, 1])
        theta = np.pi / 2 - np.arctan2(r[:, 2], chi)
        rho = i["k1"] * theta + i["k2"] * theta**2 + i["k3"] * theta**3 + i["k4"] * theta**4
        s = np.where(chi > 0, rho / np.maximum(chi, 1e-300), 0.0)
        pp = np.array([i["width"] / 2 + i["cx_offset"] - 0.5, i["height"] / 2 + i["cy_offset"] - 0.5])
        return np.column_stack([s * r[:, 0], i["aspect_ratio"] * s * r[:, 1]]) + pp + 0.5

    check_projection(lens, project, px, rays, rep)


# ---------------------------------------------------------------------------------------------------------------
# Round trips, conventions, errors

FORMATS = ["cvomni", "basalt", "kalibr", "ocamcalib", "opencv-omnidir", "opencv-fisheye", "colmap", "woodscape"]


@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_of_each_format(lens, tmp_path, fmt):
    assert fmt in cvomni.cameraFileFormats()
    cvomni.writeCamera(lens, tmp_path / "a", fmt)
    a = cvomni.readCamera(tmp_path / "a")  # detected from the content
    assert a.model == (lens.model if fmt == "cvomni" else cvomni.cameraFileFormatModels(fmt)[0])
    assert cvomni.writeCamera(a, tmp_path / "b", fmt) == 0.0
    b = cvomni.readCamera(tmp_path / "b", fmt)
    assert b.model == a.model and (b.width, b.height) == (1280, 960)
    np.testing.assert_allclose(b.params, a.params, rtol=1e-9, atol=1e-9)


def test_cvomni_file_keeps_the_camera(lens, tmp_path):
    assert cvomni.writeCamera(lens, tmp_path / "calib.json", "cvomni") == 0.0
    back = cvomni.readCamera(tmp_path / "calib.json")
    assert (back.a, back.b, back.center, back.radius, back.fov) == (lens.a, lens.b, lens.center, lens.radius,
                                                                    lens.fov)


def test_a_model_the_format_does_not_hold(lens, tmp_path):
    with pytest.raises(ValueError, match="does not hold the model 'ds'"):
        cvomni.writeCamera(lens, tmp_path / "x.txt", "colmap", model="ds")
    assert list(tmp_path.iterdir()) == []


def test_unknown_format_and_missing_file(lens, tmp_path):
    with pytest.raises(ValueError, match="unknown camera file format 'matlab'"):
        cvomni.writeCamera(lens, tmp_path / "x", "matlab")
    with pytest.raises(FileNotFoundError, match="nope.json"):
        cvomni.readCamera(tmp_path / "nope.json")
    (tmp_path / "x.txt").write_text("hello\n")
    with pytest.raises(ValueError, match="x.txt.*not a camera file of a known format"):
        cvomni.readCamera(tmp_path / "x.txt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.txt"]


@pytest.mark.parametrize("fmt,old,new,key", [
    ("basalt", '"fy"', '"f_y"', "value0.intrinsics[0].intrinsics.fy"),
    ("basalt", '"kb4"', '"pinhole"', "camera_type"),
    ("kalibr", "intrinsics:", "intrinsic:", "cam0.intrinsics"),
    ("woodscape", '"k2"', '"kk2"', "intrinsic.k2"),
    ("opencv-omnidir", "xi:", "chi:", "xi"),
    ("colmap", "OPENCV_FISHEYE", "FOV", "line 4"),
])
def test_bad_files_name_the_file_and_the_key(lens, tmp_path, fmt, old, new, key):
    p = tmp_path / "cam.file"
    cvomni.writeCamera(lens, p, fmt)
    p.write_text(p.read_text().replace(old, new, 1))
    with pytest.raises(ValueError) as e:
        cvomni.readCamera(p, fmt)
    assert str(p) in str(e.value) and key in str(e.value)


def test_nan_and_truncated_files(lens, tmp_path):
    p = tmp_path / "cameras.txt"
    cvomni.writeCamera(lens, p, "colmap")
    text = p.read_text()
    fields = text.splitlines()[-1].split()
    p.write_text(text.replace(fields[8], "nan"))
    with pytest.raises(ValueError, match="not finite"):
        cvomni.readCamera(p)
    p.write_text(text[: len(text) // 2])
    with pytest.raises(ValueError, match="cameras.txt"):
        cvomni.readCamera(p, "colmap")


def test_index_picks_a_camera_of_a_rig(tmp_path):
    p = tmp_path / "camchain.yaml"
    p.write_text("cam0:\n  camera_model: ds\n  distortion_coeffs: []\n  distortion_model: none\n"
                 "  intrinsics: [-0.2, 0.57, 290.0, 291.0, 639.0, 479.0]\n  resolution: [1280, 960]\n"
                 "cam1:\n  T_cn_cnm1:\n  - [1.0, 0.0, 0.0, 0.1]\n  - [0.0, 1.0, 0.0, 0.0]\n  - [0.0, 0.0, 1.0, 0.0]\n"
                 "  - [0.0, 0.0, 0.0, 1.0]\n  camera_model: eucm\n  distortion_coeffs: []\n  distortion_model: none\n"
                 "  intrinsics: [0.6, 1.1, 400.0, 401.0, 639.0, 479.0]\n  resolution: [1280, 960]\n")
    assert cvomni.readCamera(p, index=0).model == "ds"
    c1 = cvomni.readCamera(p, "kalibr", 1)
    assert c1.model == "eucm" and c1.params[2] == 639.5
    with pytest.raises(ValueError, match="camera index 2 is past the file's 2 camera"):
        cvomni.readCamera(p, index=2)


def test_write_failure_leaves_the_old_file(lens, tmp_path):
    p = tmp_path / "calib.json"
    p.write_text("old")
    with pytest.raises(ValueError):
        cvomni.writeCamera(lens, p, "kalibr", model="ocam")
    assert p.read_text() == "old" and sorted(x.name for x in tmp_path.iterdir()) == ["calib.json"]
    with pytest.raises(ValueError, match="no_such_dir"):
        cvomni.writeCamera(lens, tmp_path / "no_such_dir" / "c.json", "cvomni")


# ---------------------------------------------------------------------------------------------------------------
# Fit error against the best fit each model allows, on the harder lens (b R^2 = -0.14)

# The best fit each model allows of that lens's theta(r), by a multi-start least-squares fit (degrees, measured
# outside cvomni when the bounds were set); cvomni's fit must be within 25 % of it or 0.01 degrees.
BEST_FIT_DEG = {"ds": 0.32, "eucm": 0.14, "mei": 0.03, "radial_poly": 0.009}


@pytest.mark.parametrize("fmt,model", [(f, m) for f in ("basalt", "kalibr", "ocamcalib", "opencv-omnidir",
                                                        "opencv-fisheye", "colmap", "woodscape")
                                       for m in cvomni.cameraFileFormatModels(f)])
def test_fit_error_of_each_format_and_model(lens, tmp_path, fmt, model):
    rep = cvomni.exportCamera(lens, tmp_path / "cam", fmt, model=model)
    err = rep["maxAngularErrorDeg"]
    assert np.isfinite(err) and err >= 0
    if model in ("kb", "ocam"):
        assert err <= 0.02, rep
    else:
        assert err <= max(1.25 * BEST_FIT_DEG[model], BEST_FIT_DEG[model] + 0.01), rep
    # the angle held: the whole field, but below 90 degrees for the formats whose tool maps a plane
    below_90 = fmt in ("opencv-fisheye", "colmap") or (fmt == "kalibr" and model == "kb")
    assert rep["heldAngleDeg"] == pytest.approx(90.0 if below_90 else lens.fov / 2, abs=0.5), rep
