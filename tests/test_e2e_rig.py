"""End to end: rendered rigs -> omni_calibrate --rig -> the rig's calib.json, against the renderer's ground truth.

Small renders (320 px, 1 sample per pixel) so that the tests are quick; the bounds are loose (the benchmark,
scripts/bench_rig.py, measures the accuracy at 640 px), but they fail on a wrong rig: a camera's lens off by
degrees, an extrinsic rotated the wrong way, a calib.json of another format."""

import json
import re
import shutil
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

import cvomni

SIZE = 320


def rotation_angle(R):
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))))


def render_rig(omni_render, out, rig, frames, extra=()):
    subprocess.run([omni_render, "--rig", rig, "--frames", str(frames), "--width", str(SIZE), "--spp", "1", "--quiet",
                    "--out", str(out), *extra], check=True, stdout=subprocess.DEVNULL)
    return Path(out)


def calibrate(omni_calibrate, rig, fov, out, *extra):
    return subprocess.run([omni_calibrate, "--rig", str(rig), "--fov", str(fov), "--out", str(out), *extra],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)


@pytest.fixture(scope="module")
def ring4(omni_render, omni_calibrate, tmp_path_factory):
    """ring4, one frame: rendered, calibrated from its images with --panorama and the rig's exports (the rig formats
    and one of one camera: COLMAP's cameras.txt, one per camera)."""
    root = tmp_path_factory.mktemp("ring4")
    out = render_rig(omni_render, root / "render", "ring4", 1)
    proc = calibrate(omni_calibrate, out / "images", 220, root / "calib.json", "--panorama", str(root / "pano"),
                     "--export", f"basalt:{root / 'basalt.json'}", "--export", f"kalibr:{root / 'camchain.yaml'}",
                     "--export", f"cvomni:{root / 'rig.json'}", "--export", f"colmap:{root / 'cameras.txt'}")
    assert proc.returncode == 0, proc.stderr
    return {"out": out, "root": root, "calib": root / "calib.json", "proc": proc}


@pytest.fixture(scope="module")
def dual(omni_render, omni_calibrate, tmp_path_factory):
    """dual, 3 frames of a u-shape: rendered, calibrated with --panorama."""
    root = tmp_path_factory.mktemp("dual")
    out = render_rig(omni_render, root / "render", "dual", 3, ["--motion", "u-shape", "--step", "0.1"])
    proc = calibrate(omni_calibrate, out / "images", 200, root / "calib.json", "--panorama", str(root / "pano"))
    assert proc.returncode == 0, proc.stderr
    return {"out": out, "root": root, "calib": root / "calib.json", "proc": proc}


def errors(out, calib):
    """Per camera: the lens's largest ray-angle error over the true view field and the extrinsic rotation error."""
    gt = json.loads((out / "ground_truth.json").read_text())
    est = json.loads(Path(calib).read_text())
    lens, rot = [], []
    for k, (g, e) in enumerate(zip(gt["rig"], est["rig"])):
        true = cvomni.readCamera(str(out / "ground_truth.json"), index=k)
        lens.append(cvomni.maxRayAngleBetween(true, cvomni.readCamera(str(calib), index=k)))
        rot.append(rotation_angle(np.asarray(e["R_cr"]) @ np.asarray(g["R_cr"]).T))
    return lens, rot


def test_ring4_one_frame_calib_json(ring4):
    calib = json.loads(ring4["calib"].read_text())
    assert list(calib) == ["rig", "frames", "pairs", "rms_px", "inliers"]
    assert [c["name"] for c in calib["rig"]] == ["cam0", "cam1", "cam2", "cam3"]
    for c in calib["rig"]:
        assert {"name", "camera", "R_cr", "t_cr", "extrinsic_known", "lens_std", "extrinsic_std", "inliers",
                "rms_px"} == set(c)
        assert c["extrinsic_known"] and c["camera"]["model"] == "division"
        assert c["camera"]["width"] == c["camera"]["height"] == SIZE
        R = np.asarray(c["R_cr"])
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
        assert set(c["lens_std"]) == {"fov_deg", "ray_angle_deg"}
    assert np.allclose(calib["rig"][0]["R_cr"], np.eye(3)) and np.allclose(calib["rig"][0]["t_cr"], 0)
    # the scale: camera 1 at --baseline (1 by default) from camera 0
    c1 = calib["rig"][1]
    assert abs(np.linalg.norm(np.asarray(c1["R_cr"]).T @ np.asarray(c1["t_cr"])) - 1.0) < 1e-6
    assert [f["name"] for f in calib["frames"]] == ["000000"]
    assert len(calib["frames"][0]["views"]) == 4
    # one instant: the six pairs of cameras
    assert sorted((p["camera_i"], p["camera_j"]) for p in calib["pairs"]) == [
        ("cam0", "cam1"), ("cam0", "cam2"), ("cam0", "cam3"), ("cam1", "cam2"), ("cam1", "cam3"), ("cam2", "cam3")]
    assert all(p["inliers"] >= 15 for p in calib["pairs"])
    # the summary on stdout, one line per camera
    assert [line.split(":")[0] for line in ring4["proc"].stdout.splitlines()] == ["cam0", "cam1", "cam2", "cam3"]


