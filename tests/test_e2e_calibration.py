"""End to end: rendered fisheye images -> omni_calibrate -> calib.json, against the renderer's ground truth.

The end-to-end bounds on a 183-degree turntable of 6 frames: the camera within 1 degree of ray angle over the whole
view field, the relative rotations within 0.5 degree; the view field (detected from the images, median over the
frames) within 0.5 px in the centre and 0.5 % in the radius. The images only: omni_calibrate gets the folder and
the nominal field of view, nothing from ground_truth.json."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cvomni.calibrate import calibrate_folder, load_json, pair_errors, ray_angle_errors, relative_motion, rotation_angle_deg
from conftest import SAMPLES, TURNTABLE


def test_calib_json_has_the_contract_format(calibrated):
    calib = calibrated["calib"]
    # the contract's three keys, then (an addition: bundle adjusted) the lens's standard deviations in degrees
    assert list(calib) == ["camera", "pairs", "poses", "lens_std"]
    std = calib["lens_std"]
    assert set(std) == {"fov_deg", "ray_angle_deg"}
    assert 0 < std["fov_deg"] < 5 and 0.5 * std["fov_deg"] * (1 - 1e-9) <= std["ray_angle_deg"] < 5, std
    cam = calib["camera"]
    assert {"a", "b", "scale", "center", "radius", "fov_deg"} <= set(cam)
    assert set(cam) - {"a", "b", "scale", "center", "radius", "fov_deg"} <= {"affine", "model", "params", "width",
                                                                              "height"}
    # the second round's additions: the model and its parameters, and the image size
    assert cam["model"] == "division" and cam["params"] == [cam["a"], cam["b"]]
    assert cam["width"] == cam["height"] == TURNTABLE["size"]
    assert len(cam["center"]) == 2 and cam["scale"] == 1000.0
    n = TURNTABLE["frames"]
    assert [(p["i"], p["j"]) for p in calib["pairs"]] == [(k, k + 1) for k in range(n - 1)]
    for p in calib["pairs"]:
        assert set(p) == {"i", "j", "R", "t", "inliers"}
        R, t = np.asarray(p["R"]), np.asarray(p["t"])
        assert R.shape == (3, 3) and np.allclose(R @ R.T, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
        assert t.shape == (3,) and abs(np.linalg.norm(t) - 1.0) < 1e-9
        assert p["inliers"] >= 15
    assert [p["index"] for p in calib["poses"]] == list(range(n))
    assert [p["image"] for p in calib["poses"]] == [f"{k:06d}.png" for k in range(n)]
    # frame 0 is the world frame
    assert np.allclose(calib["poses"][0]["R_cw"], np.eye(3)) and np.allclose(calib["poses"][0]["t_cw"], 0)
    # the pairs are the motions between the poses
    for p in calib["pairs"]:
        a, b = calib["poses"][p["i"]], calib["poses"][p["j"]]
        R, t = relative_motion(a["R_cw"], a["t_cw"], b["R_cw"], b["t_cw"])
        assert np.allclose(R, p["R"], atol=1e-9) and np.allclose(t, p["t"], atol=1e-9)


def test_stray_file_is_skipped_with_a_warning(calibrated):
    assert "skipping 'notes.txt': not an image file" in calibrated["proc"].stderr
    # and nothing but calib.json and the undistorted views was written (no temporaries left)
    assert sorted(p.name for p in calibrated["work"].iterdir()) == ["calib.json", "images", "undistorted"]


def test_view_field_detected_from_the_images(calibrated):
    est, true = calibrated["calib"]["camera"], calibrated["gt"]["camera"]
    dc = np.hypot(est["center"][0] - true["center"][0], est["center"][1] - true["center"][1])
    assert dc < 0.5, f"centre {est['center']} vs {true['center']}"
    assert abs(est["radius"] - true["radius"]) / true["radius"] < 0.005, f"radius {est['radius']} vs {true['radius']}"


def test_lens_within_one_degree_over_the_view_field(calibrated):
    err = ray_angle_errors(calibrated["calib"]["camera"], calibrated["gt"]["camera"], step=2.0)
    assert err.size > 30000  # the whole disc, rim included
    assert err.max() < 1.0, f"ray-angle error median {np.median(err):.3f}, max {err.max():.3f} deg"


def test_relative_rotations_within_half_a_degree(calibrated):
    errors = pair_errors(calibrated["calib"], calibrated["gt"])
    assert len(errors) == TURNTABLE["frames"] - 1
    for e in errors:
        assert abs(e["true_rotation_deg"] - TURNTABLE["step"]) < 1e-6
        assert e["rotation_deg"] < 0.5, e


def test_translation_directions(calibrated):
    # Not one of the end-to-end bounds: the direction of a 3.5 cm step (turntable radius 0.2 m, 10 degrees) seen in a
    # room of a few metres. Measured with the bundle adjustment's noise-adapted last pass on ten renders (6 and 8
    # frames, seeds 0-4): 0.1-2.6 degrees (this render: at most 1.1); before it (the 3 px threshold) up to 8.7.
    for e in pair_errors(calibrated["calib"], calibrated["gt"]):
        assert e["translation_deg"] < 3.0, e


def test_reproducible_with_a_seed(calibrated, omni_calibrate, tmp_path):
    out = tmp_path / "again.json"
    subprocess.run([omni_calibrate, "--images", str(calibrated["images"]), "--fov", str(TURNTABLE["fov"]),
                    "--out", str(out), "--seed", "0", "--quiet"], check=True, capture_output=True)
    assert json.loads(out.read_text()) == calibrated["calib"]


def test_two_images_take_the_fov_prior(turntable, omni_calibrate, tmp_path):
    # Two images have no bundle adjustment: --fov-sigma reaches the pair's refinement (findOmniEssential's
    # fovPriorSigma). Exact (< 0): the view angle at the radius is --fov; none (0): the images' own.
    images = tmp_path / "images"
    images.mkdir()
    for f in sorted((turntable / "images").iterdir())[:2]:
        shutil.copy(f, images / f.name)
    out = tmp_path / "calib0.json"
    proc = subprocess.run([omni_calibrate, "--images", str(images), "--fov", str(TURNTABLE["fov"]), "--out",
                           str(out), "--fov-sigma", "0", "--seed", "0"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    free = load_json(out)["camera"]["fov_deg"]
    # no bundle adjustment: the standard deviations of the pair's lens (omniLensUncertainty)
    std = load_json(out)["lens_std"]
    assert 0 < std["fov_deg"] < 10 and std["ray_angle_deg"] >= 0.5 * std["fov_deg"] * (1 - 1e-9), std
    assert "lens uncertainty (one standard deviation)" in proc.stderr
    # the threshold is estimated by default, and the noise it follows printed
    m = re.search(r"noise of the matches: ([0-9.]+) px \(median over the pairs\), inlier threshold ([0-9.]+) px "
                  r"\(estimated\)", proc.stderr)
    assert m, proc.stderr
    assert 0 < float(m.group(1)) < 3 and abs(float(m.group(2)) - max(3 * float(m.group(1)), 0.05)) < 0.01, proc.stderr
    # the same through the Python wrapper (fov_sigma is --fov-sigma)
    exact_calib = calibrate_folder(images, TURNTABLE["fov"], tmp_path / "calib-exact.json", fov_sigma=-1.0, seed=0,
                                   build=Path(omni_calibrate).parent.parent)
    exact = exact_calib["camera"]["fov_deg"]
    assert abs(exact - TURNTABLE["fov"]) < 1e-6, (exact, free)
    assert exact_calib["lens_std"]["fov_deg"] < 1e-6 < exact_calib["lens_std"]["ray_angle_deg"]
    # the default 1-degree prior: two turntable views say little of the view angle on their own (the pair's deviation
    # stays near the prior's), and omni_calibrate says so
    proc = subprocess.run([omni_calibrate, "--images", str(images), "--fov", str(TURNTABLE["fov"]), "--out",
                           str(tmp_path / "calib1.json"), "--seed", "0"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "the lens rests mostly on --fov (--fov-sigma 1)" in proc.stderr, proc.stderr
    assert load_json(tmp_path / "calib1.json")["lens_std"]["fov_deg"] <= 1.0
    assert abs(free - TURNTABLE["fov"]) > 1e-3, (exact, free)


def test_a_view_angle_the_images_contradict_is_not_used(calibrated, omni_calibrate, tmp_path):
    # --fov 17 degrees off the lens: the bundle adjustment's test of the prior finds that the images contradict it
    # (measured 11.7 standard deviations) and adjusts without it, with a warning; the right --fov is kept silently.
    assert "the prior was not used" not in calibrated["proc"].stderr
    out = tmp_path / "wrong.json"
    proc = subprocess.run([omni_calibrate, "--images", str(calibrated["images"]), "--fov", str(TURNTABLE["fov"] + 17),
                           "--out", str(out), "--seed", "0"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "standard deviations from --fov 200.00" in proc.stderr and "the prior was not used" in proc.stderr
    # the images' own view angle (the turntable leaves it weakly observed: 186.0 measured), not the prior's, and the
    # standard deviation of the images alone, wider than with the right prior
    wrong = load_json(out)
    assert abs(wrong["camera"]["fov_deg"] - TURNTABLE["fov"]) < 5.0
    assert wrong["lens_std"]["fov_deg"] > calibrated["calib"]["lens_std"]["fov_deg"], wrong["lens_std"]
    assert "lens uncertainty (one standard deviation): view angle" in proc.stderr
    # --fov-check 0: the prior is used whatever the images say (through the Python wrapper)
    forced = calibrate_folder(calibrated["images"], TURNTABLE["fov"] + 17, tmp_path / "forced.json", seed=0,
                              fov_check=0.0, build=Path(omni_calibrate).parent.parent)["camera"]["fov_deg"]
    assert abs(forced - (TURNTABLE["fov"] + 17)) < 2.0, forced


def test_the_pair_sample_reports_its_lens_and_uncertainty(turntable, omni_calibrate):
    # samples/calibrate_pair.cpp, the C++ program a user copies from: two rendered images in, the lens with its
    # standard deviations, the motion and the inliers out (its view angle within 4 of its deviations of the truth).
    exe = Path(omni_calibrate).parent / "calibrate_pair"
    if not exe.exists():
        pytest.skip("calibrate_pair is not built")
    frames = sorted((turntable / "images").iterdir())[:2]
    proc = subprocess.run([str(exe), str(frames[0]), str(frames[1]), str(TURNTABLE["fov"])],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    m = re.search(r"view angle ([0-9.]+) \+- ([0-9.]+) deg at the radius \(theta within \+- ([0-9.]+) deg", proc.stdout)
    assert m, proc.stdout
    fov, sd, ray_sd = (float(g) for g in m.groups())
    assert 0 < sd < 10 and ray_sd > 0 and abs(fov - TURNTABLE["fov"]) < 4 * sd + 0.01, proc.stdout
    assert re.search(r"\d+ of \d+ matches are inliers", proc.stdout), proc.stdout
    m = re.search(r"noise of the matches ([0-9.]+) px, inlier threshold ([0-9.]+) px", proc.stdout)
    assert m and 0 < float(m.group(1)) < 3 and float(m.group(2)) > 0, proc.stdout


def test_the_sequence_sample_reports_lens_and_trajectory(turntable):
    # samples/calibrate_sequence.py, the Python program a user copies from: the images in, the lens, one line per
    # frame of the trajectory, and (next to a ground_truth.json) the errors, within the end-to-end bound of 1 degree.
    sample = SAMPLES / "calibrate_sequence.py"
    proc = subprocess.run([sys.executable, str(sample), str(turntable / "images"), "--fov", str(TURNTABLE["fov"])],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"lens: a = [0-9.]+, b = -?[0-9.]+, view angle [0-9.]+ deg", proc.stdout), proc.stdout
    frames = re.findall(r"^\s+\d+\s+\d{6}\.png\s+\(", proc.stdout, flags=re.M)
    assert len(frames) == TURNTABLE["frames"], proc.stdout
    m = re.search(r"ray-angle error over the view field median ([0-9.]+) deg, max ([0-9.]+) deg", proc.stdout)
    assert m, proc.stdout
    assert float(m.group(2)) < 1.0, proc.stdout
    assert len(re.findall(r"pair \d+-\d+: rotation error [0-9.]+ deg", proc.stdout)) == TURNTABLE["frames"] - 1


def test_guided_matching_is_the_default_and_can_be_turned_off(calibrated, omni_calibrate, tmp_path):
    # The pair stage matches again under a first estimate per pair (guidedMatchFeatures) and says so; with
    # --no-guided-matching (and --no-root-sift: plain SIFT, the matching before) it does not, and still calibrates.
    # Both within the end-to-end bound of 1 degree of ray angle over the view field.
    runs = {}
    for name, flags in (("guided", []), ("plain", ["--no-guided-matching", "--no-root-sift"])):
        out = tmp_path / f"{name}.json"
        proc = subprocess.run([omni_calibrate, "--images", str(calibrated["images"]), "--fov", str(TURNTABLE["fov"]),
                               "--out", str(out), "--seed", "0", *flags], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        runs[name] = (proc.stderr, load_json(out))
    guided, plain = runs["guided"][0], runs["plain"][0]
    assert "RootSIFT inside the view field, then guided by a first estimate per pair" in guided, guided
    notes = re.findall(r": (\d+) matches \((\d+) before guided matching, (\d+) inliers of the first estimate\)", guided)
    assert notes, guided
    for after, before, inliers in notes:
        assert int(after) >= int(inliers)
    assert "guided matching" not in plain and "(SIFT inside the view field, consecutive)" in plain, plain
    # calibrate_folder passes the switches on: the same calibration as the command line's.
    again = calibrate_folder(calibrated["images"], TURNTABLE["fov"], tmp_path / "plain-py.json", seed=0,
                             guided_matching=False, root_sift=False)
    assert again == runs["plain"][1]
    gt = calibrated["gt"]
    for name in runs:
        err = ray_angle_errors(runs[name][1]["camera"], gt["camera"])
        assert err.max() < 1.0, (name, err.max())


def test_lens_models_other_than_division(calibrated, turntable, omni_calibrate, tmp_path):
    # --lens-model radial_poly: its principal point is relative to the image centre, so the adjustment needs the
    # image size (it failed without it: "radial_poly needs the image size"). The lens is adjusted in the model (the
    # summary line prints its parameters) and stays within the end-to-end bound's degree of the rendered division lens.
    import cvomni

    out = tmp_path / "calib_rp.json"
    proc = subprocess.run([omni_calibrate, "--images", str(calibrated["images"]), "--fov", str(TURNTABLE["fov"]),
                           "--lens-model", "radial_poly", "--out", str(out), "--seed", "0"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "bundle adjustment failed" not in proc.stderr and "no bundle adjustment in it" not in proc.stderr, \
        proc.stderr
    assert proc.stdout.startswith("radial_poly "), proc.stdout
    est = cvomni.readCamera(str(out))
    truth = cvomni.readCamera(str(turntable / "ground_truth.json"))
    assert est.model == "radial_poly"
    assert cvomni.maxRayAngleBetween(truth, est) < 1.0
