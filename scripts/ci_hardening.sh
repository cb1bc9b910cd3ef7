#!/usr/bin/env bash
# Hardening checks of cvomni, run by `make test-hardening` (and so by `make test` and .ci/run). One build serves
# both halves: clang 14 with -DCVOMNI_FUZZ=ON instruments the whole tree with AddressSanitizer +
# UndefinedBehaviorSanitizer (and libFuzzer's coverage hooks) and builds the library, the renderer, the tools, their
# C++ tests and the libFuzzer harnesses.
#  1. ctest in it: every C++ test under ASan + UBSan, among them the fuzz_*_corpus and fuzz_*_regressions tests
#     (label fuzz), where each harness replays its seed corpus and regressions/;
#  2. each harness then fuzzes for FUZZ_SECONDS; a crash input is copied into the harness's regressions/ folder
#     (replayed by ctest from then on) and the script fails.
# Environment: HARDENING_BUILD (build-hardening), FUZZ_SECONDS (25), FUZZ_SEED (1: the same mutations every CI
#              run; set another to explore), JOBS (2),
#              HARDENING_SKIP_ASAN=1: only the harnesses are built, ctest runs only their replays;
#              HARDENING_SKIP_FUZZ=1: no fuzzing after ctest.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
BUILD="${HARDENING_BUILD:-build-hardening}"
FUZZ_SECONDS="${FUZZ_SECONDS:-25}"
JOBS="${JOBS:-2}"
SUPP="$ROOT/scripts/lsan.supp"
# OIIO's TextureSystem::destroy deletes through a base pointer of another size (OIIO's bug, not ours).
export ASAN_OPTIONS="new_delete_type_mismatch=0:detect_leaks=1:abort_on_error=1:strict_string_checks=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$SUPP:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
t0=$(date +%s)

echo "== ASan + UBSan + libFuzzer build ($BUILD, clang)"
mkdir -p "$BUILD"
# Only what the tests and the harnesses need: no Python module, no benchmarks; -O1 keeps the build and tests quick.
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCVOMNI_BUILD_PYTHON=OFF -DCVOMNI_BUILD_PERF=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DCVOMNI_FUZZ=ON \
  > "$BUILD/configure.log" 2>&1 || { cat "$BUILD/configure.log"; exit 1; }
FUZZERS=(find_omni_essential polyeig image_load camera camera_file)
if grep -q "^fuzz_scene_loader:" <(ninja -C "$BUILD" -t targets all 2>/dev/null); then FUZZERS+=(scene_loader); fi
if [ "${HARDENING_SKIP_ASAN:-0}" = 1 ]; then
  cmake --build "$BUILD" -j "$JOBS" --target "${FUZZERS[@]/#/fuzz_}"
  echo "== replay of the seed corpora and regressions"
  (cd "$BUILD" && ctest --output-on-failure -L fuzz -j "$JOBS")
else
  cmake --build "$BUILD" -j "$JOBS"
  echo "== ctest under ASan + UBSan (the harnesses' replays among the tests)"
  (cd "$BUILD" && ctest --output-on-failure -j "$JOBS" --timeout 1200)
fi

if [ "${HARDENING_SKIP_FUZZ:-0}" != 1 ]; then
  status=0
  for f in "${FUZZERS[@]}"; do
    if [ "$f" = scene_loader ]; then base=render/fuzz; else base=modules/omni/fuzz; fi
    work="$BUILD/fuzz-work/$f"
    mkdir -p "$work/corpus" "$work/artifacts"
    echo "== fuzz_$f for ${FUZZ_SECONDS}s"
    # New inputs go to the build's working corpus (seeded from the repository's), not into the repository.
    set +e
    "$BUILD/bin/fuzz_$f" "$work/corpus" "$base/corpus/$f" -max_total_time="$FUZZ_SECONDS" -seed="${FUZZ_SEED:-1}" -timeout=20 \
      -rss_limit_mb=2560 -print_final_stats=1 -artifact_prefix="$work/artifacts/" \
      > "$work/log.txt" 2>&1
    rc=$?
    set -e
    runs=$(grep -o "stat::number_of_executed_units: *[0-9]*" "$work/log.txt" | grep -o "[0-9]*$" || echo "?")
    echo "   fuzz_$f: $runs executions, exit $rc"
    if [ $rc -ne 0 ]; then
      status=1
      tail -n 40 "$work/log.txt"
      for a in "$work"/artifacts/*; do
        [ -f "$a" ] || continue
        cp "$a" "$base/regressions/$f/"
        echo "   crash input saved as $base/regressions/$f/$(basename "$a"): fix it, then commit it (it is replayed by ctest)"
      done
    fi
  done
  [ $status -eq 0 ] || { echo "fuzzing found a problem (see above)"; exit 1; }
fi
echo "== hardening checks passed in $(( $(date +%s) - t0 )) s"
