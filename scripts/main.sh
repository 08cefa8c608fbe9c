#!/usr/bin/env bash
# The main job: installs what is missing, builds, renders the reset scene from
# every camera into out/render/, runs the scripted grasp check, and runs the
# privileged expert on every task of both splits (the Grasp / Reach / Success
# table).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
mkdir -p out
./build/wiser render --out out/render --cards-dir out/cards
./build/wiser grasp-check --cards-dir out/cards
./build/wiser expert --split both --picture-cache out/pictures