def test_ring4_exports(ring4):
    """--rig --export: the rig formats hold every camera with its pose of calib.json, each lens within the error
    printed; COLMAP's cameras.txt (one camera) is written once per camera, cameras_<camera>.txt."""
    root, calib = ring4["root"], ring4["calib"]
    rig = json.loads(calib.read_text())["rig"]
    stderr = ring4["proc"].stderr
    for fmt, name in [("basalt", "basalt.json"), ("kalibr", "camchain.yaml"), ("cvomni", "rig.json")]:
        assert f"exported {root / name} ({fmt}, 4 cameras with their poses in the rig)" in stderr, stderr
        back = cvomni.readRig(root / name, fmt)
        assert len(back) == 4
        for k, (c, b) in enumerate(zip(rig, back)):
            np.testing.assert_allclose(b.R_cr, c["R_cr"], rtol=0, atol=1e-9)
            np.testing.assert_allclose(b.t_cr, c["t_cr"], rtol=0, atol=1e-9)
            lens = cvomni.readCamera(calib, index=k)
            line = re.search(rf"^omni_calibrate:   {c['name']}: model (\w+), max angular error ([0-9.]+) deg",
                             stderr[stderr.index(f"exported {root / name}"):], flags=re.M)
            assert line and line.group(1) == b.camera.model, stderr
            assert cvomni.maxRayAngleBetween(lens, b.camera) <= float(line.group(2)) + 0.005
    assert [c.name for c in cvomni.readRig(root / "rig.json")] == ["cam0", "cam1", "cam2", "cam3"]
    for k, c in enumerate(rig):
        path = root / f"cameras_{c['name']}.txt"
        assert f"exported {path} (colmap, model kb)" in stderr
        assert cvomni.readCamera(path, "colmap").model == "kb"
    assert not (root / "cameras.txt").exists()
    assert "colmap holds one camera: one file per camera, its lens only" in stderr


def test_ring4_one_frame_lenses_and_rotations(ring4):
    lens, rot = errors(ring4["out"], ring4["calib"])
    print("ring4 1 frame 320 px: lens", lens, "rotation", rot)
    # 320 px, one instant: loose bounds (the benchmark measures 640 px); a wrong lens is degrees off, a wrong
    # extrinsic tens of degrees
    assert max(lens) < 5.0, lens
    assert max(rot) < 3.0, rot


def test_ring4_panorama_one_png(ring4):
    pngs = sorted((ring4["root"] / "pano").iterdir())
    assert [p.name for p in pngs] == ["000000.png"]
    pano = cv2.imread(str(pngs[0]))
    assert pano.shape == (SIZE, 2 * SIZE, 3)
    # the whole sphere is seen by a ring of four 220-degree cameras but for the masked hub above and below
    assert (pano.max(axis=2) > 0).mean() > 0.8


def test_dual_three_frames(dual):
    calib = json.loads(dual["calib"].read_text())
    assert [f["name"] for f in calib["frames"]] == ["000000", "000001", "000002"]
    assert all(f["posed"] for f in calib["frames"])
    lens, rot = errors(dual["out"], dual["calib"])
    print("dual 3 frames 320 px: lens", lens, "rotation", rot)
    assert max(lens) < 3.0, lens
    assert rot[1] < 2.0, rot
    # each camera over time and the two cameras at each instant
    kinds = sorted((p["camera_i"] == p["camera_j"]) for p in calib["pairs"])
    assert kinds.count(True) == 4 and kinds.count(False) == 3, calib["pairs"]
    # one panorama per frame
    assert sorted(p.name for p in (dual["root"] / "pano").iterdir()) == ["000000.png", "000001.png", "000002.png"]


