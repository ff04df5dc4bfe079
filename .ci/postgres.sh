#!/usr/bin/env bash
# Throwaway PostgreSQL server for the teamserver's store tests (CI runs as root).
#
#   eval "$(.ci/postgres.sh)"      # installs and starts it, then exports RCLL_TEST_POSTGRES_URL
#
# Debian's server refuses to run as root; pg_createcluster/pg_ctlcluster switch to the postgres
# user themselves. The cluster is ours alone (own name and port), so nothing else is touched.
# Everything but the final export line goes to stderr.
set -euo pipefail
PORT="${RCLL_PG_PORT:-55432}"
NAME="${RCLL_PG_CLUSTER:-rcll_ci}"
DB="${RCLL_PG_DB:-rcll_test}"
PASSWORD="${RCLL_PG_PASSWORD:-rcll}"

{
  if ! command -v pg_createcluster >/dev/null 2>&1; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq postgresql >/dev/null
  fi
  VERSION="$(ls /usr/lib/postgresql | sort -V | tail -1)"
  if ! pg_lsclusters -h | awk '{print $2}' | grep -qx "$NAME"; then
    pg_createcluster "$VERSION" "$NAME" -p "$PORT" -- --auth-local=peer --auth-host=scram-sha-256
  fi
  if ! pg_lsclusters -h | awk -v n="$NAME" '$2 == n {print $4}' | grep -qx online; then
    pg_ctlcluster "$VERSION" "$NAME" start
  fi
  for _ in $(seq 1 50); do
    runuser -u postgres -- psql -p "$PORT" -qAtc "select 1" >/dev/null 2>&1 && break
    sleep 0.2
  done
  runuser -u postgres -- psql -p "$PORT" -qc "ALTER USER postgres PASSWORD '$PASSWORD'"
  if ! runuser -u postgres -- psql -p "$PORT" -qAtc "select 1 from pg_database where datname='$DB'" | grep -q 1; then
    runuser -u postgres -- createdb -p "$PORT" "$DB"
  fi
} >&2

echo "export RCLL_TEST_POSTGRES_URL=postgresql+asyncpg://postgres:${PASSWORD}@127.0.0.1:${PORT}/${DB}"
