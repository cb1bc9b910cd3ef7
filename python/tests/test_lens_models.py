"""The lens models of OmniCamera from Python: construction, rays, the parameters, pickling, readCamera and
convertCamera, with the double-sphere projection written again here from its paper (Usenko et al. 2018)."""

import json
import pickle

import numpy as np
import pytest

import cvomni

TUMVI_DS = [158.286, 158.274, 255.461, 257.389, -0.17213, 0.59312]  # Basalt's file, cx, cy + 0.5 (pixel centres)


def ds_project(p, X):
    fx, fy, cx, cy, xi, alpha = p
    x, y, z = X.T
    d1 = np.sqrt(x * x + y * y + z * z)
    k = xi * d1 + z
    d2 = np.sqrt(x * x + y * y + k * k)
    den = alpha * d2 + (1 - alpha) * k
    return np.stack([fx * x / den + cx, fy * y / den + cy], axis=1)


def field_points(cam, n=400, seed=0):
    rng = np.random.default_rng(seed)
    r = cam.radius * np.sqrt(rng.uniform(0, 1, n))
    phi = rng.uniform(0, 2 * np.pi, n)
    return np.stack([cam.center[0] + r * np.cos(phi), cam.center[1] + r * np.sin(phi)], axis=1)


def test_double_sphere_rays_follow_the_paper_past_90_degrees():
    cam = cvomni.OmniCamera.fromModel("ds", TUMVI_DS, 512, 512, fov=195)
    assert cam.model == "ds" and cam.params == pytest.approx(TUMVI_DS) and (cam.width, cam.height) == (512, 512)
    assert cam.fov == pytest.approx(195, abs=1e-9)
    px = field_points(cam)
    rays, mask = cam.pixelsToRays(px, return_mask=True)
    assert mask.all()
    assert np.degrees(np.arccos(rays[:, 2])).max() > 90
    np.testing.assert_allclose(ds_project(TUMVI_DS, rays * 3.0), px, atol=1e-7)
    np.testing.assert_allclose(cam.raysToPixels(rays), px, atol=1e-9)


@pytest.mark.parametrize("model,params,size", [
    ("kb", [190.97, 191.2, 254.93, 256.9, 0.0034823, 0.000715, -0.0020532, 0.00020293], (512, 512)),
    ("eucm", [157.98, 157.97, 254.98, 256.89, 0.5973, 1.1206], (512, 512)),
    ("mei", [1.6, 690, 700, 0.5, 321, 242, -0.2, 0.05, 0.001, -0.0008], (640, 480)),
    ("radial_poly", [339.749, -31.988, 48.275, -7.201, 3.942, -3.093, 1.0], (1280, 966)),
    ("division", [3.3, -0.4], (1024, 1024)),
])
def test_every_model_round_trips_and_pickles(model, params, size):
    cam = cvomni.OmniCamera.from_model(model, params, *size)
    px = field_points(cam, 200)
    rays = cam.pixelsToRays(px)
    np.testing.assert_allclose(cam.raysToPixels(rays), px, atol=1e-9)
    again = pickle.loads(pickle.dumps(cam))
    assert again == cam and again.model == model
    assert model in repr(cam) or model == "division"
    assert cam.params == pytest.approx(params)


def test_bad_models_and_parameters_raise_value_errors():
    with pytest.raises(ValueError, match="unknown lens model 'fisheye'"):
        cvomni.OmniCamera.fromModel("fisheye", [1, 2], 100, 100)
    with pytest.raises(ValueError, match="takes 6 parameters"):
        cvomni.OmniCamera.fromModel("ds", TUMVI_DS[:5], 512, 512)
    with pytest.raises(ValueError, match="alpha must be finite"):
        cvomni.OmniCamera.fromModel("ds", TUMVI_DS[:5] + [float("nan")], 512, 512)
    with pytest.raises(TypeError):
        cvomni.OmniCamera.fromModel("ds", ["a"] * 6, 512, 512)
    cam = cvomni.OmniCamera.fromModel("ds", TUMVI_DS, 512, 512)
    with pytest.raises(ValueError, match="alpha must lie"):
        cam.params = TUMVI_DS[:5] + [3.0]
    assert cam.params == pytest.approx(TUMVI_DS)  # a rejected value leaves the camera as it was
    assert cvomni.lensModelParamNames("ds") == ["fx", "fy", "cx", "cy", "xi", "alpha"]
    assert set(cvomni.lensModelNames()) == {"division", "equidistant", "kb", "ds", "eucm", "mei", "ocam",
                                            "radial_poly"}


