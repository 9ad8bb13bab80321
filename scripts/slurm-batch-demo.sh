#!/usr/bin/env bash
# Proves the Slurm recipe of docs/batch.md on a real one-node Slurm started on this machine:
# installs Debian slurm-wlm + munge if missing, writes a munge key and a slurm.conf for NodeName=localhost
# (CPUs=2, one partition) in a temporary folder, starts munged, slurmctld and slurmd, submits a job array
# of 2 tasks over a 4-file manifest with --shard ${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}, waits,
# and compares every output with a local batch of the same manifest (cmp). Stops what it started and
# removes the folder. Needs root (or sudo) for apt-get and the daemons. Not part of CI.
#   scripts/slurm-batch-demo.sh            exit 0 when the outputs are identical
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
exe=${PROMANIM:-$root/build/src/promanim}
[[ -x $exe ]] || { echo "slurm-demo: build promanim first ($exe)"; exit 1; }
sudo=""
[[ $(id -u) -eq 0 ]] || sudo="sudo"

missing=()
for p in slurm-wlm munge sox; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "slurm-demo: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

demo=$(mktemp -d /tmp/promanim-slurm-XXXXXX)
chmod 755 "$demo"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do $sudo kill "$pid" 2>/dev/null || true; done
  sleep 1
  for pid in "${pids[@]}"; do $sudo kill -9 "$pid" 2>/dev/null || true; done
  [[ -n ${KEEP:-} ]] || $sudo rm -rf "$demo"
}
trap cleanup EXIT

# --- munge: a fresh key for this demo, its own socket, run as the munge user -----------------------
mkdir -p "$demo/munge" "$demo/munge-run"
$sudo dd if=/dev/urandom of="$demo/munge/munge.key" bs=1024 count=1 status=none
$sudo chown -R munge:munge "$demo/munge" "$demo/munge-run"
$sudo chmod 700 "$demo/munge"
$sudo chmod 755 "$demo/munge-run"  # clients need to reach the socket
$sudo chmod 400 "$demo/munge/munge.key"
socket="$demo/munge-run/munge.socket"
$sudo runuser -u munge -- /usr/sbin/munged --key-file="$demo/munge/munge.key" --socket="$socket" \
  --pid-file="$demo/munge/munged.pid" --log-file="$demo/munge/munged.log" --seed-file="$demo/munge/seed"
for _ in $(seq 50); do [[ -s $demo/munge/munged.pid ]] && break; sleep 0.1; done
pids+=("$(cat "$demo/munge/munged.pid")")
echo "slurm-demo: munged running (pid ${pids[0]})"

# --- slurm.conf: one node, localhost, 2 CPUs ----------------------------------------------------------
mkdir -p "$demo/ctld" "$demo/d" "$demo/log"
cat > "$demo/slurm.conf" <<CONF
ClusterName=promanim-demo
SlurmctldHost=localhost
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$demo/ctld
SlurmdSpoolDir=$demo/d
SlurmctldPidFile=$demo/slurmctld.pid
SlurmdPidFile=$demo/slurmd.pid
SlurmctldLogFile=$demo/log/slurmctld.log
SlurmdLogFile=$demo/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
NodeName=localhost CPUs=2 State=UNKNOWN
PartitionName=demo Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$demo/slurm.conf
$sudo env SLURM_CONF="$SLURM_CONF" slurmctld -D -f "$SLURM_CONF" > "$demo/log/slurmctld.out" 2>&1 &
pids+=($!)
$sudo env SLURM_CONF="$SLURM_CONF" slurmd -D -f "$SLURM_CONF" -N localhost > "$demo/log/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 60); do
  state=$(sinfo -h -N -o '%t' 2>/dev/null | head -1 || true)
  [[ $state == idle* ]] && break
  sleep 1
done
if [[ $state != idle* ]]; then
  echo "slurm-demo: the node did not become idle (state '${state:-none}'); logs:"
  tail -n 20 "$demo"/log/* 2>/dev/null || true
  exit 1
fi
echo "slurm-demo: slurmctld and slurmd up; sinfo:"
sinfo

# --- a 4-file manifest -----------------------------------------------------------------------------------
mkdir -p "$demo/season/audio"
for i in 1 2 3 4; do
  sox examples/speech.wav "$demo/season/audio/ep0$i.wav" trim "$((i * 3))" 8 gain "-$i"
done
{
  echo "audio,output,seed"
  for i in 1 2 3 4; do echo "audio/ep0$i.wav,slurm/ep0$i.glb,$i"; done
} > "$demo/season/jobs.csv"
sed 's#,slurm/#,local/#' "$demo/season/jobs.csv" > "$demo/season/jobs-local.csv"
chmod -R a+rwX "$demo/season"

cat > "$demo/season/array.sh" <<JOB
#!/bin/bash
#SBATCH --job-name=promanim
#SBATCH --array=1-2
#SBATCH --cpus-per-task=1
#SBATCH --output=$demo/season/slurm-%A_%a.out
exec "$exe" batch "$demo/season/jobs.csv" --rig "$root/rigs/pim.glb" --profile "$root/profiles/pim.json" \\
  --jobs 1 --shard \${SLURM_ARRAY_TASK_ID}/\${SLURM_ARRAY_TASK_COUNT}
JOB
echo "slurm-demo: sbatch --wait (array 1-2, --shard \${SLURM_ARRAY_TASK_ID}/\${SLURM_ARRAY_TASK_COUNT})"
sbatch --wait "$demo/season/array.sh"
cat "$demo"/season/slurm-*.out

"$exe" batch "$demo/season/jobs-local.csv" --rig "$root/rigs/pim.glb" --profile "$root/profiles/pim.json" --quiet
same=0
for i in 1 2 3 4; do
  if cmp "$demo/season/slurm/ep0$i.glb" "$demo/season/local/ep0$i.glb"; then same=$((same + 1)); fi
done
echo "slurm-demo: $same of 4 outputs of the Slurm array are identical to the local batch"
[[ $same -eq 4 ]]