@pytest.mark.parametrize("seed", [2, 5])
def test_dual_lens_start_is_not_a_crowded_lens(omni_render, omni_calibrate, tmp_path, seed):
    """Renders of the dual rig whose pairs over time gave camera 0 a lens that crowds its rays near the axis (b about
    -41): measured in one angle per pixel of the whole view field, its epipolar errors were the smallest and it
    started the adjustment, which ended 76 (seed 2) and 8 (seed 5) degrees off. In pixels of each candidate lens it
    loses; both cameras end within a few degrees."""
    out = render_rig(omni_render, tmp_path / "render", "dual", 3,
                     ["--motion", "u-shape", "--step", "0.1", "--seed", str(seed)])
    proc = calibrate(omni_calibrate, out / "images", 200, tmp_path / "calib.json")
    assert proc.returncode == 0, proc.stderr
    lens, rot = errors(out, tmp_path / "calib.json")
    print(f"dual seed {seed}: lens", lens, "rotation", rot)
    assert max(lens) < 3.0 and rot[1] < 2.0, (lens, rot)


def test_masks_restrict_the_features(dual, tmp_path):
    """Every match lies where the camera's mask.png is non-zero; without the masks (a control) matches fall on the
    rig's body, which the masks zero (the body is textured and seen by the cameras)."""
    images = dual["out"] / "images"
    res = cvomni.calibrateRigImages(str(images), 200)
    masks = [cv2.imread(str(images / c / "mask.png"), cv2.IMREAD_GRAYSCALE) for c in ("cam0", "cam1")]
    assert all(m is not None for m in masks)
    for k in range(2):
        assert np.array_equal(res.masks[k] != 0, masks[k] != 0)

    def masked_points(r):
        n = 0
        for p in r.pairs:
            for cam, pts in ((p["camera1"], p["points1"]), (p["camera2"], p["points2"])):
                ij = np.floor(pts).astype(int)
                n += int((masks[cam][ij[:, 1], ij[:, 0]] == 0).sum())
        return n

    assert masked_points(res) == 0
    bare = tmp_path / "bare"
    shutil.copytree(images, bare)
    for c in ("cam0", "cam1"):
        (bare / c / "mask.png").unlink()
    control = cvomni.calibrateRigImages(str(bare), 200)
    assert all(m is None for m in control.masks)
    # the view field alone keeps the outside away; the body inside it is matched
    assert masked_points(control) > 0


def test_images_of_two_sizes_in_one_camera(ring4, omni_calibrate, tmp_path):
    rig = tmp_path / "rig"
    shutil.copytree(ring4["out"] / "images", rig)
    small = cv2.resize(cv2.imread(str(rig / "cam1" / "000000.png")), (200, 200))
    cv2.imwrite(str(rig / "cam1" / "000001.png"), small)
    proc = calibrate(omni_calibrate, rig, 220, tmp_path / "calib.json")
    assert proc.returncode == 1, proc.stderr
    assert "cam1/000000.png" in proc.stderr and "cam1/000001.png" in proc.stderr and "200x200" in proc.stderr
    assert not (tmp_path / "calib.json").exists()


def test_frames_missing_for_one_camera(dual, omni_calibrate, tmp_path):
    rig = tmp_path / "rig"
    shutil.copytree(dual["out"] / "images", rig)
    (rig / "cam1" / "000001.png").unlink()
    proc = calibrate(omni_calibrate, rig, 200, tmp_path / "calib.json")
    assert proc.returncode == 0, proc.stderr
    calib = json.loads((tmp_path / "calib.json").read_text())
    views = {f["name"]: [v["camera"] for v in f["views"]] for f in calib["frames"]}
    assert views == {"000000": ["cam0", "cam1"], "000001": ["cam0"], "000002": ["cam0", "cam1"]}
    pairs = sorted((p["camera_i"], p["frame_i"], p["camera_j"], p["frame_j"]) for p in calib["pairs"])
    # cam1's consecutive frames are now 000000 and 000002; no pair of the cameras at 000001
    assert ("cam1", "000000", "cam1", "000002") in pairs
    assert not any(p[0] != p[2] and p[1] == "000001" for p in pairs)
    lens, rot = errors(dual["out"], tmp_path / "calib.json")
    print("dual 3 frames, cam1 missing 000001: lens", lens, "rotation", rot)
    # cam0's lens and the extrinsic rotation stay good
    assert lens[0] < 3.0 and rot[1] < 2.0, (lens, rot)
    # cam1's lens from its one pair over time (000000 to 000002, 0.2 m) and the two instants is not determined at
    # 320 px: measured from 5.5 to 48 degrees off as the renders and the initialisation change (a weakness of
    # calibrateRig: docs/benchmarks.md, "How often a small rig fails"). Off by more than a broken chain's bound,
    # calib.json must not claim it: its ray-angle standard deviation is then unknown (null) or at least a tenth of the
    # error.
    std = calib["rig"][1]["lens_std"]["ray_angle_deg"]
    assert lens[1] < 45.0 or std is None or std > 0.1 * lens[1], (lens, std)


