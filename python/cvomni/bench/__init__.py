"""cvomni.bench: the accuracy benchmarks.

    python -m cvomni.bench [--quick | --tiny] [--out DIR] [--experiments turntable,side,forward,u-shape]
        the paper's experiments (Micusik and Pajdla, CVPR 2003, section 5) on rendered sequences: report.md and
        PNG plots in DIR (see cvomni.bench.paper);
    python -m cvomni.bench noise [--quick | --tiny] [--out DIR]
        accuracy vs pixel noise and vs outlier ratio on synthetic correspondences (see cvomni.bench.noise).

The sequence approaches, the bundle adjustment and the oracle run in the C++ helper perf_sequence_accuracy
(modules/omni/perf), found in the build tree's bin folder (or --build DIR, or $CVOMNI_BUILD); the renders in
omni_render.
"""
