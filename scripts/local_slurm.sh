#!/usr/bin/env bash
# A single-node SLURM cluster on this machine, for running the pipeline through
# workflow/profiles/slurm as a cluster user would (docs/cluster.md). Root; Debian packages.
#   scripts/local_slurm.sh start [--node CONFIG]
#                                    install what is missing, write the configs, start munge,
#                                    MariaDB, slurmdbd, slurmctld and slurmd, wait for the node
#   scripts/local_slurm.sh stop      stop them
#   scripts/local_slurm.sh status    sinfo and the accounting's answer
# One node in one partition, `local`: this machine's cores and memory (slurmd -C), or, with
# --node, the node class a pipeline config declares (`node: {cores: C, gpus: G, mem_mb: M}`,
# config/paper.yaml's: 16 cores, a GPU, 128 GB). slurmd is then told to trust the
# configuration over the hardware, and each GPU is a GRES on /dev/null: SLURM schedules
# it (a job that asks for one gets CUDA_VISIBLE_DEVICES) where there is no device, so a job
# shape is accepted or refused here as on a node of that class. Accounting in slurmdbd on
# MariaDB, so that sacct (which Snakemake's SLURM executor reads) answers.
set -euo pipefail
CLUSTER=focus-local
ACCOUNT=focus
PARTITION=local
CONF=/etc/slurm
LOGS=/var/log/slurm
PACKAGES=(slurm-wlm slurmdbd munge mariadb-server)

log() { echo "[slurm] $*"; }
fail() { echo "[slurm] $*" >&2; exit 1; }

install_packages() {
  local missing=() p
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} = 0 ] && return
  log "installing ${missing[*]}"
  apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
}

running() { pgrep -x "$1" >/dev/null; }

# Waits up to $2 seconds for command $1 to succeed.
wait_for() {
  local i
  for ((i = 0; i < $2 * 2; i++)); do
    if eval "$1" >/dev/null 2>&1; then return 0; fi
    sleep 0.5
  done
  return 1
}

# node_class CONFIG: "cores gpus mem_mb" of the one-line `node: {...}` of a pipeline config.
node_class() {
  local line key value cores="" gpus="" mem=""
  [ -f "$1" ] || fail "no pipeline config $1"
  line=$(sed -n 's/^node: *{\(.*\)}.*$/\1/p' "$1")
  [ -n "$line" ] || fail "$1 declares no node as one line 'node: {cores: C, gpus: G, mem_mb: M}'"
  while IFS=: read -r key value; do
    key=${key// /}
    value=${value// /}
    case "$key" in cores) cores=$value ;; gpus) gpus=$value ;; mem_mb) mem=$value ;; esac
  done < <(tr ',' '\n' <<<"$line")
  [[ "$cores" =~ ^[0-9]+$ && "$gpus" =~ ^[0-9]+$ && "$mem" =~ ^[0-9]+$ ]] ||
    fail "$1: node needs integer cores, gpus and mem_mb, got '{$line}'"
  echo "$cores $gpus $mem"
}

