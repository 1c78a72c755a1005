#!/usr/bin/env bash
# The cluster path of docs/STUDIES.md, for real: a one-node Slurm cluster on
# localhost (munged, slurmctld, slurmd with a generated slurm.conf, all under a
# scratch directory), the sharded sweep submitted as a job array exactly as the
# docs show (the same script, with a small study), the merge as a dependent
# job, and the merged results checked against an unsharded run of the same
# study (every column but the wall-clock timings). Everything started here is
# stopped at the end, by process id.
#
#   scripts/test-slurm.sh [--install]   (as root; --install first apt-installs slurm-wlm and munge)
#
# Needs build/calmride (scripts/build.sh). Exit 0 when the results agree.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD

if [ "${1:-}" = "--install" ]; then
  apt-get install -y -q slurm-wlm munge >/dev/null
fi
for program in munged mungekey slurmctld slurmd sbatch squeue sacct scontrol; do
  command -v "$program" >/dev/null || { echo "test-slurm: $program not found (run with --install)" >&2; exit 2; }
done
[ -x build/calmride ] || { echo "test-slurm: build/calmride not built (scripts/build.sh)" >&2; exit 2; }

work=$(mktemp -d /tmp/calmride-slurm.XXXXXX)
pids=()
stop_all() {
  if [ -n "${SLURM_CONF:-}" ] && [ -f "$SLURM_CONF" ]; then scancel --user=root >/dev/null 2>&1 || true; fi
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
}
trap stop_all EXIT

# munge: its own key, socket and files.
mkdir -p "$work/munge"
chmod 700 "$work/munge"
mungekey --create --keyfile="$work/munge/munge.key" --force
chmod 600 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/munge.socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed"
for _ in $(seq 50); do [ -s "$work/munge/munged.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/munge/munged.pid")")

# Slurm: one node (this host, 2 CPUs), one partition, no accounting, no cgroups.
node=$(hostname -s)
cpus=$(nproc)
memory=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
port=$((17000 + RANDOM % 2000))
mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<EOF
ClusterName=calmride-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF" -i
for _ in $(seq 100); do [ -s "$work/slurmctld.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmctld.pid")")
slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do [ -s "$work/slurmd.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmd.pid")")
for _ in $(seq 100); do
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1)
  [ "$state" = "idle" ] && break
  sleep 0.2
done
[ "$state" = "idle" ] || { echo "test-slurm: the node did not come up (state '$state'); see $work/*.log" >&2; exit 1; }

# The study and the array script of docs/STUDIES.md (array size and config path adapted).
cd "$work"
ln -s "$repo/build" build
cat > study.json <<'EOF'
{"name": "slurm-test", "scenarios": ["s-bend", "roundabout"], "objectives": ["ms", "ma"], "weights": [1, 4]}
EOF
shards=4
cat > sweep-array.sh <<EOF
#!/bin/bash
#SBATCH --job-name=calmride-sweep
#SBATCH --array=0-$((shards - 1))
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
build/calmride -q sweep --config study.json --jobs "\$SLURM_CPUS_PER_TASK" \\
    --shard "\$SLURM_ARRAY_TASK_ID/$shards" --out "sweeps/shard-\$SLURM_ARRAY_TASK_ID"
EOF
JOBID=$(sbatch --parsable sweep-array.sh)
MERGE=$(sbatch --parsable --dependency=afterany:$JOBID --wrap 'build/calmride merge sweeps/shard-* --out sweeps/all')
echo "test-slurm: submitted array $JOBID ($shards shards) and merge $MERGE"
for _ in $(seq 600); do
  [ -z "$(squeue -h -o '%i' 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -o '%i')" ] || { echo "test-slurm: jobs still queued after 5 min" >&2; squeue >&2; exit 1; }
for shard in $(seq 0 $((shards - 1))); do
  [ -f "sweeps/shard-$shard/results.csv" ] || { echo "test-slurm: shard $shard wrote no results (slurm-${JOBID}_$shard.out):" >&2; cat "slurm-${JOBID}_$shard.out" >&2 || true; exit 1; }
done
[ -f sweeps/all/results.csv ] || { echo "test-slurm: the merge wrote no results:" >&2; cat "slurm-$MERGE.out" >&2 || true; exit 1; }

# The same study unsharded, outside Slurm; the results must agree.
build/calmride -q sweep --config study.json --out sweeps/single >/dev/null
python3 - sweeps/all/results.csv sweeps/single/results.csv <<'EOF'
import csv, sys
timing = {"solve_time_s", "step_ms_median", "step_ms_p99", "realtime_margin"}
def rows(path):
    with open(path) as f:
        return {r["id"]: {k: v for k, v in r.items() if k not in timing} for r in csv.DictReader(f)}
merged, single = rows(sys.argv[1]), rows(sys.argv[2])
if merged != single:
    print("test-slurm: merged results differ from the unsharded run", file=sys.stderr)
    for key in sorted(set(merged) | set(single)):
        if merged.get(key) != single.get(key):
            print(" ", key, merged.get(key), single.get(key), file=sys.stderr)
    sys.exit(1)
print(f"test-slurm: {len(merged)} runs, merged from the job array = unsharded (timing columns aside)")
EOF
cd "$repo"
rm -rf "$work"
