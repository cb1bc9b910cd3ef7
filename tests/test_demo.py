"""`make demo` (samples/demo.py), the README's first command: render a turntable, calibrate it from the images, print
the estimate against the truth. Run here smaller than the demo's default (5 frames of 384 px instead of 8 of 512)
and held to the end-to-end bound on the lens (1 degree of ray angle over the view field)."""

import re
import subprocess
import sys
from conftest import SAMPLES, build_folder


def test_the_demo_calibrates_its_turntable(omni_render, tmp_path):
    demo = SAMPLES / "demo.py"
    proc = subprocess.run([sys.executable, str(demo), "--build", str(build_folder()), "--out", str(tmp_path / "demo"),
                           "--frames", "5", "--size", "384"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    m = re.search(r"ray-angle error over the view field: median ([0-9.]+) deg, max ([0-9.]+) deg", proc.stdout)
    assert m, proc.stdout
    assert float(m.group(2)) < 1.0, proc.stdout
    assert (tmp_path / "demo" / "calib.json").is_file()
    assert re.search(r"^median\s+[0-9.]+ deg\s+[0-9.]+ deg", proc.stdout, flags=re.M), proc.stdout


def test_the_realistic_demo_calibrates_its_clipped_jpeg_turntable(omni_render, tmp_path):
    """samples/demo.py --realistic: the realistic preset (photographs, JPEG 85, vignetting, sensor noise, the
    190-degree circle clipped by a 4:3 sensor), small (5 frames 512 x 384), calibrated from the images alone and held
    to the end-to-end bound of 1 degree (measured 0.70 max; 5.7 on the demo's radial turntable, docs/benchmarks.md)."""
    demo = SAMPLES / "demo.py"
    proc = subprocess.run([sys.executable, str(demo), "--build", str(build_folder()), "--out", str(tmp_path / "demo"),
                           "--frames", "5", "--size", "512", "--realistic"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "realistic preset" in proc.stdout and "512x384" in proc.stdout, proc.stdout
    images = sorted((tmp_path / "demo" / "render" / "images").iterdir())
    assert len(images) == 5 and all(p.suffix == ".jpg" for p in images)
    m = re.search(r"ray-angle error over the view field: median ([0-9.]+) deg, max ([0-9.]+) deg", proc.stdout)
    assert m, proc.stdout
    assert float(m.group(2)) < 1.0, proc.stdout
