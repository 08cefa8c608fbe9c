#!/usr/bin/env bash
# Configures and builds wiser (Release) in ./build. Used by main.sh and test.sh.
# With arguments, builds only those CMake targets (main.sh: `wiser`, which
# leaves out the tests and their GoogleTest units); without, everything.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > build.log 2>&1 || { cat build.log; exit 1; }
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build build -j "$(nproc)" "${targets[@]}" >> build.log 2>&1 || { tail -n 80 build.log; exit 1; }
echo "build: ok${*:+ (targets: $*)} (log in build.log)" >&2
