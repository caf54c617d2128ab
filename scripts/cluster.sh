#!/usr/bin/env bash
# A fuzzygeo cluster on the loopback interface, without containers: PostgreSQL (initdb into a
# folder of its own, run as the unprivileged `postgres` user when started as root, since
# PostgreSQL refuses root), N fuzzygeo-server replicas sharing it as their mesh store, and nginx
# routing each mesh's calls to one replica (docker/nginx.conf.template). The same topology as
# docker/compose.cluster.yaml. Everything lives in DIR (logs, pids, data); nothing is installed.
#
#   scripts/cluster.sh up DIR [--replicas N] [--balance hash|round-robin] [-- SERVER_ARGS...]
#   scripts/cluster.sh down DIR            stop everything; fails if a replica's exit status
#                                          after SIGTERM was not 0
#   scripts/cluster.sh postgres-up DIR     PostgreSQL only (prints the store URI)
#   scripts/cluster.sh postgres-stop DIR | postgres-start DIR
#   scripts/cluster.sh replica-start DIR I | replica-stop DIR I | replica-kill DIR I
#   scripts/cluster.sh replica-args DIR -- SERVER_ARGS...   arguments of later replica-starts
#   scripts/cluster.sh router DIR NAME hash|round-robin    another router over the replicas
#   scripts/cluster.sh env DIR             print DIR/cluster.env
#
# DIR/cluster.env (KEY=VALUE lines) gives STORE (the postgresql:// URI), REPLICAS (how many),
# REPLICA_<I> (HOST:PORT of replica I, 1-based), ROUTER (HOST:PORT of the router "main") and
# ROUTER_<NAME> for each router. Replica I's files are DIR/replica-I.{pid,out,log,status}; its
# exit status is written to .status when it ends (a wrapper waits for it). Environment:
# FUZZYGEO_SERVER_BIN (default build/server/fuzzygeo-server of this checkout).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
server_bin=${FUZZYGEO_SERVER_BIN:-$root/build/server/fuzzygeo-server}

die() { echo "cluster.sh: $*" >&2; exit 1; }

pg_bin() {
  local d
  d=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)
  [ -n "$d" ] || die "PostgreSQL is not installed (scripts/install-deps.sh installs it)"
  echo "$d"
}

