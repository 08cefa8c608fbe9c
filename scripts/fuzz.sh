#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/, clang 14, ASan + UBSan) in
# ./build-fuzz and runs each for SECONDS (default 60), printing its executions
# and crashes. Each target's corpus grows in build-fuzz/corpus/<target>
# (seeded from the committed tests/fuzz/corpus/<target>); crash, leak, timeout
# and out-of-memory inputs land in build-fuzz/artifacts/<target>/. Add a
# reproducer to tests/fuzz/corpus/<target>/ once it is fixed: CTest replays
# that corpus in every build (fuzz_corpus.<target>).
#
# usage: scripts/fuzz.sh [SECONDS] [TARGET...]   (targets: msgpack ndarray
#        ws_server ws_client http_response catalog asset_pack)
# Exit 0 if no target crashed, 1 otherwise, 2 for a usage error.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "fuzz.sh: SECONDS must be a positive integer, got '$seconds'" >&2
  exit 2
fi
shift || true
all=(msgpack ndarray ws_server ws_client http_response catalog asset_pack)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")
for t in "${targets[@]}"; do
  if ! printf '%s\n' "${all[@]}" | grep -qx "$t"; then
    echo "fuzz.sh: unknown target '$t'; valid: ${all[*]}" >&2
    exit 2
  fi
done
bash scripts/install-deps.sh clang-14 libfuzzer-14-dev libclang-rt-14-dev

build=build-fuzz
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DWISER_FUZZ=ON \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 > "$build.log" 2>&1 ||
    { cat "$build.log"; exit 1; }
fi
start=$(date +%s)
cmake --build "$build" -j "$(nproc)" --target fuzz_targets >> "$build.log" 2>&1 ||
  { tail -n 60 "$build.log"; exit 1; }
echo "fuzz.sh: targets built in $(( $(date +%s) - start )) s (log in $build.log)" >&2

crashed=0
rows=()
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  artifacts="$build/artifacts/$t"
  mkdir -p "$corpus" "$artifacts"
  before=$(find "$artifacts" -type f | wc -l)
  log="$build/$t.log"
  set +e
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:symbolize=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$build/tests/fuzz/${t}_fuzz" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" "tests/fuzz/corpus/$t" \
    > "$log" 2>&1
  code=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -n 1)
  [ -z "$runs" ] && runs=$(grep -o '^#[0-9]*' "$log" | tail -n 1 | tr -d '#')
  new=$(( $(find "$artifacts" -type f | wc -l) - before ))
  if [ "$code" -ne 0 ] && [ "$new" -eq 0 ]; then new=1; fi  # died without an artifact
  [ "$new" -gt 0 ] && crashed=1
  rows+=("$(printf '| %-13s | %12s | %9s | %7s | %7s |' "$t" "${runs:-?}" \
    "$(( ${runs:-0} / seconds ))" "$(find "$corpus" -type f | wc -l)" "$new")")
  if [ "$new" -gt 0 ]; then
    echo "fuzz.sh: $t crashed (exit $code); see $log and $artifacts/" >&2
    grep -m 5 -E 'ERROR: |runtime error|SUMMARY' "$log" >&2 || true
  fi
done
echo "fuzz.sh: $seconds s per target"
echo "| target        |   executions |  execs/s |  corpus | crashes |"
echo "|---------------|--------------|----------|---------|---------|"
printf '%s\n' "${rows[@]}"
exit "$crashed"
