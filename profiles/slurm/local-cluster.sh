#!/usr/bin/env bash
# A one-node SLURM cluster on this Debian machine, for the tests and for trying profiles/slurm here:
#
#   bash profiles/slurm/local-cluster.sh install   # once, as root: Debian's slurm-wlm, slurmdbd, mariadb-server, munge
#   bash profiles/slurm/local-cluster.sh start     # the daemons, job accounting in MariaDB, one node of this machine
#   export SLURM_CONF=/tmp/gsbfn-slurm/etc/slurm.conf   # (start prints it) so that sbatch, sacct, ... find the cluster
#   snakemake --profile profiles/slurm --configfile configs/small.yaml
#   bash profiles/slurm/local-cluster.sh stop
#
# Everything lives in $GSBFN_SLURM_DIR (default /tmp/gsbfn-slurm): configuration, state, logs, the
# database; /etc/slurm/slurm.conf links to its configuration while it runs (a job's own srun looks
# there), and `start` refuses to replace another cluster's. Every daemon listens on 127.0.0.1 only (MariaDB with --bind-address, SLURM's daemons through
# their NodeAddr/DbdAddr and CommunicationParameters). `start` is idempotent (a running daemon is kept;
# a controller started anew forgets the jobs of a cluster that was killed rather than stopped),
# and stops with the daemon's log and the daemons' processes when one does not come up within
# $GSBFN_SLURM_WAIT seconds (30).
set -euo pipefail

DIR=${GSBFN_SLURM_DIR:-/tmp/gsbfn-slurm}
WAIT=${GSBFN_SLURM_WAIT:-30}
ETC=$DIR/etc LOG=$DIR/log RUN=$DIR/run
CLUSTER=gsbfn ACCOUNT=gsbfn DB_PORT=3307 DB_PASS=gsbfn-local-only
PACKAGES=(slurm-wlm slurmdbd mariadb-server munge)

die() { echo "local-cluster: $*" >&2; exit 1; }

wait_for() {  # wait_for WHAT LOGFILE COMMAND...: until COMMAND succeeds, or die with the log's tail
    local what=$1 log=$2
    shift 2
    for _ in $(seq $((WAIT * 4))); do
        if "$@" >/dev/null 2>&1; then return 0; fi
        sleep 0.25
    done
    echo "local-cluster: $what did not come up within ${WAIT}s; the end of $log:" >&2
    tail -n 20 "$log" >&2 2>/dev/null || true
    echo "local-cluster: the daemons' processes:" >&2
    ps -o pid,ppid,stat,lstart,comm -C munged,mariadbd,slurmdbd,slurmctld,slurmd,slurmstepd >&2 || true
    exit 1
}

running() {  # the daemon of this pid file is alive: a process of its name (not another that took its
    # freed pid: pids wrap, at 32768 by default) that is not a zombie (killed, not yet reaped)
    local pid state
    [ -f "$RUN/$1.pid" ] && pid=$(cat "$RUN/$1.pid") && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$1" ] \
        && state=$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null) && [ -n "$state" ] && [ "$state" != Z ]
}

# The controller and the node: each started if it is not running, then asked whether it answers.
# A wait polls these, so that a daemon counted alive when `start` first looked but dying (killed a
# moment before, as a crashed machine's are) is started once it is gone instead of waited for; each
# is started once per `start` at most (its pid file appears only after it has daemonized).
STARTED=" "
start_once() {  # start_once NAME COMMAND...: COMMAND starts daemon NAME unless it runs or was started
    local name=$1
    shift
    running "$name" || [[ $STARTED == *" $name "* ]] || { STARTED+="$name "; "$@"; }
}

fresh_slurmd() {
    rm -rf "${DIR:?}/spool/d" && mkdir -p "$DIR/spool/d"  # (no job state of a killed node to recover)
    slurmd -f "$ETC/slurm.conf" -N localhost 2>>"$LOG/slurmd.log"
}

controller_up() {
    # A controller that is not running starts empty (-c): the jobs of a cluster that was killed
    # rather than stopped (its machine stopped, say) are dropped, not resumed beside the new ones
    # (accounting ends those it had as running).
    start_once slurmctld slurmctld -c -f "$ETC/slurm.conf" 2>>"$LOG/slurmctld.log"
    scontrol ping
}

node_up() {
    start_once slurmd fresh_slurmd
    sinfo -h -N -o %T | grep -qE "^(idle|mixed|allocated)"
}

install() {
    [ "$(id -u)" = 0 ] || die "install needs root (apt-get)"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${PACKAGES[@]}"
}

write_configs() {
    local cpus mem
    cpus=$(nproc)
    mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))  # MB, a GB left to the system
    cat > "$ETC/slurm.conf" <<EOF
ClusterName=$CLUSTER
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$DIR/spool/ctld
SlurmdSpoolDir=$DIR/spool/d
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=task=2
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=127.0.0.1
AccountingStorageEnforce=associations
AccountingStoreFlags=job_comment
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MinJobAge=300
KillWait=5
OverTimeLimit=0
ReturnToService=2
MpiDefault=none
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
    cat > "$ETC/slurmdbd.conf" <<EOF
AuthType=auth/munge
DbdHost=localhost
DbdAddr=127.0.0.1
DbdPort=6819
CommunicationParameters=NoInAddrAny
SlurmUser=root
PidFile=$RUN/slurmdbd.pid
LogFile=$LOG/slurmdbd.log
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort=$DB_PORT
StorageUser=slurm
StoragePass=$DB_PASS
StorageLoc=slurm_acct_db
EOF
    chmod 600 "$ETC/slurmdbd.conf"
}