def test_convert_camera_reports_the_largest_ray_angle_it_measures():
    src = cvomni.OmniCamera.fromFieldOfView((512, 512), 490, 183.0, -0.14 / 0.49 ** 2)
    kb, err = cvomni.convertCamera(src, "kb")
    assert kb.model == "kb" and 0 < err <= 0.02
    # The error is the largest angle between the two cameras' rays: check it on points of our own.
    px = field_points(src, 2000, seed=3)
    a, b = src.pixelsToRays(px), kb.pixelsToRays(px)
    worst = np.degrees(np.arccos(np.clip((a * b).sum(1), -1, 1))).max()
    assert worst <= err + 1e-6
    assert worst > 0.5 * err  # not a loose bound
    same, zero = cvomni.convertCamera(src, "division")
    assert zero == 0 and same == src
    with pytest.raises(ValueError, match="unknown lens model"):
        cvomni.convertCamera(src, "pinhole")


def test_read_camera_reads_calib_json_and_rigs(tmp_path):
    cam = cvomni.OmniCamera.fromModel("ds", TUMVI_DS, 512, 512, fov=195)
    obj = {"model": "ds", "params": cam.params, "center": list(cam.center), "radius": cam.radius,
           "fov_deg": cam.fov, "width": 512, "height": 512}
    (tmp_path / "calib.json").write_text(json.dumps({"camera": obj}))
    back = cvomni.readCamera(str(tmp_path / "calib.json"))
    assert back.model == "ds" and back.params == pytest.approx(cam.params) and back.radius == cam.radius
    (tmp_path / "rig.json").write_text(json.dumps({"rig": [{"name": "a", "camera": obj}, {"name": "b", "camera": obj}]}))
    assert cvomni.readCamera(str(tmp_path / "rig.json"), index=1).model == "ds"
    with pytest.raises(ValueError, match="camera index 2 is past the file's 2 camera"):
        cvomni.readCamera(str(tmp_path / "rig.json"), index=2)
    # Old division files have no "model".
    (tmp_path / "old.json").write_text(json.dumps({"camera": {"a": 3.2, "b": -0.3, "scale": 1000, "center": [512, 512],
                                                              "radius": 490, "fov_deg": 183}}))
    assert cvomni.readCamera(str(tmp_path / "old.json")).model == "division"
    bad = dict(obj)
    del bad["params"]
    (tmp_path / "bad.json").write_text(json.dumps({"camera": bad}))
    with pytest.raises(ValueError, match=r"bad\.json': key 'camera\.params': missing"):
        cvomni.readCamera(str(tmp_path / "bad.json"))
    (tmp_path / "trunc.json").write_text(json.dumps({"camera": obj})[:40])
    with pytest.raises(ValueError, match="not valid JSON"):
        cvomni.readCamera(str(tmp_path / "trunc.json"))
    bad = dict(obj, params=cam.params[:5] + [float("nan")])
    (tmp_path / "nan.json").write_text(json.dumps({"camera": bad}).replace("NaN", "NaN"))
    with pytest.raises(ValueError):
        cvomni.readCamera(str(tmp_path / "nan.json"))
    with pytest.raises(FileNotFoundError, match="missing.json': no such file"):
        cvomni.readCamera(str(tmp_path / "missing.json"))
