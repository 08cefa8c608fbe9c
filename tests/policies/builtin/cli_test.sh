#!/bin/bash
# `wiser eval` with the built-in planner: bad planner flags exit 2 with a
# clear message; the oracle GWM-MPC solves two test tasks end to end and
# records its provenance.
# usage: cli_test.sh WISER WORK_DIR
set -u
wiser=$1
work=$2
pictures=${TMPDIR:-/tmp}/wiser-test-assets/pictures
rm -rf "$work"
mkdir -p "$work"
failures=0

# check NAME EXPECTED_RC EXPECTED_TEXT COMMAND...
check() {
  local name=$1 want_rc=$2 want_text=$3
  shift 3
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [ "$rc" -ne "$want_rc" ] || ! grep -qF -- "$want_text" <<<"$out"; then
    echo "FAIL: $name: exit $rc (want $want_rc), output:"
    echo "$out" | tail -20
    failures=$((failures + 1))
  else
    echo "ok: $name"
  fi
}

check "unknown backend is a usage error" 2 \
  "--backend: 'bogus' is invalid; valid: oracle, uniform, embeddings, gwm-server" \
  "$wiser" eval --policy gwm-mpc --backend bogus --run-dir "$work/bad"
check "keyframes beyond the horizon are a usage error" 2 \
  "keyframes 70 is invalid; valid: 2..horizon (60)" \
  "$wiser" eval --policy gt-mpc --keyframes 70 --run-dir "$work/bad"
check "oracle GWM-MPC runs two test tasks" 0 "GWM-MPC (oracle)" \
  "$wiser" eval --policy gwm-mpc --backend oracle --split test \
  --filter '^test/animal/(0|7)$' --picture-cache "$pictures" --frames=false --run-dir "$work/run"

/usr/bin/python3 - "$work/run" <<'PY' || failures=$((failures + 1))
import json, sys
run = sys.argv[1]
records = [json.loads(line) for line in open(run + "/episodes.jsonl")]
outcomes = sorted((r["task_id"], r["outcome"]) for r in records)
assert outcomes == [("test/animal/0", "success"), ("test/animal/7", "success")], outcomes
header = json.load(open(run + "/run.json"))
policy = header["context"]["policy"]
assert policy["name"] == "gwm-mpc", policy
assert policy["declared_replan_steps"] == 20, policy
assert policy["parameters"]["privileged"] is True, policy
assert policy["parameters"]["planner"]["keyframe_offsets"] == [0, 11, 23, 35, 47, 59], policy
assert all(q["rows"] == 59 for r in records for q in r["queries"]), "chunks of 59 rows"
print("ok: both episodes succeeded; provenance recorded")
PY

[ "$failures" -eq 0 ] || { echo "$failures check(s) failed"; exit 1; }