def test_camera_without_overlap_is_calibrated_alone(dual, omni_calibrate, tmp_path):
    """cam1's frames renamed: the cameras share no instant, so no pair links cam1 to cam0. calibrateRig then
    calibrates cam1 from its own frames (its pose in the rig unknown), and says so."""
    rig = tmp_path / "rig"
    shutil.copytree(dual["out"] / "images", rig)
    for f in sorted((rig / "cam1").glob("0*.png")):
        f.rename(f.with_name("b" + f.name))
    proc = calibrate(omni_calibrate, rig, 200, tmp_path / "calib.json")
    assert proc.returncode == 0, proc.stderr
    assert "camera 'cam1' shares no match with the cameras linked to camera 0" in proc.stderr
    calib = json.loads((tmp_path / "calib.json").read_text())
    assert calib["rig"][1]["extrinsic_known"] is False
    assert calib["rig"][1]["extrinsic_std"]["rotation_deg"] is None
    true = cvomni.readCamera(str(dual["out"] / "ground_truth.json"), index=1)
    assert cvomni.maxRayAngleBetween(true, cvomni.readCamera(str(tmp_path / "calib.json"), index=1)) < 3.0
    assert "pose in the rig unknown" in proc.stdout


def test_one_camera_rig_against_images(dual, omni_calibrate, tmp_path):
    """A rig of one camera against --images on the same folder: the same pairs and the same matches (the same feature
    and guided matching code), but not the same lens: calibrateRig calibrates a lone camera with calibrateSequence
    and bundleAdjustSequence under its own options (the adjustment's threshold 3 px, tracks of 2 views, 0.25 degrees
    of triangulation angle) where calibrateImages uses max(3, 3 x the pairs' threshold), 3 views and 0.5 degrees.
    Measured here: the rig's lens 0.09 degrees from the truth, --images' 0.80, 0.86 between them (with --rim-views
    on both: 0.40, 0.07 and 0.34)."""
    rig = tmp_path / "rig"
    shutil.copytree(dual["out"] / "images" / "cam0", rig / "cam0")
    proc = calibrate(omni_calibrate, rig, 200, tmp_path / "rig.json")
    assert proc.returncode == 0, proc.stderr
    alone = subprocess.run([omni_calibrate, "--images", str(rig / "cam0"), "--fov", "200", "--out",
                            str(tmp_path / "alone.json")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert alone.returncode == 0, alone.stderr
    a = cvomni.readCamera(str(tmp_path / "rig.json"), index=0)
    b = cvomni.readCamera(str(tmp_path / "alone.json"))
    true = cvomni.readCamera(str(dual["out"] / "ground_truth.json"), index=0)
    d = cvomni.maxRayAngleBetween(b, a)
    e_rig, e_alone = cvomni.maxRayAngleBetween(true, a), cvomni.maxRayAngleBetween(true, b)
    print("one-camera rig vs --images: between the lenses", d, "rig", e_rig, "--images", e_alone)
    assert e_rig < 1.0 and e_alone < 1.5 and d < 1.5, (d, e_rig, e_alone)
    rig_calib = json.loads((tmp_path / "rig.json").read_text())
    alone_calib = json.loads((tmp_path / "alone.json").read_text())
    assert len(rig_calib["rig"]) == 1
    assert [(p["frame_i"], p["frame_j"]) for p in rig_calib["pairs"]] == [("000000", "000001"), ("000001", "000002")]
    assert [(p["i"], p["j"]) for p in alone_calib["pairs"]] == [(0, 1), (1, 2)]
    # the same matching: the same guided match counts on the progress lines
    counts = re.findall(r"cam0/\d+\.png - cam0/\d+\.png: (\d+) matches", proc.stderr)
    counts_alone = re.findall(r"^\s+\d+/\d+ \d+\.png - \d+\.png: (\d+) matches", alone.stderr, flags=re.M)
    assert counts and counts == counts_alone, (proc.stderr, alone.stderr)


def test_rig_bad_input(ring4, omni_calibrate, tmp_path):
    out = tmp_path / "calib.json"
    proc = calibrate(omni_calibrate, tmp_path / "nope", 220, out)
    assert proc.returncode == 1 and "the rig folder" in proc.stderr and "does not exist" in proc.stderr
    (tmp_path / "empty").mkdir()
    proc = calibrate(omni_calibrate, tmp_path / "empty", 220, out)
    assert proc.returncode == 1 and "no camera sub-folders" in proc.stderr
    proc = calibrate(omni_calibrate, ring4["out"], 220, out)  # the render's folder, not its images
    assert proc.returncode == 1 and "--rig " + str(ring4["out"] / "images") in proc.stderr, proc.stderr
    proc = calibrate(omni_calibrate, ring4["out"] / "images", 220, out, "--baseline", "-1")
    assert proc.returncode == 1 and "--baseline" in proc.stderr
    proc = calibrate(omni_calibrate, ring4["out"] / "images", 220, out, "--undistort", str(tmp_path / "u"))
    assert proc.returncode == 1 and "--undistort is for --images" in proc.stderr
    proc = calibrate(omni_calibrate, ring4["out"] / "images", 220, out, "--panorama",
                     str(ring4["out"] / "images" / "pano"))
    assert proc.returncode == 1 and "inside the --rig folder" in proc.stderr
    proc = calibrate(omni_calibrate, ring4["out"] / "images", 220, out, "--lens-models", "ds,kb")
    assert proc.returncode == 1 and "lens models given for 2 cameras but the rig has 4" in proc.stderr
    proc = calibrate(omni_calibrate, ring4["out"] / "images", 220, out, "--export", f"nonsense:{tmp_path / 'x'}")
    assert proc.returncode == 1 and "unknown format 'nonsense'" in proc.stderr
    proc = calibrate(omni_calibrate, ring4["out"] / "images", 220, out, "--export",
                     f"kalibr:{tmp_path / 'no' / 'camchain.yaml'}")
    assert proc.returncode == 1 and "cannot write --export" in proc.stderr and "does not exist" in proc.stderr
    assert not out.exists()
    proc = subprocess.run([omni_calibrate, "--images", str(ring4["out"] / "images" / "cam0"), "--fov", "220",
                           "--out", str(out), "--panorama", str(tmp_path / "p")], stderr=subprocess.PIPE, text=True)
    assert proc.returncode == 1 and "--panorama is for --rig" in proc.stderr


def test_python_calibrate_rig_images(ring4):
    seen = []
    res = cvomni.calibrateRigImages(ring4["out"] / "images", 220, progress=seen.append)
    assert any("calibrating the rig" in p.message for p in seen)
    assert [c.name for c in res.rig.cameras] == ["cam0", "cam1", "cam2", "cam3"]
    assert res.frameNames == ["000000"] and res.imageSizes == [(SIZE, SIZE)] * 4
    assert json.loads(res.json())["rig"][0]["name"] == "cam0"
    with pytest.raises(ValueError, match="--baseline"):
        cvomni.calibrateRigImages(ring4["out"] / "images", 220, baseline=0)
    with pytest.raises(ValueError, match="does not exist"):
        cvomni.calibrateRigImages("/nonexistent/rig", 220)
    with pytest.raises(TypeError):
        cvomni.calibrateRigImages(3, 220)


def test_sample_calibrate_rig(dual, tmp_path):
    """samples/calibrate_rig.py, the program a user copies from, on the rendered dual rig: a line per camera with its
    lens and pose (and, from the ground truth, its errors), calib.json and the panorama written."""
    import sys
    from conftest import SAMPLES, build_folder
    proc = subprocess.run([sys.executable, str(SAMPLES / "calibrate_rig.py"), str(dual["out"] / "images"), "--fov",
                           "200", "--out", str(tmp_path / "o"), "--build", str(build_folder())],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = [line.split() for line in proc.stdout.splitlines()[1:] if line.startswith("cam")]
    assert [r[0] for r in rows] == ["cam0", "cam1"], proc.stdout
    lens_err = [float(r[-2].rstrip("d")) for r in rows]
    rot_err = float(rows[1][-1].rstrip("d"))
    assert max(lens_err) < 3.0 and rot_err < 2.0, proc.stdout
    assert cvomni.readCamera(str(tmp_path / "o" / "calib.json"), index=1).fov > 150
    pano = cv2.imread(str(tmp_path / "o" / "panorama.png"))
    assert pano.shape == (SIZE, 2 * SIZE, 3)
