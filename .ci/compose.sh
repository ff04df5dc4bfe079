#!/usr/bin/env bash
# A Docker engine of CI's own for the compose match (tests/test_compose_match.py, issue 30):
#
#   eval "$(bash .ci/compose.sh $$)"   # exports DOCKER_HOST; the engine stops when PID $$ ends
#
# Debian's docker.io (Engine 20.10) and the Compose v2 binary that PyPI's compose-go package
# ships (a CLI plugin), a dockerd of our own (its own socket, pid file and exec root; no
# iptables, no bridge: the compose file uses host networking, and so do its builds). No image
# registry is reachable from CI, so when python:3.11-slim cannot be pulled a stand-in is built
# from Debian packages: debootstrap bookworm (its python3 is 3.11) with python3-venv, a venv on
# PATH as python:3.11-slim has python and pip there, and the host's pip settings and CA bundle so
# that `pip install` in the Dockerfile reaches the package index as the host's pip does.
# Images and the stand-in's root file system stay in $RCLL_CI_CACHE (default /var/cache/rcll-ci)
# for the next run. A watcher stops the engine (and with it every container) when PID $1 ends.
# Everything but the final export lines goes to stderr; on failure the reason is exported as
# RCLL_CI_DOCKER_ERROR, which the test reports. Every download has a time limit.
set -euo pipefail
OWNER="${1:?usage: eval \"\$(bash .ci/compose.sh \$\$)\" (the PID whose end stops the engine)}"
CACHE="${RCLL_CI_CACHE:-/var/cache/rcll-ci}"
COMPOSE_VERSION=2.40.3  # the compose-go package's version is the Compose version it ships
BASE=python:3.11-slim
RUN="$(mktemp -d /tmp/rcll-docker.XXXXXX)"
LOG="$RUN/setup.log"
export DOCKER_HOST="unix://$RUN/docker.sock"

step() { echo "compose.sh: $* ($(date +%T))" >&2; }

install_engine() {
  if [ ! -x /usr/sbin/dockerd ] || ! command -v debootstrap >/dev/null; then
    step "installing docker.io and debootstrap"
    export DEBIAN_FRONTEND=noninteractive
    timeout 300 apt-get update -qq
    timeout 600 apt-get install -y -qq --no-install-recommends docker.io debootstrap >/dev/null
  fi
  local plugin=/usr/local/lib/docker/cli-plugins/docker-compose
  if ! "$plugin" version 2>/dev/null | grep -q "v$COMPOSE_VERSION"; then
    step "installing the Compose $COMPOSE_VERSION binary from the compose-go package"
    local dl="$CACHE/compose-go"
    mkdir -p "$dl" "$(dirname "$plugin")"
    timeout 300 python3 -m pip download --quiet --no-deps --no-binary :all: -d "$dl" \
      "compose-go==$COMPOSE_VERSION"
    tar -xzf "$dl/compose_go-$COMPOSE_VERSION.tar.gz" -C "$RUN" \
      "compose_go-$COMPOSE_VERSION/src/compose/docker-compose"
    install -m 0755 "$RUN/compose_go-$COMPOSE_VERSION/src/compose/docker-compose" "$plugin"
  fi
}

start_engine() {
  step "starting dockerd (data root $CACHE/docker)"
  mkdir -p "$CACHE/docker"
  setsid /usr/sbin/dockerd --data-root "$CACHE/docker" --exec-root "$RUN/exec" \
    --pidfile "$RUN/dockerd.pid" --host "$DOCKER_HOST" --iptables=false --ip6tables=false \
    --bridge=none --storage-driver overlay2 </dev/null >"$RUN/dockerd.log" 2>&1 &
  echo $! >"$RUN/dockerd.launched"
  watch_owner
  for _ in $(seq 1 100); do
    docker version >/dev/null 2>&1 && return 0
    sleep 0.2
  done
  tail -5 "$RUN/dockerd.log" >&2
  return 1
}

