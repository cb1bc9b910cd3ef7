"""Smoke test of the speed benchmark (python -m cvomni.bench speed): it runs and reports every estimator it has;
the times themselves are not tested (benchmarks are programs, not timed tests)."""

import importlib.util
import math

from cvomni.bench import speed


def test_speed_benchmark_runs_and_reports_every_installed_estimator(capsys):
    rows = speed.run(runs=1, n=200, log=lambda m: None)
    names = set(rows)
    assert "cvomni.findOmniEssential" in names
    if importlib.util.find_spec("cv2"):
        assert {"cv2.findEssentialMat USAC_DEFAULT", "cv2.findEssentialMat RANSAC"} <= names
    if importlib.util.find_spec("poselib"):
        assert any(n.startswith("poselib.estimate_relative_pose") for n in names)
    for r in rows.values():
        assert len(r["ms"]) == 1 and r["ms"][0] >= 0
        assert math.isfinite(r["rot"][0]) and math.isfinite(r["t"][0])
    # the estimators are right on this easy data (200 points, 30 % outliers, 0.5 px)
    assert rows["cvomni.findOmniEssential"]["rot"][0] < 0.5
    minimal = speed.run_minimal(samples=20)
    assert {"cvomni.solveOmniMinimal, 9 points", "cvomni.solveOmniMinimal, 15 points"} <= set(minimal)
    if importlib.util.find_spec("poselib"):
        assert "poselib.relpose_5pt, 5 rays" in minimal
    assert all(us > 0 for us in minimal.values())
    assert speed.main(["--runs", "1", "--n", "100"]) == 0
    out = capsys.readouterr().out
    assert "x USAC" in out and "min-max" in out and "paired" in out and "x 5pt" in out
