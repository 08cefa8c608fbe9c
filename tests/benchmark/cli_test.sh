#!/usr/bin/env bash
# CLI tests of the `wiser` binary: exit codes and messages.
# usage: cli_test.sh WISER_BINARY WORK_DIR [mujoco]
# (the third argument says the build has the MuJoCo peer)
set -u
wiser="$1"
work="$2"
mujoco="${3:-}"
mkdir -p "$work"
failures=0
checks=0
check() {  # name, expected exit code, expected stderr/stdout substring, command...
  checks=$((checks + 1))
  local name="$1" code="$2" needle="$3"
  shift 3
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [ "$rc" -ne "$code" ] || [[ "$out" != *"$needle"* ]]; then
    echo "FAIL $name: exit $rc (wanted $code), output:"
    echo "$out" | head -20
    failures=$((failures + 1))
  else
    echo "ok   $name"
  fi
}
check "no command is a usage error" 2 "usage: wiser <command>" "$wiser"
check "unknown command" 2 "unknown command 'rendr'; did you mean 'render'? valid: render" \
  "$wiser" rendr
check "unknown flag" 2 "unknown flag '--outt'; did you mean '--out'? valid: --out" \
  "$wiser" render --outt x
check "an error names the command once" 2 "wiser eval: unknown flag '--polcy'; did you mean '--policy'?" \
  "$wiser" eval --polcy expert
help_usages=$("$wiser" report --help | grep -c "^usage:")
checks=$((checks + 1))
if [ "$help_usages" -ne 1 ]; then
  echo "FAIL report --help prints 'usage:' $help_usages times (wanted once)"
  failures=$((failures + 1))
else
  echo "ok   report --help prints one usage line"
fi
check "eval runs the standard protocol by default" 0 "575 test/food_extra/11 episode 0" \
  "$wiser" eval --policy expert --dry-run --run-dir "$work/dry"
check "an empty selection names the split and what --split both would match" 2 \
  "no task matches the selection (--split test, every category, --filter '^train/animal/0\$'" \
  "$wiser" eval --policy expert --split test --filter '^train/animal/0$' --run-dir "$work/empty"
check "an empty selection says what --split both matches" 2 "with --split both it matches 1 task" \
  "$wiser" eval --policy expert --split test --filter '^train/animal/0$' --run-dir "$work/empty"
check "bad int" 2 "--wrist-size: 'big' is invalid; valid: an integer in [16, 2048]" \
  "$wiser" render --wrist-size big
check "missing value" 2 "--out: missing value" "$wiser" render --out
check "bad choice" 2 "--integrator: 'euler' is invalid; valid: implicit-euler, rk-merson" \
  "$wiser" bench sim --integrator euler
check "unknown physics version" 2 "--physics-version: '3' is invalid; valid: an integer in [1, 2]" \
  "$wiser" grasp-check --physics-version 3 --cards-dir "$work/cards"
check "sleeping needs the implicit integrator" 1 \
  "sleeping cubes need the implicit-euler integrator (got 'rk3')" \
  "$wiser" grasp-check --integrator rk3 --cards-dir "$work/cards"
check "a step that does not divide the control period" 1 \
  "fixed step 0.003 s does not divide the control period" \
  "$wiser" grasp-check --fixed-step 0.003 --cards-dir "$work/cards"
check "grasp check in physics version 1" 0 "grasp check (cube slot 1): PASS" \
  "$wiser" grasp-check --physics-version 1 --hold-s 0.5 --cards-dir "$work/cards"
# bench sim, run once. The v1 column of the speed-up rows is 1.00 by construction, so the checks
# read the v2 column: its speed-up must be a measured figure (a number), but how large it is is a
# timing, which tests never assert (STYLE.md: speed lives in `wiser bench`); what is exact is
# that v2 is another integrator, which takes another number of steps than v1.
check "bench sim puts v1 and v2 side by side" 0 "| speed-up over v1, wall (median of pairs)     |" \
  "$wiser" bench sim --physics-only --repeats 1 --cards-dir "$work/cards"
sim_table=$("$wiser" bench sim --physics-only --repeats 1 --cards-dir "$work/cards" 2>/dev/null)
checks=$((checks + 1))
speedup=$(echo "$sim_table" |
  sed -n 's/^| speed-up over v1, wall (median of pairs) *| *1\.00 | *\([0-9]*\.[0-9][0-9]\) |$/\1/p')
if [ -n "$speedup" ]; then
  echo "ok   bench sim: the v2 speed-up is a measured figure (${speedup}x)"
else
  echo "FAIL bench sim: no v2 speed-up figure beside v1's 1.00 in the table:"
  echo "$sim_table" | head -20
  failures=$((failures + 1))
fi
checks=$((checks + 1))
steps=$(echo "$sim_table" |
  sed -n 's/^| integrator steps per episode *| *\([0-9]*\) | *\([0-9]*\) |$/\1 \2/p')