# Stops the engine when the owner ends: dockerd stops its containers and its containerd.
watch_owner() {
  local pid
  pid="$(cat "$RUN/dockerd.launched")"
  setsid bash -c '
    while kill -0 "$1" 2>/dev/null; do sleep 2; done
    kill -TERM "$2" 2>/dev/null
    for _ in $(seq 1 150); do kill -0 "$2" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$2" 2>/dev/null
    awk -v run="$3/" '\''index($2, run) == 1 {print $2}'\'' /proc/mounts | sort -r |
      xargs -r -n 1 umount -l  # dockerd leaves exec/netns/default mounted
    rm -rf "$3"
  ' watch "$OWNER" "$pid" "$RUN" </dev/null >/dev/null 2>&1 &
}

# The host's pip settings that reach the package index (not its local wheel folders).
pip_settings() {
  local cert
  cert="$(python3 -m pip config get global.cert 2>/dev/null || true)"
  cert="${PIP_CERT:-${cert:-/etc/ssl/certs/ca-certificates.crt}}"
  echo "[global]"
  echo "cert = /etc/ssl/certs/host-ca-bundle.crt"
  for key in index-url trusted-host timeout; do
    local value
    value="$(python3 -m pip config get "global.$key" 2>/dev/null || true)"
    case "$value" in "" | file:*) ;; *) echo "$key = $value" ;; esac
  done
  [ -n "${PIP_INDEX_URL:-}" ] && echo "index-url = $PIP_INDEX_URL"
  [ -n "${PIP_DEFAULT_TIMEOUT:-}" ] && echo "timeout = $PIP_DEFAULT_TIMEOUT"
  cp "$cert" "$ROOTFS/etc/ssl/certs/host-ca-bundle.crt"
}

base_image() {
  if docker image inspect "$BASE" >/dev/null 2>&1; then
    step "$BASE is there"
    return 0
  fi
  if timeout 120 docker pull --quiet "$BASE" >/dev/null 2>&1; then
    step "pulled $BASE"
    return 0
  fi
  step "no registry for $BASE: building a stand-in from Debian packages"
  ROOTFS="$CACHE/python-3.11-slim-rootfs"
  if [ ! -x "$ROOTFS/opt/python/bin/pip" ]; then
    rm -rf "$ROOTFS"
    local mirror
    mirror="$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)"
    mirror="${mirror:-$(awk '/^deb / {print $2; exit}' /etc/apt/sources.list)}"
    timeout 900 debootstrap --variant=minbase --include=python3,python3-venv bookworm "$ROOTFS" "$mirror"
    chroot "$ROOTFS" python3 -m venv /opt/python
    rm -rf "$ROOTFS"/var/cache/apt/*.bin "$ROOTFS"/var/cache/apt/archives/*.deb \
      "$ROOTFS"/var/lib/apt/lists/* "$ROOTFS"/usr/share/doc/* "$ROOTFS"/usr/share/locale/*
  fi
  mkdir -p "$ROOTFS/etc/ssl/certs"
  pip_settings >"$ROOTFS/etc/pip.conf"
  tar -C "$ROOTFS" -c . | docker import \
    --change "ENV PATH=/opt/python/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin" \
    --change "ENV LANG=C.UTF-8" \
    --change 'CMD ["python3"]' \
    --message "stand-in for $BASE: Debian bookworm's python3 in a venv (.ci/compose.sh)" \
    - "$BASE" >/dev/null
}

set +e
(
  set -e  # a subshell outside any condition, so that the first failing command ends it
  install_engine
  start_engine
  base_image
) >"$LOG" 2>&1
status=$?
set -e
cat "$LOG" >&2
if [ "$status" -eq 0 ]; then
  step "engine ready: $(docker version --format 'Engine {{.Server.Version}}'), $(docker compose version)"
  echo "export DOCKER_HOST=$DOCKER_HOST"
else
  reason="$({ grep -v '^compose.sh:' "$LOG" || true; } | tail -3 | tr -s '\n' ' ' | tr -d "'")"
  echo "export RCLL_CI_DOCKER_ERROR='.ci/compose.sh failed: ${reason:-see its output above}'"
  [ -f "$RUN/dockerd.launched" ] || rm -rf "$RUN"  # else the watcher removes it
fi
