"""`pip install .` gives the commands too: the wheel (pyproject.toml, scikit-build-core) holds the package and
omni_calibrate, omni_convert and omni_render (the renderer when the build has it), installed into a new virtual
environment they work there on their own, and the demo runs through them.

Cost: the wheel is built with this environment's scikit-build-core and pybind11 (--no-build-isolation) in the
source tree's fixed build folder (pyproject.toml: build-wheel/{wheel_tag}), so after the first run it is an
incremental build; the first one compiles the library, the bindings and the tools, which ccache (when installed,
as scripts/setup.sh does) serves from the dev build's objects. The new
environment gets the wheel without its dependencies and borrows this environment's numpy through a .pth file, so
the test needs no network (what pip resolves from PyPI is pip's business, not the wheel's)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy
import pytest

from conftest import SAMPLES, build_folder

ROOT = Path(__file__).resolve().parent.parent
TOOLS = ["omni_calibrate", "omni_convert", "omni_render"]


def clean_env(**extra):
    """The environment of a user's shell: no PYTHONPATH to a build folder, no CVOMNI_* overrides."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH" and not k.startswith("CVOMNI_")}
    env.update(extra)
    return env


def run(cmd, timeout, **kw):
    proc = subprocess.run([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=timeout, **kw)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stdout[-4000:]}"
    return proc.stdout


def cached_compiler(cache):
    for line in cache.read_text().splitlines() if cache.is_file() else []:
        if line.startswith("CMAKE_CXX_COMPILER:"):
            return line.split("=", 1)[1]
    return None


def dev_build_compiler():
    """-C options that give the wheel's build the compiler of the dev build (its CMakeCache.txt), if known. A wheel
    build folder configured with another compiler loses its cache first: CMake would otherwise delete it itself and
    configure again without scikit-build-core's settings (Python, pybind11)."""
    compiler = cached_compiler(build_folder() / "CMakeCache.txt")
    if compiler is None:
        return []
    for cache in (ROOT / "build-wheel").glob("*/CMakeCache.txt"):
        if cached_compiler(cache) != compiler:
            cache.unlink()
            shutil.rmtree(cache.parent / "CMakeFiles", ignore_errors=True)
    return ["-C", "cmake.define.CMAKE_CXX_COMPILER=" + compiler]


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pip_install")
    wheels = tmp / "wheels"
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-build-isolation", "--no-deps", "-q", "-w", wheels, ROOT]
    if shutil.which("ccache"):
        # The dev build's compiler, by the same name: ccache then serves the objects `make build` compiled
        # (scikit-build-core would otherwise pick g++ where CMake picked c++, and ccache hashes the name).
        cmd[5:5] = ["-C", "cmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache", *dev_build_compiler()]
    run(cmd, timeout=3600, env=clean_env())
    wheel = sorted(wheels.glob("cvomni-*.whl"))
    assert len(wheel) == 1, wheel
    env_dir = tmp / "venv"
    run([sys.executable, "-m", "venv", env_dir], timeout=300)
    py = env_dir / "bin" / "python"
    run([py, "-m", "pip", "install", "-q", "--no-deps", "--no-index", wheel[0]], timeout=300, env=clean_env())
    site = Path(run([py, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], timeout=60).strip())
    (site / "numpy_of_the_test_environment.pth").write_text(str(Path(numpy.__file__).resolve().parent.parent) + "\n")
    return env_dir


def expected_tools():
    """omni_render is in the wheel when Embree and OpenImageIO are installed, which the dev build tells."""
    return [t for t in TOOLS if t != "omni_render" or (build_folder() / "bin" / "omni_render").is_file()]


def test_the_wheel_installs_the_commands(venv):
    bindir = venv / "bin"
    for tool in expected_tools():
        exe = bindir / tool
        assert exe.is_file() and os.access(exe, os.X_OK), f"{tool} is not installed in {bindir}"
        out = run([exe, "--help"], timeout=60, env=clean_env(), cwd=venv)
        assert f"Usage: {exe}" in out or "Usage:" in out, out[:500]
        assert "--help" in out
    # The package is the installed one, with its extension, and finds the installed commands first.
    out = run([bindir / "python", "-c", "import cvomni, cvomni.calibrate as c; print(cvomni.__file__); "
               "print(c.find_executable('omni_calibrate')); print(cvomni.OMNI_RANSAC, cvomni.RANSAC)"],
              timeout=60, env=clean_env(), cwd=venv)
    module, exe, consts = out.strip().splitlines()
    assert Path(module).resolve().is_relative_to(venv.resolve()), module
    assert Path(exe).resolve() == (bindir / "omni_calibrate").resolve(), exe
    assert consts == "8 8"


def test_python_m_cvomni_calibrate_runs_the_command(venv):
    py = venv / "bin" / "python"
    out = run([py, "-m", "cvomni.calibrate", "--help"], timeout=60, env=clean_env(), cwd=venv)
    assert "omni_calibrate" in out and "--images" in out and "--fov" in out
    # Its exit code is the command's: a bad command line is > 1, with the command's message.
    proc = subprocess.run([str(py), "-m", "cvomni.calibrate", "--no-such-flag"], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=60, env=clean_env(), cwd=venv)
    assert proc.returncode > 1 and "Run with --help" in proc.stdout, proc.stdout


def test_the_demo_runs_through_the_installed_commands(venv, tmp_path):
    if "omni_render" not in expected_tools():
        pytest.skip("this build has no omni_render (Embree or OpenImageIO not installed)")
    py = venv / "bin" / "python"
    out = run([py, SAMPLES / "demo.py", "--out", tmp_path / "demo", "--frames", "4", "--size", "320"], timeout=900,
              env=clean_env(), cwd=tmp_path)
    assert "ray-angle error over the view field" in out, out[-2000:]
    assert (tmp_path / "demo" / "calib.json").is_file()

