#!/usr/bin/env bash
# Hardening checks of cvomni, run by `make test-hardening` (and so by `make test` and .ci/run):
#  1. an AddressSanitizer + UndefinedBehaviorSanitizer build (GCC, -DCVOMNI_SANITIZE=ON) of the library, the
#     renderer, omni_calibrate and their C++ tests, and ctest in it;
#  2. the libFuzzer harnesses (clang 14, -DCVOMNI_FUZZ=ON): each replays its seed corpus and regressions/, then
#     fuzzes for FUZZ_SECONDS; a crash input is copied into the harness's regressions/ folder (replayed by the
#     fuzz_*_regressions ctests from then on) and the script fails.
# Environment: ASAN_BUILD (build-asan), FUZZ_BUILD (build-fuzz), FUZZ_SECONDS (25), FUZZ_SEED (1: the same
#              mutations every CI run; set another to explore), JOBS (2),
#              HARDENING_SKIP_ASAN=1 / HARDENING_SKIP_FUZZ=1 to run one half.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
ASAN_BUILD="${ASAN_BUILD:-build-asan}"
FUZZ_BUILD="${FUZZ_BUILD:-build-fuzz}"
FUZZ_SECONDS="${FUZZ_SECONDS:-25}"
JOBS="${JOBS:-2}"
SUPP="$ROOT/scripts/lsan.supp"
# OIIO's TextureSystem::destroy deletes through a base pointer of another size (OIIO's bug, not ours).
export ASAN_OPTIONS="new_delete_type_mismatch=0:detect_leaks=1:abort_on_error=1:strict_string_checks=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$SUPP:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# Only what the tests need: no Python module, no benchmarks; -O1 keeps the instrumented build and tests quick.
COMMON=(-G Ninja -DCVOMNI_BUILD_PYTHON=OFF -DCVOMNI_BUILD_PERF=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo
        "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG")
# gold links GCC's instrumented programs in about half the time of the default linker (binutils has both; with
# clang's libFuzzer runtime it warns on every ASan symbol, so the fuzz build keeps the default).
ASAN_LINK=()
if command -v ld.gold >/dev/null; then ASAN_LINK=(-DCMAKE_EXE_LINKER_FLAGS=-fuse-ld=gold); fi
t0=$(date +%s)

if [ "${HARDENING_SKIP_ASAN:-0}" != 1 ]; then
  echo "== ASan + UBSan build ($ASAN_BUILD)"
  mkdir -p "$ASAN_BUILD"
  cmake -S . -B "$ASAN_BUILD" "${COMMON[@]}" "${ASAN_LINK[@]}" -DCVOMNI_SANITIZE=ON > "$ASAN_BUILD/configure.log" 2>&1 \
    || { cat "$ASAN_BUILD/configure.log"; exit 1; }
  cmake --build "$ASAN_BUILD" -j "$JOBS"
  echo "== ctest under ASan + UBSan"
  (cd "$ASAN_BUILD" && ctest --output-on-failure -j "$JOBS" --timeout 1200)
fi

if [ "${HARDENING_SKIP_FUZZ:-0}" != 1 ]; then
  echo "== libFuzzer build ($FUZZ_BUILD, clang)"
  mkdir -p "$FUZZ_BUILD"
  CC=clang CXX=clang++ cmake -S . -B "$FUZZ_BUILD" "${COMMON[@]}" -DCVOMNI_FUZZ=ON > "$FUZZ_BUILD/configure.log" 2>&1 \
    || { cat "$FUZZ_BUILD/configure.log"; exit 1; }
  FUZZERS=(find_omni_essential polyeig image_load camera camera_file)
  targets=(fuzz_find_omni_essential fuzz_polyeig fuzz_image_load fuzz_camera fuzz_camera_file)
  if grep -q "^fuzz_scene_loader:" <(ninja -C "$FUZZ_BUILD" -t targets all 2>/dev/null); then
    FUZZERS+=(scene_loader); targets+=(fuzz_scene_loader)
  fi
  cmake --build "$FUZZ_BUILD" -j "$JOBS" --target "${targets[@]}"
  echo "== replay of the seed corpora and regressions"
  (cd "$FUZZ_BUILD" && ctest --output-on-failure -L fuzz -j "$JOBS")
  status=0
  for f in "${FUZZERS[@]}"; do
    if [ "$f" = scene_loader ]; then base=render/fuzz; else base=modules/omni/fuzz; fi
    work="$FUZZ_BUILD/fuzz-work/$f"
    mkdir -p "$work/corpus" "$work/artifacts"
    echo "== fuzz_$f for ${FUZZ_SECONDS}s"
    # New inputs go to the build's working corpus (seeded from the repository's), not into the repository.
    set +e
    "$FUZZ_BUILD/bin/fuzz_$f" "$work/corpus" "$base/corpus/$f" -max_total_time="$FUZZ_SECONDS" -seed="${FUZZ_SEED:-1}" -timeout=20 \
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
