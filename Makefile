# cvomni: thin wrappers around scripts/setup.sh, cmake, ctest and pytest.
BUILD  ?= build
VENV   ?= .venv
PY     := $(abspath $(VENV))/bin/python
JOBS   ?= $(shell nproc)
CMAKE_ARGS ?=
# ccache (installed by setup; looked up when configuring, after setup) serves the same objects again to the
# wheel's own build of the same sources (`pip install .`, tests/test_pip_install.py).
LAUNCHER = $$(command -v ccache >/dev/null && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)

.PHONY: all setup configure build test test-hardening demo demo-realistic clean

all: build

setup:
	@bash scripts/setup.sh

configure: setup
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DPython_EXECUTABLE=$(PY) -Dpybind11_DIR=$$($(PY) -m pybind11 --cmakedir) $(LAUNCHER) $(CMAKE_ARGS) > $(BUILD).configure.log 2>&1 \
	  || (cat $(BUILD).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900
	PYTHONPATH=$(abspath $(BUILD))/python $(PY) -m pytest -q -n $(JOBS) --dist loadfile python/tests tests
	@$(MAKE) --no-print-directory test-hardening

# One clang build with ASan + UBSan and the libFuzzer harnesses (build-hardening): ctest in it, then bounded
# libFuzzer runs; see the script.
test-hardening: setup
	JOBS=$(JOBS) bash scripts/ci_hardening.sh

demo: build
	PYTHONPATH=$(abspath $(BUILD))/python $(PY) samples/demo.py --build $(BUILD)

demo-realistic: build
	PYTHONPATH=$(abspath $(BUILD))/python $(PY) samples/demo.py --build $(BUILD) --realistic

clean:
	rm -rf $(BUILD) $(BUILD).configure.log
