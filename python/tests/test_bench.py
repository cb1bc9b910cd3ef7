"""Smoke tests of the accuracy benchmarks: `python -m cvomni.bench --tiny` and `python -m cvomni.bench noise --tiny`
write their reports and plots, and their numbers are finite and within loose sanity bounds."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

import cvomni

try:
    import cvomni.bench  # noqa: F401
except ImportError:  # a build tree made before the benchmark package was copied: use the source tree's
    cvomni.__path__.append(str(Path(__file__).resolve().parents[1] / "cvomni"))
    import cvomni.bench  # noqa: F401

from cvomni.bench import common


def _tools():
    try:
        return common.find_executable("omni_render"), common.find_executable("perf_sequence_accuracy")
    except FileNotFoundError as e:
        pytest.skip(f"benchmark programs not built: {e}")


def _run(args, tmp_path, timeout=120):
    env = dict(os.environ)
    pkg_root = str(Path(cvomni.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join([pkg_root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    build = Path(_tools()[1]).parent.parent
    proc = subprocess.run([sys.executable, "-c",
                           "import sys, cvomni; from pathlib import Path\n"
                           "try:\n    import cvomni.bench\n"
                           "except ImportError:\n"
                           f"    cvomni.__path__.append({str(Path(__file__).resolve().parents[1] / 'cvomni')!r})\n"
                           "from cvomni.bench.__main__ import main\n"
                           "sys.exit(main(sys.argv[1:]))"] + args + ["--build", str(build)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout, env=env,
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def _is_png(path: Path):
    with open(path, "rb") as f:
        return f.read(8) == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 2000


def _finite_or_none(x):
    return x is None or (isinstance(x, (int, float)) and math.isfinite(x))


def test_paper_experiments_tiny(tmp_path):
    out = tmp_path / "paper"
    _run(["--tiny", "--out", str(out)], tmp_path)
    report = (out / "report.md").read_text()
    summary = json.loads((out / "summary.json").read_text())
    pngs = sorted(out.glob("*.png"))
    names = {p.name for p in pngs}
    for f in ("turntable_gt_ab.png", "turntable_gt_trajectory.png", "turntable_gt_motion_direction.png",
              "turntable_gt_theta.png", "turntable_perspective120.png"):
        assert f in names, f"{f} not written"
        assert f"]({f})" in report, f"{f} not in the report"
    assert all(_is_png(p) for p in pngs)
    exp = summary["experiments"][0]
    assert exp["experiment"] == "turntable" and exp["source"] == "gt"
    m = exp["methods"]
    ok = [k for k, v in m.items() if v["ok"]]
    assert {"approach3", "oracle", "fitzgibbon"} <= set(ok), m
    for k in ok:
        row = m[k]
        for q in ("rot_median", "rot_max", "tdir_median", "tdir_max", "ray_max", "ray_median", "traj_rms_pct"):
            assert _finite_or_none(row.get(q)), (k, q, row.get(q))
        # loose sanity: relative rotations of 10 degrees are found to within a few degrees (not by the least-squares
        # approaches (1) and (2): their lens is the algebraic QEP's, tens of degrees off at the rim on noisy pairs)
        if k not in ("approach1", "approach2"):
            assert row["rot_median"] < 10.0, (k, row["rot_median"])
        assert 0 <= row["tdir_median"] <= 180
    assert m["oracle"]["ray_max"] == 0.0
    assert m["approach3"]["ray_max"] < 45.0
    # Fitzgibbon's model has no ray past 90 degrees: at the rim of a 183-degree field it is off by >= 1.5 deg
    assert m["fitzgibbon"]["ray_bins"][-1] is None or m["fitzgibbon"]["ray_bins"][-1] >= 1.5 - 1e-9
    # the numbers of the report are those of the summary (computed, not typed in)
    assert common.fmt(m["approach3"]["rot_median"]) in report
    assert common.fmt(m["oracle"]["tdir_median"]) in report


def test_noise_benchmark_tiny(tmp_path):
    out = tmp_path / "noise"
    _run(["noise", "--tiny", "--out", str(out)], tmp_path)
    assert _is_png(out / "accuracy_vs_noise_outliers.png")
    report = (out / "noise_report.md").read_text()
    rows = json.loads((out / "noise_summary.json").read_text())
    assert {r["method"] for r in rows} == {"paper", "refined", "refined-fov-prior", "many-view",
                                           "many-view-from-truth", "oracle", "oracle-many-view", "gold-standard"}
    assert {r["sweep"] for r in rows} == {"noise", "outliers", "rotation"}
    for r in rows:
        for q in ("rot", "tdir"):
            assert r[q] is not None and math.isfinite(r[q]) and 0 <= r[q] <= 180, r
    exact = {r["method"]: r for r in rows if r["sweep"] == "noise" and r["noise"] == 0.0}
    # noise-free correspondences with the true lens: the pose is exact
    assert exact["oracle"]["rot"] < 0.01 and exact["oracle"]["tdir"] < 0.1
    # the paper's estimate on noise-free data with 30 % outliers: the lens within a degree over the field
    assert exact["paper"]["ray"] < 1.0
    # the adjustment started at the truth stays there on noise-free data
    assert exact["many-view-from-truth"]["ray"] < 1e-3 and exact["many-view-from-truth"]["rot"] < 1e-3
    assert common.fmt(exact["paper"]["ray"]) in report
    # two views vs rotation: every method on both rotations; at 20 degrees the refined lens and the two-view floor
    # within a degree over the field; at 5 degrees (the lens weakly observed) the field-of-view prior helps
    two = {(r["rotation"], r["method"]): r for r in rows if r["sweep"] == "rotation"}
    assert set(two) == {(rot, m) for rot in (5.0, 20.0)
                        for m in ("paper", "refined", "refined-fov-prior", "gold-standard")}
    for r in two.values():
        assert r["ray"] is not None and math.isfinite(r["ray"]) and r["ray"] >= 0, r
    assert two[(20.0, "refined")]["ray"] < 1.0 and two[(20.0, "gold-standard")]["ray"] < 1.0
    assert two[(5.0, "refined-fov-prior")]["ray"] < two[(5.0, "refined")]["ray"]
    assert two[(20.0, "gold-standard")]["precision"] is None  # not reported: it is given the true matches
    assert "## two views vs rotation" in report and common.fmt(two[(20.0, "refined")]["ray"]) in report


def test_line_straightness_measure(tmp_path):
    """Figure 12's straight-line measure on a small render: the room's edges mapped through the true lens are
    straight to rounding; through a lens with a wrong b (the same field of view) they bend by pixels."""
    _tools()
    import numpy as np
    import cvomni.render as crender
    from cvomni.bench import paper
    seq = crender.render(tmp_path / "r", motion="turntable", frames=1, width=256, spp=1, fov=183.0,
                         radius=0.48 * 256, b=-0.1 / (0.48 * 0.256) ** 2, points=20)
    truth = seq.true_camera()
    assert len(paper.room_edges(seq)) == 12
    wrong = cvomni.OmniCamera.fromFieldOfView(center=truth.center, radius=truth.radius, fov=truth.fov,
                                              b=truth.b + 0.3 / (truth.radius / truth.scale) ** 2)
    size = 200
    K = np.asarray(cvomni.perspectiveCameraMatrix((size, size), 120.0), dtype=float)
    ln = paper.line_straightness(seq, 0, truth, {"true": truth.pixelsToRays, "wrong": wrong.pixelsToRays}, K, size)
    assert ln["true"]["edges"] >= 4
    assert ln["true"]["max"] < 1e-6
    assert ln["wrong"]["edges"] >= 4 and ln["wrong"]["max"] > 1.0
