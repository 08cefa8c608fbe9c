#!/usr/bin/env bash
# The main job: installs what is missing, builds, checks the world (renders
# of every camera, the scripted grasp check), evaluates every built-in policy
# that needs no external service on both splits, adds the logged baselines,
# builds the leaderboard and its static site, and prints the table.
#
# Runs go to out/runs-<git revision>/: re-running the job resumes them; a new
# revision starts fresh folders. The site is written to out/site/. Each part's
# wall time is printed as it ends and again, all together, at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
parts=()
part() {  # NAME COMMAND...: runs COMMAND and records its wall time
  local name=$1 t0=$SECONDS
  shift
  echo "== $name" >&2
  "$@"
  parts+=("$name $((SECONDS - t0))")
  echo "== $name: $((SECONDS - t0)) s" >&2
}
part install-deps bash scripts/install-deps.sh
part build bash scripts/build.sh wiser
mkdir -p out
wiser=./build/wiser
pictures=out/pictures
part render $wiser render --out out/render --cards-dir out/cards
part grasp-check $wiser grasp-check --cards-dir out/cards

# The revision the binary was built from (common/revision.h), as its run folders record it.
revision=$($wiser version | sed -n 's/.*(git \(.*\))$/\1/p')
runs=out/runs-$revision
mkdir -p "$runs"
eval_policy() {  # NAME [eval flags...]
  local name=$1
  shift
  part "$name" $wiser eval --split both --jobs 2 --picture-cache "$pictures" \
    --run-dir "$runs/$name" --label "$name" "$@"
}
eval_policy expert --policy expert
if $wiser eval --help | grep -- "--backend" >/dev/null; then
  eval_policy gwm-mpc-oracle --policy gwm-mpc --backend oracle
  eval_policy gt-mpc-oracle --policy gt-mpc --backend oracle
  eval_policy gwm-mpc-uniform --policy gwm-mpc --backend uniform
  # wiser-mini's committed weights in the harness: a replan's time, the scorer's share of it.
  # Its full-split runs are logged baselines (baselines/*-mini), replayed below.
  part mini-scorer $wiser bench gwm --policy gt-mpc --backend mini --repeats 2 \
    --picture-cache "$pictures"
fi
# Baselines delivered as run logs: the leaderboard replays them to verify.
for logged in baselines/*/; do
  [ -f "$logged/run.json" ] || continue
  name=$(basename "$logged")
  rm -rf "${runs:?}/$name"
  cp -r "$logged" "$runs/$name"
done

part leaderboard $wiser leaderboard "$runs" --out out/site --picture-cache "$pictures" --jobs 2
{
  echo "main job wall time, per part (s):"
  for p in "${parts[@]}"; do printf '  %-18s %6s\n' "${p% *}" "${p##* }"; done
  printf '  %-18s %6s\n' total "$SECONDS"
  echo "site: $(pwd)/out/site/index.html"
} >&2
