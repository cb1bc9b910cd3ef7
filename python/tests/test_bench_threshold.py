"""python -m cvomni.bench threshold: a smoke run of the adaptive-threshold benchmark (two pairs, one level)."""

from cvomni.bench import threshold as T


def test_threshold_benchmark_smoke():
    res = T.run(levels=(1.0,), pairs=2, fixed=(1.0, 3.0), floor=False)
    rows = res[1.0]
    assert set(rows) >= {"auto", "fixed 1", "fixed 3"}
    auto = T.summarise(rows["auto"])
    assert auto["recall"] > 0.9 and auto["precision"] > 0.95
    assert 0.7 < auto["sigma"] < 1.3
    text = T.table(res)
    assert "findOmniEssential, default (auto)" in text and "(best fixed)" in text
