#!/usr/bin/env bash
# Re-makes wiser-mini's committed weights in one command: the knowledge table, the corpus, the
# training, the knowledge second hop (chosen on the catalog's training split) and the catalog probe (mini/README.md, "Making it").
#
#   bash mini/pretrain.sh [WORK_DIR] [OUT_DIR]
#
# WORK_DIR (default wiser-mini-work) holds the scene facts, knowledge.json and the corpus (1.8 GB
# at the default size); OUT_DIR (default mini/weights) gets wiser-mini.pt, manifest.json, train_log.jsonl,
# loss.png and probe.json. SCENES, FRAMES, STEPS and SEED override the committed configuration
# (4000, 6, 5000, 0), e.g. for a quick try. Needs build/wiser (scripts/build.sh wiser) and the
# packages of scripts/install-deps.sh. The corpus step resumes if interrupted.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-wiser-mini-work}
out=${2:-mini/weights}
scenes=${SCENES:-4000} frames=${FRAMES:-6} steps=${STEPS:-5000} seed=${SEED:-0}
mkdir -p "$work" "$out"
build/wiser facts --out "$work/scene_facts.json" --cards-dir "$work/cards"
/usr/bin/python3 -m mini.knowledge --facts "$work/scene_facts.json" --out "$work/knowledge.json"
build/wiser corpus --knowledge "$work/knowledge.json" --out "$work/corpus" \
  --scenes "$scenes" --frames "$frames" --seed "$seed"
val=$(( scenes >= 2000 ? 200 : (scenes + 9) / 10 ))
LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-openmp OMP_WAIT_POLICY=PASSIVE \
  /usr/bin/python3 -m mini.train --corpus "$work/corpus" --knowledge "$work/knowledge.json" \
  --out "$out" --steps "$steps" --seed "$seed" --val-scenes "$val" \
  --eval-every "$(( steps >= 1000 ? 1000 : steps ))"
OMP_WAIT_POLICY=PASSIVE /usr/bin/python3 -m mini.second_hop --weights "$out/wiser-mini.pt" \
  --knowledge "$work/knowledge.json"
OMP_WAIT_POLICY=PASSIVE /usr/bin/python3 -m mini.probe --weights "$out/wiser-mini.pt" \
  --out "$out/probe.json" --manifest "$out/manifest.json"
echo "pretrain: weights in $out (manifest.json has the figures)" >&2