write_configs() {
  local node name password overrides="" gres_types="" gres_accounting="" shape cores gpus mem
  node=$(slurmd -C | head -n 1)  # NodeName=<host> CPUs=... RealMemory=...
  name=${node%% *}
  name=${name#NodeName=}
  mkdir -p "$CONF" "$LOGS" /var/spool/slurmctld /var/spool/slurmd
  rm -f "$CONF/gres.conf"
  if [ -n "$NODE_CONFIG" ]; then
    shape=$(node_class "$NODE_CONFIG")
    read -r cores gpus mem <<<"$shape"
    overrides="SlurmdParameters=config_overrides"
    node="NodeName=$name CPUs=$cores Boards=1 SocketsPerBoard=1 CoresPerSocket=$cores ThreadsPerCore=1 RealMemory=$mem"
    if [ "$gpus" -gt 0 ]; then
      gres_types="GresTypes=gpu"
      gres_accounting="AccountingStorageTRES=gres/gpu"  # sacct's AllocTRES then shows the GPU
      node+=" Gres=gpu:$gpus"
      # A device file per GPU: with Count alone, slurmd reports none and the node is INVAL.
      for ((i = 0; i < gpus; i++)); do echo "NodeName=$name Name=gpu File=/dev/null"; done >"$CONF/gres.conf"
    fi
  fi
  chown slurm:slurm "$LOGS" /var/spool/slurmctld
  cat >"$CONF/slurm.conf" <<CONFIG
# Written by scripts/local_slurm.sh for this machine.
ClusterName=$CLUSTER
SlurmctldHost=$(hostname -s)
SlurmUser=slurm
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
ReturnToService=2
JobRequeue=1
# A job asking for more than the partition has is refused at sbatch, with the reason, rather
# than left pending for ever.
EnforcePartLimits=ALL
MpiDefault=none
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=$LOGS/slurmctld.log
SlurmdLogFile=$LOGS/slurmd.log
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
$gres_accounting
JobAcctGatherType=jobacct_gather/linux
JobCompType=jobcomp/none
$overrides
$gres_types
$node State=UNKNOWN
PartitionName=$PARTITION Nodes=$name Default=YES MaxTime=INFINITE State=UP
CONFIG
  # The database password of an earlier start, so that a slurmdbd still running keeps working.
  password=$(sed -n 's/^StoragePass=//p' "$CONF/slurmdbd.conf" 2>/dev/null || true)
  [ -n "$password" ] || password=$(head -c 24 /dev/urandom | base64 | tr -dc 'A-Za-z0-9')
  mysql -u root <<SQL
CREATE DATABASE IF NOT EXISTS slurm_acct_db;
CREATE USER IF NOT EXISTS 'slurm'@'localhost';
ALTER USER 'slurm'@'localhost' IDENTIFIED BY '$password';
GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost';
SQL
  cat >"$CONF/slurmdbd.conf" <<CONFIG
# Written by scripts/local_slurm.sh for this machine.
AuthType=auth/munge
DbdHost=localhost
SlurmUser=slurm
LogFile=$LOGS/slurmdbd.log
PidFile=/run/slurmdbd.pid
StorageType=accounting_storage/mysql
StorageHost=localhost
StorageUser=slurm
StoragePass=$password
StorageLoc=slurm_acct_db
CONFIG
  chown slurm:slurm "$CONF/slurmdbd.conf"
  chmod 600 "$CONF/slurmdbd.conf"
}

start() {
  [ "$(id -u)" = 0 ] || fail "start needs root (it installs packages and starts daemons)"
  install_packages
  if ! running munged; then
    mkdir -p /run/munge && chown munge:munge /run/munge
    runuser -u munge -- /usr/sbin/munged
  fi
  if ! running mariadbd; then
    mkdir -p /run/mysqld && chown mysql:mysql /run/mysqld
    setsid -f runuser -u mysql -- /usr/sbin/mariadbd >/var/log/mysql-focus.log 2>&1
    wait_for "mysqladmin -u root ping" 60 || fail "MariaDB did not start: /var/log/mysql-focus.log"
  fi
  write_configs
  running slurmdbd || /usr/sbin/slurmdbd
  wait_for "sacctmgr -n show cluster" 60 || fail "slurmdbd does not answer: $LOGS/slurmdbd.log"
  sacctmgr -nP show cluster format=cluster | grep -qx "$CLUSTER" || sacctmgr -i add cluster "$CLUSTER" >/dev/null
  sacctmgr -nP show account format=account | grep -qx "$ACCOUNT" ||
    sacctmgr -i add account "$ACCOUNT" Cluster="$CLUSTER" >/dev/null
  sacctmgr -nP show assoc where user="$(id -un)" account="$ACCOUNT" format=account | grep -qx "$ACCOUNT" ||
    sacctmgr -i add user "$(id -un)" Account="$ACCOUNT" >/dev/null
  # The controller and the node daemon read the configs just written: restarted if running
  # (their state, and any job's, is kept in the spool folders).
  stop_daemons slurmd slurmctld
  /usr/sbin/slurmctld
  /usr/sbin/slurmd
  wait_for "sinfo -h -o %T | grep -qx idle" 60 || fail "the node is not idle: $(sinfo -h -N -o '%N %T %E'); $LOGS/"
  log "cluster $CLUSTER up: partition $PARTITION, $(sinfo -h -o '%c CPUs, %m MB')"
}

# stop_daemons NAME...: SIGTERM, then SIGKILL after 30 s.
stop_daemons() {
  local daemon pattern
  pattern=$(IFS='|'; echo "$*")
  for daemon in "$@"; do
    pkill -x "$daemon" 2>/dev/null || true
  done
  wait_for "! pgrep -x '$pattern'" 30 || pkill -9 -x "$pattern" || true
}

stop() {
  stop_daemons slurmd slurmctld slurmdbd
  if running mariadbd; then mysqladmin -u root shutdown || true; fi
  stop_daemons munged
  log "stopped"
}

status() {
  local daemon
  for daemon in munged mariadbd slurmdbd slurmctld slurmd; do
    if running "$daemon"; then log "$daemon running"; else log "$daemon not running"; fi
  done
  sinfo 2>&1 || true
  sacct -n -X -S now-1hour -o jobid,jobname%30,state 2>&1 | tail -n 5 || true
}

NODE_CONFIG=""
case "${1:-}" in
  start)
    if [ "${2:-}" = --node ]; then
      [ -n "${3:-}" ] || fail "usage: $0 start [--node PIPELINE_CONFIG]"
      NODE_CONFIG=$3
    elif [ -n "${2:-}" ]; then
      fail "usage: $0 start [--node PIPELINE_CONFIG]"
    fi
    start
    ;;
  stop) stop ;;
  status) status ;;
  *) echo "usage: $0 start [--node PIPELINE_CONFIG]|stop|status" >&2; exit 2 ;;
esac