if [ -n "$steps" ] && [ "${steps% *}" != "${steps#* }" ]; then
  echo "ok   bench sim: v1 and v2 take different integrator steps (${steps% *} vs ${steps#* })"
else
  echo "FAIL bench sim: wanted v1 and v2 integrator steps that differ, got '${steps}'"
  failures=$((failures + 1))
fi
if [ "$mujoco" = mujoco ]; then
  check "bench sim with the MuJoCo peer" 0 "MuJoCo 2.2" \
    "$wiser" bench sim --physics-only --repeats 1 --peer mujoco --cards-dir "$work/cards"
else
  check "bench sim without the MuJoCo peer says why" 1 "built without MuJoCo's headers" \
    "$wiser" bench sim --physics-only --repeats 1 --peer mujoco --cards-dir "$work/cards"
fi
check "unknown benchmark" 2 "unknown benchmark 'gpu'; valid: sim, demos" "$wiser" bench gpu
check "bench alone asks which benchmark" 2 "which benchmark? one of sim, demos, socket, gwm, env" "$wiser" bench
check "bench env: a bad int names the valid range" 2 \
  "--repeats: 'many' is invalid; valid: an integer in [1, 100]" "$wiser" bench env --repeats many
check "serve's refusal names the command once" 2 "wiser serve: --token-file '$work/no-token' cannot be read" \
  "$wiser" serve --token-file "$work/no-token" --run-dir "$work/serve-refused"
check "merge needs the folder to create" 2 "wiser merge: --run-dir DIR is required" \
  "$wiser" merge "$work/shard0"
check "merge takes --run-dir or its former name --out, not both" 2 \
  "--out is the former name of --run-dir; give one of them" \
  "$wiser" merge --run-dir "$work/m1" --out "$work/m2" "$work/shard0"
check "bench demos reports each worker's rate" 0 "one worker's demos/s: the slowest" \
  "$wiser" bench demos --jobs 2 --count 1 --repeats 1 --picture-cache "$work/pictures"
check "help exits 0" 0 "--cube-slot" "$wiser" grasp-check --help
check "version" 0 "wiser 0.1.0" "$wiser" version
check "unknown GL driver is a clear error, not a crash" 1 "GALLIUM_DRIVER='bogus' is not a driver" \
  env GALLIUM_DRIVER=bogus "$wiser" render --out "$work/bogus" --cards-dir "$work/cards"
check "unwritable asset folder" 1 "test cards: cannot create '/proc/nonexistent-dir'" \
  "$wiser" render --out "$work/bad" --cards-dir /proc/nonexistent-dir
check "render writes images" 0 "wrote main.png" "$wiser" render --out "$work/render" \
  --cards-dir "$work/cards"
for f in main.png wrist.png main_depth.png main_segmentation.png main_robot_only.png segments.json \
    scene_facts.json; do
  checks=$((checks + 1))
  if [ ! -s "$work/render/$f" ]; then
    echo "FAIL render output $f missing"
    failures=$((failures + 1))
  fi
done
# The caches are per user, not per working directory: $XDG_CACHE_HOME/wiser, else ~/.cache/wiser.
mkdir -p "$work/elsewhere"
check "render's cards go to \$XDG_CACHE_HOME/wiser/cards by default" 0 "wrote main.png" \
  bash -c "cd '$work/elsewhere' && XDG_CACHE_HOME='$work/xdg' HOME='$work/home' \
    '$wiser' render --out '$work/render_xdg'"
check "without XDG_CACHE_HOME, ~/.cache/wiser/cards" 0 "wrote main.png" \
  bash -c "cd '$work/elsewhere' && env -u XDG_CACHE_HOME HOME='$work/home' \
    '$wiser' render --out '$work/render_home'"
for dir in "$work/xdg/wiser/cards" "$work/home/.cache/wiser/cards"; do
  checks=$((checks + 1))
  if [ -z "$(ls -A "$dir" 2>/dev/null)" ]; then
    echo "FAIL no pictures in the per-user cache $dir"
    failures=$((failures + 1))
  fi
done
checks=$((checks + 1))
if [ -e "$work/elsewhere/wiser-cache" ]; then
  echo "FAIL render wrote a wiser-cache/ into its working directory"
  failures=$((failures + 1))
fi
check "--picture-cache defaults to \$XDG_CACHE_HOME/wiser/pictures" 0 \
  "default: $work/xdg/wiser/pictures" env XDG_CACHE_HOME="$work/xdg" "$wiser" eval --help
check "facts needs --out" 2 "--out: give the JSON file to write" "$wiser" facts
check "facts writes the file" 0 "wrote $work/facts.json" "$wiser" facts --out "$work/facts.json" \
  --cards-dir "$work/cards"
if ! cmp -s "$work/facts.json" "$work/render/scene_facts.json"; then
  echo "FAIL wiser facts and wiser render write different scene facts"
  failures=$((failures + 1))
fi
echo "$(( checks - failures )) passed, $failures failed"
[ "$failures" -eq 0 ]
