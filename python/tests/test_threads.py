"""Threads: findOmniEssential and undistortImage called from several Python threads at once give the results of
sequential calls, bit for bit, and really run concurrently (the GIL is released inside them).

The renderer's independence of its thread count is tested in render/test (test_render_appearance: --threads 1
and --threads 2 give identical files)."""

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import cvomni
from omni_synthetic import rotation, two_views

CAM = cvomni.OmniCamera.fromFieldOfView(center=(400.0, 400.0), radius=390.0, fov=195.0, b=-0.6)
PRIOR = cvomni.OmniCamera.fromViewField(center=CAM.center, radius=CAM.radius, fov=CAM.fov)
R_TRUE = rotation([0.3, 1.0, 0.1], 15.0)
T_TRUE = np.array([0.5, 0.1, -0.3])
WORKERS = 4


def fisheye_image(size, seed, channels=3, dtype=np.uint8):
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 255, (size, size, channels)).astype(dtype)
    yy, xx = np.mgrid[0:size, 0:size]
    img[(xx + 0.5 - size / 2) ** 2 + (yy + 0.5 - size / 2) ** 2 > (0.49 * size) ** 2] = 0
    return img


def test_findOmniEssential_threads_equal_sequential():
    data = [two_views(CAM, 100 + 20 * k, R_TRUE, T_TRUE, seed=40 + k, noise=0.4, outliers=0.2) for k in range(6)]
    jobs = [(d, m) for d in data for m in (cvomni.OMNI_RANSAC, cvomni.OMNI_LMEDS)]

    def run(job):
        d, method = job
        return cvomni.findOmniEssential(d[0], d[1], PRIOR, method=method, seed=3)

    serial = [run(j) for j in jobs]
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        parallel = list(pool.map(run, jobs))
        # the same input from every thread at once
        same = list(pool.map(run, [jobs[0]] * (2 * WORKERS)))
    for (E1, c1, m1), (E2, c2, m2) in zip(serial + [serial[0]] * len(same), parallel + same):
        assert E1 is not None
        np.testing.assert_array_equal(E1, E2)
        np.testing.assert_array_equal(m1, m2)
        assert c1 == c2


@pytest.mark.parametrize("mode, size, kwargs", [
    (cvomni.UNDISTORT_PERSPECTIVE, (300, 240), dict(fov=100.0)),
    (cvomni.UNDISTORT_EQUIRECTANGULAR, (400, 200), {}),
    (cvomni.UNDISTORT_CUBEMAP, (4 * 96, 3 * 96), {}),
])
def test_undistortImage_threads_equal_sequential(mode, size, kwargs):
    images = [fisheye_image(800, seed=k, channels=(1, 3, 4)[k % 3],
                            dtype=(np.uint8, np.float32, np.uint16)[k % 3]) for k in range(6)]

    def run(img):
        return cvomni.undistortImage(img, CAM, mode, size, **kwargs)

    serial = [run(i) for i in images]
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        parallel = list(pool.map(run, images))
    for a, b in zip(serial, parallel):
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)


def progress_while(call):
    """How far a pure-Python counter gets in another thread while `call` runs (0 if the GIL were held)."""
    stop = threading.Event()
    count = [0]

    def spin():
        while not stop.is_set():
            count[0] += 1

    started = threading.Event()
    result = {}

    def work():
        started.set()
        t0 = time.perf_counter()
        result["value"] = call()
        result["seconds"] = time.perf_counter() - t0

    w = threading.Thread(target=work)
    s = threading.Thread(target=spin)
    w.start()
    started.wait()
    time.sleep(0.01)  # let the call get into C++
    before = count[0]
    s.start()
    w.join()
    during = count[0] - before
    stop.set()
    s.join()
    return during, result["seconds"]


def test_heavy_calls_release_the_gil():
    d = two_views(CAM, 1500, R_TRUE, T_TRUE, seed=9, noise=0.5, outliers=0.3)
    # One estimate takes ~10 ms now: repeat it so the window is long enough to see the other thread run.
    during, seconds = progress_while(lambda: [cvomni.findOmniEssential(d[0], d[1], PRIOR, seed=1) for _ in range(10)])
    assert seconds > 0.02 and during > 1000, (during, seconds)
    img = fisheye_image(1024, seed=1)
    during, seconds = progress_while(lambda: cvomni.undistortImage(img, CAM, cvomni.UNDISTORT_EQUIRECTANGULAR, (2048, 1024)))
    assert seconds > 0.02 and during > 1000, (during, seconds)
