# Sourced by scripts/slurm/test and scripts/slurm/bench: a one-node Slurm cluster (munged,
# slurmctld, slurmd) on this machine, configured in a temporary folder, on free ports, so it
# touches nothing of a system Slurm or another test's cluster. Needs root (slurmd runs the jobs).
#
#   slurm_local_start DIR   # starts the daemons; exports SLURM_CONF; fails naming what did not start
#   slurm_local_stop        # stops every daemon slurm_local_start started (call it from a trap)
#   slurm_wait_job ID SECS  # waits until job ID (every task of an array) has left the queue

slurm_local_pids=()

slurm_local_fail() {
  echo "slurm-local: $*" >&2
  local log
  for log in "$slurm_local_dir"/log/*; do
    [ -s "$log" ] && { echo "--- $log (last lines)" >&2; tail -n 15 "$log" >&2; }
  done
  return 1
}

slurm_free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

slurm_local_start() {
  slurm_local_dir=$1
  local d=$slurm_local_dir cmd
  for cmd in munged slurmctld slurmd sbatch squeue scontrol sinfo python3; do
    command -v "$cmd" >/dev/null 2>&1 ||
      { echo "slurm-local: $cmd not found: install Debian's slurm-wlm and munge (scripts/setup does)" >&2; return 1; }
  done
  [ "$(id -u)" -eq 0 ] || { echo "slurm-local: must run as root (slurmd starts the jobs' processes)" >&2; return 1; }
  mkdir -p "$d/state" "$d/spool" "$d/log"
  dd if=/dev/urandom of="$d/munge.key" bs=1024 count=1 status=none
  chmod 400 "$d/munge.key"
  # -f: munged refuses a key and socket outside its own folders (and root) without it.
  munged -F -f --socket="$d/munge.socket" --key-file="$d/munge.key" --pid-file="$d/munged.pid" \
    --seed-file="$d/munged.seed" --log-file="$d/log/munged.log" >"$d/log/munged.out" 2>&1 &
  slurm_local_pids+=($!)
  local i
  for i in $(seq 50); do [ -S "$d/munge.socket" ] && break; sleep 0.1; done
  [ -S "$d/munge.socket" ] || { slurm_local_fail "munged did not start (no socket $d/munge.socket)"; return 1; }

  local host ctld_port slurmd_port
  host=$(hostname -s)
  ctld_port=$(slurm_free_port) slurmd_port=$(slurm_free_port)
  while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(slurm_free_port); done
  cat >"$d/slurm.conf" <<CONF
# A one-node test cluster written by scripts/slurm/local-cluster.sh.
ClusterName=binpick-test
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$d/munge.socket
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
# No cgroups in a container: plain process tracking, no task binding, no accounting.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/builtin
# One task per CPU, so a 2-task array runs both tasks at once on a 2-core machine.
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
# A merge job whose array failed is cancelled instead of waiting for ever.
DependencyParameters=kill_invalid_depend
SlurmdParameters=config_overrides
MinJobAge=600
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF=$d/slurm.conf
  slurmctld -D -c -f "$SLURM_CONF" >"$d/log/slurmctld.out" 2>&1 &
  slurm_local_pids+=($!)
  slurmd -D -f "$SLURM_CONF" >"$d/log/slurmd.out" 2>&1 &
  slurm_local_pids+=($!)
  local state=""
  for i in $(seq 150); do
    state=$(sinfo -h -o %T 2>/dev/null || true)
    [ "$state" = "idle" ] && return 0
    local pid
    for pid in "${slurm_local_pids[@]}"; do
      kill -0 "$pid" 2>/dev/null || { slurm_local_fail "a daemon exited while starting (pid $pid)"; return 1; }
    done
    sleep 0.2
  done
  slurm_local_fail "the node did not become idle within 30 s (state '${state:-no answer}')"
}

slurm_local_stop() {
  local pid
  for pid in "${slurm_local_pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${slurm_local_pids[@]}"; do
    local i
    for i in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  slurm_local_pids=()
}

slurm_wait_job() {
  local id=$1 limit=$2 start=$SECONDS
  while [ -n "$(squeue -h -j "$id" -o %i 2>/dev/null)" ]; do
    [ $((SECONDS - start)) -lt "$limit" ] || { echo "slurm-local: job $id still queued after $limit s" >&2; return 1; }
    sleep 0.2
  done
}

# The state of a finished job (COMPLETED, FAILED, CANCELLED, ...); for an array, of every task.
slurm_job_states() {
  scontrol -o show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u | tr '\n' ' '
}
