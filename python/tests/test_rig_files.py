"""Rig files from Python: readRig / writeRig in cvomni's rig file, Basalt's calib.json and Kalibr's camchain.

Round trips to 1e-9; the transforms read back by readers written again here (json and yaml, as Basalt's cereal
archive and Kalibr's ConfigReader load them) map a point of one camera's frame where the rig's R_cr, t_cr put it; bad
files give a ValueError naming the file and the key."""

import json
import re

import numpy as np
import pytest

import cvomni


def rotation(rx, ry, rz):
    """Rodrigues' formula, written again."""
    r = np.array([rx, ry, rz], float)
    angle = np.linalg.norm(r)
    k = r / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def quaternion_matrix(qx, qy, qz, qw):
    """The rotation of a unit quaternion (Hamilton, w last as Eigen and Sophus store it)."""
    return np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
        [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
        [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)],
    ])


@pytest.fixture
def rig():
    kb = cvomni.OmniCamera.fromModel("kb", [301.25, 300.75, 640.5, 480.25, -0.0123, 0.00456, -7.89e-4, 1.2e-5],
                                     1280, 960)
    ds = cvomni.OmniCamera.fromModel("ds", [290.5, 291.25, 639.75, 479.125, -0.21, 0.57], 1280, 960)
    eucm = cvomni.OmniCamera.fromModel("eucm", [410.5, 409.75, 641.3, 478.9, 0.61, 1.07], 1280, 960)
    return [cvomni.RigCameraCalibration("front", kb),
            cvomni.RigCameraCalibration("left", ds, rotation(0.05, 1.55, -0.02), [0.081, -0.003, 0.079]),
            cvomni.RigCameraCalibration("back", eucm, rotation(-0.1, 2.6, 0.3), [0.012, 0.01, 0.16])]


def test_rig_file_formats():
    assert cvomni.rigFileFormats() == ["cvomni", "basalt", "kalibr"]


