"""python -m cvomni.dataset: the same sequences from a LocalCluster of 2 workers as from a serial run, the optical
flow from the ground truth against the renderer's correspondences, the depth maps read by cvomni.exr against the
correspondences' scene points, a resumed run that renders nothing finished, a failing render that leaves no
partial folder, and bad flags."""

import csv
import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

import cvomni
import cvomni.render
from cvomni import dataset
from cvomni.exr import read_exr
from cvomni.folder_lock import LOCK_NAME

try:
    cvomni.render.find_renderer()
except FileNotFoundError:
    pytest.skip("omni_render is not built", allow_module_level=True)

# Two turntable sequences (two seeds) of 3 frames at 96 px.
TINY = ["--motions", "turntable", "--fov", "190", "--b", "-0.1", "--seeds", "0,1", "--frames", "3", "--width", "96",
        "--spp", "1", "--points", "150"]


def digest(folder: Path) -> dict:
    """SHA-256 of every file of a sequence but its timing record."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name != "sequence.json"}


def read_index(out):
    with open(out / "index.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    assert dataset.main(TINY + ["--serial", "--out", str(out)]) == 0
    return out


def test_local_cluster_of_two_workers_renders_the_serial_files(serial_run, tmp_path):
    out = tmp_path / "dask"
    assert dataset.main(TINY + ["--workers", "2", "--out", str(out)]) == 0
    a, b = read_index(serial_run), read_index(out)
    assert len(a) == 2 and [r["key"] for r in a] == [r["key"] for r in b]
    for r in a:
        da, db = digest(serial_run / r["path"]), digest(out / r["path"])
        assert da == db
        names = set(da)
        assert {"ground_truth.json", "images/000002.png", "depth/000002.exr", "flow/000000_000001.npy",
                "flow/000001_000002.npy", "correspondences/000001_000002.txt"} <= names
    # the two seeds are different scenes (the comparison above is not of identical files)
    first = [digest(serial_run / r["path"])["images/000000.png"] for r in a]
    assert first[0] != first[1]
    assert (out / "contact_sheet.png").stat().st_size > 1000 and not (out / LOCK_NAME).exists()
    gt = json.loads((serial_run / a[0]["path"] / "ground_truth.json").read_text())
    assert gt["camera"]["fov_deg"] == 190.0 and gt["camera"]["width"] == 96 and len(gt["frames"]) == 3
    assert float(a[0]["radius"]) == gt["camera"]["radius"]


def test_the_depth_maps_hold_the_distance_along_the_ray(serial_run):
    seq = cvomni.render.load(serial_run / read_index(serial_run)[0]["path"])
    depth = read_exr(seq.depth_path(0))
    assert depth.shape == (96, 96) and depth.dtype == np.float32
    c = seq.correspondences(0, 1)
    R, t = seq.pose(0)
    dist = np.linalg.norm(c.X @ R.T + t, axis=1)
    d = depth[np.floor(c.points1[:, 1]).astype(int), np.floor(c.points1[:, 0]).astype(int)]
    rel = np.abs(d - dist) / dist
    assert len(c) > 50 and np.median(rel) < 0.02
    # outside the view field: 0
    cam = seq.camera
    assert depth[0, 0] == 0.0 and math.hypot(0.5 - cam["center"][0], 0.5 - cam["center"][1]) > cam["radius"]
    with pytest.raises(ValueError, match="not an OpenEXR"):
        read_exr(seq.image_path(0))


def test_the_flow_moves_each_pixel_to_its_correspondence(serial_run):
    seq = cvomni.render.load(serial_run / read_index(serial_run)[1]["path"])
    for i in (0, 1):
        flow = np.load(seq.root / "flow" / f"{i:06d}_{i + 1:06d}.npy")
        assert flow.shape == (96, 96, 2) and flow.dtype == np.float32
        c = seq.correspondences(i, i + 1)
        col, row = np.floor(c.points1[:, 0]).astype(int), np.floor(c.points1[:, 1]).astype(int)
        centre = np.column_stack([col + 0.5, row + 0.5])
        f = flow[row, col].astype(float)
        ok = np.isfinite(f[:, 0])
        assert ok.mean() > 0.9
        err = np.linalg.norm(centre[ok] + f[ok] - c.points2[ok], axis=1)
        # a correspondence lies within half a pixel diagonal (0.71 px) of its pixel's centre; the flow of the
        # centre is off by that shift times the local stretch, so about the same
        assert np.median(err) < 0.6 and np.percentile(err, 95) < 1.5
        # control: the motion is several pixels, so a zero flow would fail the bound above
        assert np.median(np.linalg.norm(c.points2 - c.points1, axis=1)) > 2.0
    # a second computation from the ground truth, without the occlusion test, agrees where both are defined
    depth0 = read_exr(seq.depth_path(0))
    again = dataset.flow_from_ground_truth(seq.true_camera(), seq.pose(0), seq.pose(1), depth0)
    stored = np.load(seq.root / "flow" / "000000_000001.npy")
    both = np.isfinite(stored[..., 0])
    assert np.array_equal(again[both], stored[both]) and np.isfinite(again[..., 0]).sum() >= both.sum()


def test_a_resumed_run_renders_nothing_that_was_finished(serial_run, tmp_path, monkeypatch, capsys):
    import shutil
    out = tmp_path / "resume"
    rows = read_index(serial_run)
    (out / "sequences").mkdir(parents=True)
    shutil.copytree(serial_run / rows[0]["path"], out / rows[0]["path"])  # a run killed after one sequence
    ino = (out / rows[0]["path"] / "images" / "000000.png").stat().st_ino
    calls = []
    orig = cvomni.render.render

    def counted(*a, **k):
        calls.append(k.get("seed"))
        return orig(*a, **k)
    monkeypatch.setattr(cvomni.render, "render", counted)
    assert dataset.main(TINY + ["--serial", "--out", str(out)]) == 0
    assert calls == [int(rows[1]["seed"])]
    assert (out / rows[0]["path"] / "images" / "000000.png").stat().st_ino == ino
    assert digest(out / rows[1]["path"]) == digest(serial_run / rows[1]["path"])
    calls.clear()
    assert dataset.main(TINY + ["--serial", "--out", str(out)]) == 0
    assert calls == [] and "0 sequence(s) rendered, 2 finished earlier" in capsys.readouterr().err


def test_a_failing_render_leaves_no_partial_sequence(tmp_path, capsys):
    bad = tmp_path / "bad_render"
    bad.write_text("#!/bin/sh\nmkdir -p \"$2/images\"; echo half > \"$2/images/000000.png\"; exit 1\n")
    bad.chmod(0o755)
    out = tmp_path / "out"
    assert dataset.main(TINY + ["--serial", "--retries", "1", "--renderer", str(bad), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "2 failed" in err and "omni_render failed" in err
    assert not (out / "sequences").exists() or list((out / "sequences").iterdir()) == []
    assert read_index(out) == [] and not (out / LOCK_NAME).exists()


@pytest.mark.parametrize("argv, flag", [
    (["--motions", "spiral"], "--motions"),
    (["--scenes", "room,room"], "--scenes"),
    (["--models", "pinhole"], "--models"),
    (["--seeds", "3-1"], "--seeds"),
    (["--seeds", "-2"], "--seeds"),
    (["--fov", "0"], "--fov"),
    (["--frames", "1"], "--frames"),
    (["--width", "8"], "--width"),
    (["--spp", "0"], "--spp"),
    (["--render-threads", "-1"], "--render-threads"),
    (["--renderer", "/nonexistent/omni_render"], "--renderer"),
    (["--workers", "-3"], "--workers"),
    (["--slurm", "--slurm-jobs", "0"], "--slurm-jobs"),
])
def test_bad_flags_are_refused_naming_the_flag(argv, flag, capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        dataset.main(["--quick", "--out", str(tmp_path / "o")] + argv)
    assert e.value.code == 2
    assert flag in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
