"""Scale: 100 000 correspondences and 4096 x 4096 images work, with memory bounded and CPU time that
grows linearly. A cheap version of scripts/bench_scale.py (which prints the full table); each measurement runs in
a fresh process that reports its own CPU time and peak resident memory."""

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "bench_scale.py"


@pytest.fixture(scope="module")
def bench():
    if not SCRIPT.exists():
        pytest.skip("scripts/bench_scale.py is not in this tree")
    spec = importlib.util.spec_from_file_location("bench_scale", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_100k_correspondences_linear_time_bounded_memory(bench):
    small = bench.measure("essential", 25000)
    large = bench.measure("essential", 100000)
    # measured 0.16 to 0.33 s CPU at 100 000 (30 % outliers, 0.5 px noise), 0.03 to 0.04 s at 25 000 (linear growth
    # is a ratio of 4); 136 MB peak for the whole process, 41 MB of it added by the call
    assert large["cpu"] < 8 * max(small["cpu"], 0.05), (small, large)
    assert large["rss_peak_mb"] < 400 and large["rss_peak_mb"] - large["rss_before_mb"] < 150, large
    assert large["inliers"] > 0.6 * 100000 and large["a_err"] < 0.01, large


def test_4096_images_bounded_memory(bench):
    r = bench.measure("perspective", 4096)
    # input 48 MB (and its copy), output 48 MB, two float32 maps 134 MB: measured 383 MB peak for the whole
    # process, 225 MB of it added by the call; detectViewField: 756 MB peak, 597 MB added
    assert r["rss_peak_mb"] < 900, r
    v = bench.measure("viewfield", 4096)
    assert v["rss_peak_mb"] < 900 and v["radius_err"] < 0.5, v