@pytest.mark.parametrize("fmt", ["cvomni", "basalt", "kalibr"])
def test_round_trip(rig, tmp_path, fmt):
    path = tmp_path / f"rig.{fmt}"
    reports = cvomni.writeRig(rig, path, fmt)
    assert [r["model"] for r in reports] == ["kb", "ds", "eucm"]
    assert all(r["maxAngularErrorDeg"] == 0 and r["format"] == fmt for r in reports)
    back = cvomni.readRig(path)
    assert len(back) == 3
    for a, b in zip(rig, back):
        assert b.camera.model == a.camera.model
        np.testing.assert_allclose(b.camera.params, a.camera.params, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(b.R_cr, a.R_cr, rtol=0, atol=1e-9)
        np.testing.assert_allclose(b.t_cr, a.t_cr, rtol=0, atol=1e-9)
        assert b.extrinsicKnown
    assert [c.name for c in back] == (["front", "left", "back"] if fmt == "cvomni" else ["cam0", "cam1", "cam2"])
    assert np.isinf(back[1].rotationStdDev)  # the file does not say


def test_basalt_T_imu_cam_maps_camera_points_into_the_rig(rig, tmp_path):
    cvomni.writeRig(rig, tmp_path / "calib.json", "basalt")
    v = json.loads((tmp_path / "calib.json").read_text())["value0"]
    assert list(v) == ["T_imu_cam", "intrinsics", "resolution", "calib_accel_bias", "calib_gyro_bias",
                       "imu_update_rate", "accel_noise_std", "gyro_noise_std", "accel_bias_std", "gyro_bias_std",
                       "T_mocap_world", "T_imu_marker", "mocap_time_offset_ns", "mocap_to_imu_offset_ns",
                       "cam_time_offset_ns", "vignette"]
    assert [c["camera_type"] for c in v["intrinsics"]] == ["kb4", "ds", "eucm"]
    assert v["resolution"] == [[1280, 960]] * 3
    assert v["intrinsics"][2]["intrinsics"]["cx"] == pytest.approx(641.3 - 0.5, abs=1e-12)  # integer pixel centres
    X_rig = np.array([0.4, -1.3, 2.2])
    for c, T in zip(rig, v["T_imu_cam"]):
        q = np.array([T["qx"], T["qy"], T["qz"], T["qw"]])
        assert np.linalg.norm(q) == pytest.approx(1, abs=1e-12)
        X_cam = c.R_cr @ X_rig + c.t_cr  # X_cam = R_cr X_rig + t_cr
        X_imu = quaternion_matrix(*q) @ X_cam + np.array([T["px"], T["py"], T["pz"]])  # p_i = T_i_c p_c
        np.testing.assert_allclose(X_imu, X_rig, rtol=0, atol=1e-12)


def test_kalibr_T_cn_cnm1_maps_camera_n_minus_1_into_camera_n(rig, tmp_path):
    yaml = pytest.importorskip("yaml")
    cvomni.writeRig(rig, tmp_path / "camchain.yaml", "kalibr")
    chain = yaml.safe_load((tmp_path / "camchain.yaml").read_text())  # what Kalibr's ConfigReader loads
    assert list(chain) == ["cam0", "cam1", "cam2"]
    assert "T_cn_cnm1" not in chain["cam0"]
    for n, cam in enumerate(chain.values()):
        # Kalibr's checks: float intrinsics, int resolution, overlaps within the chain, a string rostopic.
        assert all(isinstance(x, float) for x in cam["intrinsics"])
        assert all(isinstance(x, int) for x in cam["resolution"])
        assert all(isinstance(i, int) and 0 <= i < 3 and i != n for i in cam["cam_overlaps"])
        assert cam["rostopic"] == f"/cam{n}/image_raw"
    assert [c["camera_model"] for c in chain.values()] == ["pinhole", "ds", "eucm"]
    assert chain["cam0"]["distortion_model"] == "equidistant"
    X_rig = np.array([0.4, -1.3, 2.2])
    for n in (1, 2):
        T = np.array(chain[f"cam{n}"]["T_cn_cnm1"])
        assert T.shape == (4, 4) and list(T[3]) == [0, 0, 0, 1]
        X_prev = rig[n - 1].R_cr @ X_rig + rig[n - 1].t_cr
        X_n = rig[n].R_cr @ X_rig + rig[n].t_cr
        np.testing.assert_allclose(T[:3, :3] @ X_prev + T[:3, 3], X_n, rtol=0, atol=1e-12)


def test_a_lens_the_format_does_not_hold_is_fitted(rig, tmp_path):
    division = cvomni.OmniCamera(1.7, -0.14, (640.5, 480.25), 470.0, 183.0, 470.0)
    division.width, division.height = 1280, 960
    two = [rig[0], cvomni.RigCameraCalibration("left", division, rig[1].R_cr, rig[1].t_cr)]
    reports = cvomni.writeRig(two, tmp_path / "calib.json", "basalt")
    assert reports[0]["maxAngularErrorDeg"] == 0
    assert reports[1]["model"] == "kb" and 0 < reports[1]["maxAngularErrorDeg"] < 0.01
    back = cvomni.readRig(tmp_path / "calib.json", "basalt")
    assert cvomni.maxRayAngleBetween(division, back[1].camera) <= reports[1]["maxAngularErrorDeg"] + 0.005


def test_bad_rigs(rig, tmp_path):
    path = tmp_path / "camchain.yaml"
    with pytest.raises(ValueError, match="format 'ocamcalib' holds one camera and no pose in a rig"):
        cvomni.writeRig(rig, path, "ocamcalib")
    with pytest.raises(TypeError, match="rig must be a RigCalibration or a list of RigCameraCalibration"):
        cvomni.writeRig("cam0", path, "kalibr")
    with pytest.raises(TypeError, match=r"rig\[1\] must be a RigCameraCalibration"):
        cvomni.writeRig([rig[0], rig[1].camera], path, "kalibr")
    unknown = cvomni.RigCameraCalibration("back", rig[2].camera, extrinsicKnown=False)
    with pytest.raises(ValueError, match=r"camera 2 \('back'\): its pose in the rig is unknown"):
        cvomni.writeRig([rig[0], rig[1], unknown], path, "kalibr")
    with pytest.raises(ValueError, match=r"camera 1 \('left'\): R_cr is not a rotation"):
        cvomni.writeRig([rig[0], cvomni.RigCameraCalibration("left", rig[1].camera, 1.01 * np.eye(3))], path,
                        "basalt")
    with pytest.raises(ValueError, match="R_cr must have shape"):
        cvomni.RigCameraCalibration("left", rig[1].camera, np.eye(2))
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []  # no temporary left behind


@pytest.mark.parametrize("fmt, edit, key, what", [
    ("kalibr", lambda t: t[:t.index("cam1:")] + t[t.index("cam2:"):], "cam1", "the file has cam2"),
    ("kalibr", lambda t: t.replace("  - [", "  - [0.5, ", 1), "cam1.T_cn_cnm1[0]", "not a row of 4 numbers"),
    ("kalibr", lambda t: t.replace("\n  - [0.0, 0.0, 0.0, 1.0]", "\n  - [0.0, 0.0, 0.0, 3.0]", 1),
     "cam1.T_cn_cnm1[3]", "not [0, 0, 0, 1]"),
    ("basalt", lambda t: json.dumps({"value0": {**json.loads(t)["value0"],
                                                "T_imu_cam": json.loads(t)["value0"]["T_imu_cam"][:2]}}),
     "value0.T_imu_cam", "one pose per camera of value0.intrinsics (3), got 2"),
    ("basalt", lambda t: t.replace('"qw": 1.0', '"qw": 2.0', 1), "value0.T_imu_cam[0]", "not 1: not a rotation"),
    ("cvomni", lambda t: json.dumps({"rig": [{**c, "R_cr": (2 * np.asarray(c["R_cr"])).tolist()}
                                             for c in json.loads(t)["rig"]]}), "rig[0].R_cr", "not a rotation"),
    ("cvomni", lambda t: json.dumps({"rig": json.loads(t)["rig"] + [{"name": "x"}]}), "rig[3].camera", "missing"),
])
def test_bad_files_name_the_file_and_the_key(rig, tmp_path, fmt, edit, key, what):
    good = tmp_path / "good"
    cvomni.writeRig(rig, good, fmt)
    bad = tmp_path / "bad"
    bad.write_text(edit(good.read_text()))
    with pytest.raises(ValueError, match=re.escape(f"'{bad}': key '{key}'")) as e:
        cvomni.readRig(bad)
    assert what in str(e.value)


def test_nan_in_a_kalibr_transform(rig, tmp_path):
    cvomni.writeRig(rig, tmp_path / "camchain.yaml", "kalibr")
    text = (tmp_path / "camchain.yaml").read_text()
    row = text.index("  - [", text.index("cam2:"))
    (tmp_path / "nan.yaml").write_text(text[:row] + "  - [.nan" + text[text.index(",", row):])
    with pytest.raises(ValueError, match=r"key 'cam2.T_cn_cnm1\[0\]\[0\]': '.nan' is not finite"):
        cvomni.readRig(tmp_path / "nan.yaml")


def test_a_missing_rig_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        cvomni.readRig(tmp_path / "nope.json")
