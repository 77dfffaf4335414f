#!/usr/bin/env bash
# Runs a command with a throwaway PostgreSQL: a fresh cluster (initdb) in a temporary
# folder, on a free loopback port, as the unprivileged `postgres` user when run as root,
# stopped and removed when the command ends. The command sees MST_TEST_POSTGRES (the
# server URL; the tests create a database per server on it).
#   deploy/with-postgres.sh cargo test -p mst-tests --test replicas
set -euo pipefail
PGBIN=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)
if [[ -z "$PGBIN" || ! -x "$PGBIN/initdb" ]]; then
  echo "with-postgres: PostgreSQL is not installed (deploy/setup.sh installs Debian's postgresql)" >&2
  exit 1
fi
DIR=$(mktemp -d /tmp/mst-pg.XXXXXX)
as_pg() { if [[ $(id -u) == 0 ]]; then runuser -u postgres -- "$@"; else "$@"; fi; }
[[ $(id -u) == 0 ]] && chown postgres: "$DIR"
PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
stop() {
  as_pg "$PGBIN/pg_ctl" -D "$DIR/data" -m fast stop >/dev/null 2>&1 || true
  rm -rf "$DIR"
}
trap stop EXIT
as_pg "$PGBIN/initdb" -U mst --auth=trust -E UTF8 --locale=C -D "$DIR/data" >"$DIR/initdb.log"
# A throwaway cluster: for tests, durability off (fsync, full-page writes). For a bench,
# MST_PG_DURABLE=1 keeps fsync on: commits are then as durable as SQLite's WAL with
# synchronous=NORMAL (synchronous_commit=off: a crash may lose the last commits, never
# corrupt the store).
settings="-c synchronous_commit=off"
[[ "${MST_PG_DURABLE:-0}" == 1 ]] || settings="$settings -c fsync=off -c full_page_writes=off"
as_pg "$PGBIN/pg_ctl" -D "$DIR/data" -l "$DIR/log" -w -o "-p $PORT -k $DIR -c listen_addresses=127.0.0.1 \
  -c max_connections=300 $settings" start >/dev/null
export MST_TEST_POSTGRES="postgres://mst@127.0.0.1:$PORT"
echo "with-postgres: PostgreSQL $("$PGBIN/postgres" --version | awk '{print $3}') at $MST_TEST_POSTGRES" >&2
"$@"
