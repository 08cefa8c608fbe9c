#!/usr/bin/env bash
# Builds wiser with AddressSanitizer and UndefinedBehaviorSanitizer (GCC, -O1,
# no debug info) in ./build-asan and runs the test suite there (every test
# uses a few tasks; whole splits are the main job's). Any sanitizer report
# fails the test it happens in (-fno-sanitize-recover, halt_on_error); leak
# checking is on.
#
# EIGEN_MALLOC_ALREADY_ALIGNED=1: under __SANITIZE_ADDRESS__ Eigen's Memory.h
# switches to its handmade aligned allocation, so our instrumented code would
# free with that scheme the point clouds Debian's uninstrumented PCL allocated
# with plain malloc (a false heap-buffer-overflow); this keeps both sides on
# malloc.
#
# usage: scripts/sanitize.sh [--target T]... [CTEST_ARGS...]
#   e.g. scripts/sanitize.sh --target transport_test -R '^transport'
# --target builds only those targets (and what they link) instead of
# everything; give ctest a matching -R then. Prints the build and test wall
# times; exit 0 if every test passed.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-asan
targets=()
while [ $# -ge 2 ] && [ "$1" = "--target" ]; do
  targets+=(--target "$2")
  shift 2
done
sanitize="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
flags="$sanitize -O1 -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
start=$(date +%s)
# Build type "ASan": only the flags above (the project's Release flags would add -O2).
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=ASan -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="$sanitize" -DCMAKE_SHARED_LINKER_FLAGS="$sanitize" \
  > "$build.log" 2>&1 || { cat "$build.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" "${targets[@]}" >> "$build.log" 2>&1 ||
  { tail -n 80 "$build.log"; exit 1; }
built=$(date +%s)
echo "sanitize.sh: built in $((built - start)) s (log in $build.log)" >&2

export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
# Leaks of third-party libraries only (OSMesa's per-context state); see the file.
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitize/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
set +e
(cd "$build" && ctest --output-on-failure -j "$(nproc)" --timeout 1800 "$@")
code=$?
set -e
done_at=$(date +%s)
echo "sanitize.sh: build $((built - start)) s, tests $((done_at - built)) s, total $((done_at - start)) s; ctest exit $code" >&2
exit "$code"
