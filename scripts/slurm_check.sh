#!/usr/bin/env bash
# A real Slurm run of sharded evaluation on this one machine: starts munged,
# slurmctld and slurmd with a minimal configuration in a temporary folder,
# submits docs/wiser-eval.sbatch as `sbatch --array=0-3` (the expert on a
# small selection, one shard per array task), joins the shards with
# `wiser merge`, runs the same selection unsharded, checks that both hold
# identical episode records (everything but timings and latencies), and
# stops the daemons.
# Needs slurm-wlm and munge (scripts/install-deps.sh) and root. Prints each
# part's wall time. Exit 0 when the records are identical.
#
# usage: scripts/slurm_check.sh [WISER_BINARY]   (default: build/wiser)
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
wiser=$(readlink -f "${1:-build/wiser}")
[ -x "$wiser" ] || { echo "slurm_check: no wiser binary at $wiser (build first)" >&2; exit 1; }
for tool in munged slurmctld slurmd sbatch squeue sinfo scontrol; do
  command -v "$tool" >/dev/null || {
    echo "slurm_check: '$tool' not found; install slurm-wlm and munge" >&2
    exit 1
  }
done

# Eight test tasks of one scene: two episodes per shard.
selection=(--policy expert --split test --filter '^test/animal/([0-7])$' --frames=false)
d=$(mktemp -d /tmp/wiser-slurm.XXXXXX)
chmod 755 "$d"
stop_daemons() {
  for pid_file in "$d/slurmd.pid" "$d/slurmctld.pid" "$d/munged.pid"; do
    if [ -s "$pid_file" ]; then
      kill "$(cat "$pid_file")" 2>/dev/null || true
    fi
  done
  sleep 1
  rm -rf "$d"
}
trap stop_daemons EXIT
t0=$SECONDS

# munge with its own key and socket.
dd if=/dev/urandom of="$d/munge.key" bs=1024 count=1 status=none
chmod 400 "$d/munge.key"
mkdir -p /run/munge
munged --key-file="$d/munge.key" --socket="$d/munge.socket" --pid-file="$d/munged.pid" \
  --log-file="$d/munged.log" --seed-file="$d/munge.seed" -f

node=$(hostname -s)
cpus=$(nproc)
# Two free TCP ports, so that checks of several checkouts can run at once.
read -r ctld_port slurmd_port < <(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
mkdir -p "$d/state" "$d/spool"
cat > "$d/slurm.conf" <<EOF
ClusterName=wiser-check
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$d/munge.socket
CredType=cred/munge
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$node CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$d/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
  if sinfo -h -o '%t' 2>/dev/null | grep -q idle; then break; fi
  sleep 0.5
done
sinfo -h -o '%t' | grep -q idle || {
  echo "slurm_check: the node did not come up; slurmctld log:" >&2
  tail -20 "$d/slurmctld.log" >&2 || true
  exit 1
}
t_up=$((SECONDS - t0))
echo "slurm_check: one-node cluster up ($node, $cpus CPUs) in ${t_up} s" >&2

# The array: the sbatch file users copy, run as it is.
t1=$SECONDS
job=$(sbatch --parsable --array=0-3 --cpus-per-task=1 --chdir="$d" \
  --output="$d/wiser-eval-%A_%a.out" \
  --export=ALL,WISER="$wiser",RUNS="$d/runs" \
  "$repo/docs/wiser-eval.sbatch" "${selection[@]}" --picture-cache "$d/pictures")
echo "slurm_check: submitted array job $job (4 tasks)" >&2
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
  sleep 1
done
if [ -n "$(squeue -h -j "$job" 2>/dev/null)" ]; then
  echo "slurm_check: array job $job still queued or running after 10 min" >&2
  squeue -j "$job" >&2
  exit 1
fi
t_array=$((SECONDS - t1))
for i in 0 1 2 3; do
  out="$d/wiser-eval-${job}_$i.out"
  if ! grep -q "eval: 2 episodes planned (shard $i/4)" "$out" 2>/dev/null; then
    echo "slurm_check: array task $i did not run its shard; its output:" >&2
    cat "$out" >&2 2>/dev/null || echo "(no output file)" >&2
    exit 1
  fi
done
echo "slurm_check: 4 array tasks finished in ${t_array} s" >&2

t2=$SECONDS
"$wiser" merge --run-dir "$d/merged" "$d/runs"/shard_{0,1,2,3} > "$d/merge.txt"
t_merge=$((SECONDS - t2))
t3=$SECONDS
"$wiser" eval "${selection[@]}" --picture-cache "$d/pictures" --jobs 2 \
  --run-dir "$d/single" > "$d/single.txt" 2> "$d/single.err"
t_single=$((SECONDS - t3))

/usr/bin/python3 - "$d/merged" "$d/single" <<'EOF'
import json, sys

def results(run_dir):
    out = {}
    with open(run_dir + "/episodes.jsonl") as f:
        for line in f:
            r = json.loads(line)
            r.pop("timing", None)  # wall times
            r["queries"] = [{"step": q["step"], "rows": q["rows"]} for q in r["queries"]]
            out[(r["task_id"], r["episode"])] = r
    return out

merged, single = results(sys.argv[1]), results(sys.argv[2])
if sorted(merged) != sorted(single):
    sys.exit("slurm_check: merged run has episodes %s, unsharded %s" % (sorted(merged), sorted(single)))
for key in sorted(single):
    if merged[key] != single[key]:
        diff = sorted(k for k in single[key] if merged[key].get(k) != single[key][k])
        sys.exit("slurm_check: %s#%d differs in %s" % (key[0], key[1], ", ".join(diff)))
headers = [json.load(open(d + "/run.json"))["config"] for d in sys.argv[1:]]
for h in headers:
    h.pop("shard", None)
if headers[0] != headers[1]:
    sys.exit("slurm_check: configs differ: %s vs %s" % headers)
print("slurm_check: %d records, merged shards == unsharded run (all but timings)"
      % len(single))
EOF
cat "$d/merge.txt"
echo "slurm_check: wall time (s): cluster up $t_up, sbatch array $t_array, merge $t_merge," \
  "unsharded run $t_single, total $((SECONDS - t0))" >&2
echo "slurm_check: PASS"