start() {
    [ "$(id -u)" = 0 ] || die "start needs root (the daemons run as root and munge)"
    for bin in munged mariadbd slurmdbd slurmctld slurmd sacctmgr; do
        command -v "$bin" >/dev/null || [ -x "/usr/sbin/$bin" ] || \
            die "$bin is missing: install ${PACKAGES[*]} (bash $0 install)"
    done
    export PATH=$PATH:/usr/sbin
    mkdir -p "$ETC" "$LOG" "$RUN" "$DIR/spool/ctld" "$DIR/spool/d" "$DIR/munge"
    write_configs
    export SLURM_CONF=$ETC/slurm.conf
    # A job's own srun (the executor's job step) finds the configuration only where SLURM looks by
    # default: link it there, unless another configuration is there already.
    if [ -e /etc/slurm/slurm.conf ] && [ "$(readlink /etc/slurm/slurm.conf)" != "$ETC/slurm.conf" ]; then
        die "/etc/slurm/slurm.conf exists and is not this cluster's: stop the cluster it belongs to, or move it"
    fi
    mkdir -p /etc/slurm && ln -sfn "$ETC/slurm.conf" /etc/slurm/slurm.conf

    # munge: its key once, the daemon as user munge (its default socket, which SLURM's auth plugin uses)
    if ! pgrep -x munged >/dev/null; then
        [ -s /etc/munge/munge.key ] || { mungekey --create --keyfile=/etc/munge/munge.key 2>/dev/null \
            || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none; }
        chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
        mkdir -p /run/munge && chown munge:munge /run/munge
        runuser -u munge -- munged 2>>"$LOG/munged.log" || true  # (its own log: /var/log/munge/munged.log)
    fi
    wait_for munge /var/log/munge/munged.log sh -c 'munge -n | unmunge'

    # MariaDB on 127.0.0.1 only, its data in $DIR/mysql
    if ! running mariadbd; then
        if [ ! -d "$DIR/mysql/mysql" ]; then
            mariadb-install-db --user=root --datadir="$DIR/mysql" --auth-root-authentication-method=socket \
                >"$LOG/mariadb-install.log" 2>&1 || die "mariadb-install-db failed: see $LOG/mariadb-install.log"
        fi
        mariadbd --user=root --datadir="$DIR/mysql" --socket="$RUN/mysqld.sock" --pid-file="$RUN/mariadbd.pid" \
            --bind-address=127.0.0.1 --port=$DB_PORT --log-error="$LOG/mariadb.log" >/dev/null 2>&1 &
    fi
    wait_for MariaDB "$LOG/mariadb.log" mariadb --socket="$RUN/mysqld.sock" -e "SELECT 1"
    mariadb --socket="$RUN/mysqld.sock" -e "CREATE USER IF NOT EXISTS 'slurm'@'127.0.0.1' IDENTIFIED BY '$DB_PASS';
        CREATE DATABASE IF NOT EXISTS slurm_acct_db; GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1';"

    # accounting (sacct: the executor plugin follows its jobs there), then the controller and the node
    running slurmdbd || slurmdbd 2>>"$LOG/slurmdbd.log"  # (it reads slurmdbd.conf beside $SLURM_CONF)
    wait_for slurmdbd "$LOG/slurmdbd.log" sacctmgr -i -n list cluster
    sacctmgr -i -n list cluster format=cluster | grep -qw "$CLUSTER" || sacctmgr -i add cluster "$CLUSTER" >/dev/null
    sacctmgr -i -n list account format=account | grep -qw "$ACCOUNT" || \
        sacctmgr -i add account "$ACCOUNT" Cluster="$CLUSTER" Description="local tests" Organization=local >/dev/null
    sacctmgr -i -n show assoc format=account,user | grep -qE "^ *$ACCOUNT +root *$" || \
        sacctmgr -i add user root Account="$ACCOUNT" >/dev/null
    wait_for slurmctld "$LOG/slurmctld.log" controller_up
    wait_for "the node" "$LOG/slurmd.log" node_up
    echo "local-cluster: up (state in $DIR); export SLURM_CONF=$ETC/slurm.conf"
}

stop() {
    export PATH=$PATH:/usr/sbin
    for d in slurmd slurmctld slurmdbd mariadbd; do
        if running "$d"; then
            kill "$(cat "$RUN/$d.pid")" 2>/dev/null || true
            for _ in $(seq $((WAIT * 4))); do running "$d" || break; sleep 0.25; done
            running "$d" && kill -9 "$(cat "$RUN/$d.pid")" 2>/dev/null || true
        fi
        rm -f "$RUN/$d.pid"
    done
    pkill -x munged 2>/dev/null || true
    for _ in $(seq $((WAIT * 4))); do pgrep -x munged >/dev/null || break; sleep 0.25; done
    [ "$(readlink /etc/slurm/slurm.conf 2>/dev/null)" = "$ETC/slurm.conf" ] && rm -f /etc/slurm/slurm.conf
    echo "local-cluster: stopped"
}

status() {
    export PATH=$PATH:/usr/sbin SLURM_CONF=$ETC/slurm.conf
    for d in slurmd slurmctld slurmdbd mariadbd; do
        if running "$d"; then echo "$d: running (pid $(cat "$RUN/$d.pid"))"; else echo "$d: not running"; fi
    done
    pgrep -x munged >/dev/null && echo "munged: running" || echo "munged: not running"
}

case "${1:-}" in
    install) install ;;
    start) start ;;
    stop) stop ;;
    status) status ;;
    *) die "usage: bash $0 install|start|stop|status" ;;
esac