as_postgres() {
  if [ "$(id -u)" = 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}

# A TCP port on 127.0.0.1 nothing listens on (a connection to it is refused).
free_port() {
  local p
  for _ in $(seq 1 200); do
    p=$((20000 + RANDOM % 40000))
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then echo "$p"; return; fi
  done
  die "no free port found"
}

set_env() {  # KEY VALUE: replaces or appends KEY in DIR/cluster.env
  local f=$dir/cluster.env
  touch "$f"
  grep -v "^$1=" "$f" >"$f.tmp" || true
  echo "$1=$2" >>"$f.tmp"
  mv "$f.tmp" "$f"
}

get_env() {
  [ -f "$dir/cluster.env" ] || die "$dir/cluster.env missing: run 'cluster.sh up $dir' first"
  sed -n "s/^$1=//p" "$dir/cluster.env" | tail -1
}

postgres_opts() {
  echo "-p $(get_env PG_PORT) -c listen_addresses=127.0.0.1 -c unix_socket_directories=''"
}

postgres_start() {
  local bin
  bin=$(pg_bin)
  as_postgres "$bin/pg_ctl" -D "$dir/postgres/data" -l "$dir/postgres/log" -w -t 60 \
    -o "$(postgres_opts)" start >/dev/null </dev/null ||
    { tail -20 "$dir/postgres/log" >&2; die "PostgreSQL did not start"; }
}

postgres_stop() {
  local bin
  bin=$(pg_bin)
  [ -f "$dir/postgres/data/postmaster.pid" ] || return 0
  as_postgres "$bin/pg_ctl" -D "$dir/postgres/data" -w -t 60 -m fast stop >/dev/null </dev/null
}

postgres_up() {
  local bin port
  bin=$(pg_bin)
  mkdir -p "$dir/postgres"
  chmod 755 "$dir"
  if [ "$(id -u)" = 0 ]; then
    id postgres >/dev/null 2>&1 || die "no 'postgres' user (the postgresql package creates it)"
    chown postgres: "$dir/postgres"
    runuser -u postgres -- test -w "$dir/postgres" ||
      die "the postgres user cannot write $dir/postgres (is a parent folder closed to others?)"
  fi
  if [ ! -f "$dir/postgres/data/PG_VERSION" ]; then
    as_postgres "$bin/initdb" -D "$dir/postgres/data" -A trust -U fuzzygeo --no-sync \
      >"$dir/postgres/initdb.log" 2>&1 </dev/null ||
      { cat "$dir/postgres/initdb.log" >&2; die "initdb failed"; }
  fi
  port=$(free_port)
  set_env PG_PORT "$port"
  postgres_start
  as_postgres "$bin/createdb" -h 127.0.0.1 -p "$port" -U fuzzygeo fuzzygeo </dev/null 2>/dev/null ||
    true  # exists already (a second up on the same folder)
  set_env STORE "postgresql://fuzzygeo@127.0.0.1:$port/fuzzygeo"
}

replica_start() {
  local i=$1 port base addr
  base=$dir/replica-$i
  [ -x "$server_bin" ] || die "no server binary at $server_bin (build first, or set FUZZYGEO_SERVER_BIN)"
  if [ -f "$base.pid" ] && [ ! -f "$base.status" ] && kill -0 "$(cat "$base.pid")" 2>/dev/null; then
    die "replica $i is running already (pid $(cat "$base.pid"))"
  fi
  addr=$(get_env "REPLICA_$i")
  port=${addr##*:}
  port=${port:-0}
  local args=()
  if [ -f "$dir/replica.args" ]; then mapfile -t args <"$dir/replica.args"; fi
  rm -f "$base.status" "$base.pid"
  : >"$base.out"
  # The wrapper waits for the server and records its exit status; setsid keeps the replicas
  # out of the caller's process group and terminal.
  setsid bash -c '"${@:2}" >"$1.out" 2>>"$1.log" </dev/null & echo $! >"$1.pid"; wait $!; echo $? >"$1.status"' \
    _ "$base" "$server_bin" --listen "127.0.0.1:$port" --store "$(get_env STORE)" "${args[@]}" \
    </dev/null >/dev/null 2>&1 &
  for _ in $(seq 1 600); do
    if grep -q "^listening on " "$base.out" 2>/dev/null; then
      addr=$(sed -n 's/^listening on //p' "$base.out" | head -1)
      set_env "REPLICA_$i" "$addr"
      return 0
    fi
    if [ -f "$base.status" ]; then
      tail -20 "$base.log" >&2
      die "replica $i exited with status $(cat "$base.status") before listening"
    fi
    sleep 0.05
  done
  die "replica $i did not start listening within 30 s (log: $base.log)"
}

# Waits for replica I's wrapper to record an exit status; prints it.
replica_wait() {
  local base=$dir/replica-$1
  for _ in $(seq 1 1200); do
    if [ -f "$base.status" ]; then cat "$base.status"; return 0; fi
    sleep 0.05
  done
  echo timeout
}

replica_stop() {  # SIGTERM; 0 only if the replica exited with status 0
  local base=$dir/replica-$1 status
  [ -f "$base.pid" ] || return 0
  if [ -f "$base.status" ]; then return 0; fi  # not running (killed before, say)
  kill -TERM "$(cat "$base.pid")" 2>/dev/null || true
  status=$(replica_wait "$1")
  if [ "$status" != 0 ]; then
    echo "cluster.sh: replica $1 exited with status $status after SIGTERM; its log ends:" >&2
    tail -20 "$base.log" >&2
    return 1
  fi
}

replica_kill() {
  local base=$dir/replica-$1
  [ -f "$base.pid" ] || die "replica $1 was never started"
  kill -KILL "$(cat "$base.pid")" 2>/dev/null || true
  replica_wait "$1" >/dev/null
}

router_start() {  # NAME BALANCE
  local name=$1 balance=$2 prefix=$dir/router-$1 port servers=() n
  n=$(get_env REPLICAS)
  for i in $(seq 1 "$n"); do servers+=("$(get_env "REPLICA_$i")"); done
  mkdir -p "$prefix"
  port=$(free_port)
  "$root/docker/render-router-conf.sh" --listen "127.0.0.1:$port" --prefix "$prefix" \
    --balance "$balance" "${servers[@]}" >"$prefix/nginx.conf"
  # nginx keeps its stderr open after it daemonizes: send it to a file, not to the caller.
  nginx -c "$prefix/nginx.conf" -p "$prefix" </dev/null >>"$prefix/stderr" 2>&1 ||
    { cat "$prefix/stderr" "$prefix/error.log" >&2 2>/dev/null; die "nginx did not start"; }
  local key=ROUTER_$(echo "$name" | tr 'a-z-' 'A-Z_')
  set_env "$key" "127.0.0.1:$port"
  if [ "$name" = main ]; then set_env ROUTER "127.0.0.1:$port"; fi
}

router_stop_all() {
  local pidfile
  for pidfile in "$dir"/router-*/nginx.pid; do
    [ -f "$pidfile" ] || continue
    kill -QUIT "$(cat "$pidfile")" 2>/dev/null || true
    for _ in $(seq 1 100); do [ -f "$pidfile" ] || break; sleep 0.05; done
  done
}

cmd=${1:-}
dir=${2:-}
[ -n "$cmd" ] && [ -n "$dir" ] || { sed -n '2,23p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
shift 2
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
case "$cmd" in
  up)
    replicas=3 balance=hash
    while (($#)); do
      case "$1" in
        --replicas) replicas=$2; shift 2 ;;
        --balance) balance=$2; shift 2 ;;
        --) shift; break ;;
        *) die "up: unknown option $1" ;;
      esac
    done
    printf '%s\n' "$@" >"$dir/replica.args"
    [ $# -gt 0 ] || : >"$dir/replica.args"
    postgres_up
    set_env REPLICAS "$replicas"
    for i in $(seq 1 "$replicas"); do replica_start "$i"; done
    router_start main "$balance"
    cat "$dir/cluster.env"
    ;;
  down)
    rc=0
    router_stop_all
    n=$(get_env REPLICAS || true)
    for i in $(seq 1 "${n:-0}"); do replica_stop "$i" || rc=1; done
    postgres_stop || rc=1
    exit $rc
    ;;
  postgres-up) postgres_up; get_env STORE ;;
  postgres-stop) postgres_stop ;;
  postgres-start) postgres_start ;;
  replica-start) replica_start "$1" ;;
  replica-stop) replica_stop "$1" ;;
  replica-kill) replica_kill "$1" ;;
  router) router_start "$1" "$2" ;;
  replica-args)
    [ "${1:-}" != -- ] || shift
    printf '%s\n' "$@" >"$dir/replica.args"
    [ $# -gt 0 ] || : >"$dir/replica.args"
    ;;
  env) cat "$dir/cluster.env" ;;
  *) die "unknown command '$cmd' (up, down, postgres-up, postgres-stop, postgres-start, replica-start, replica-stop, replica-kill, router, env)" ;;
esac
