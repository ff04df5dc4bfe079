# A whole match as services, the same match as `rcll match` with its defaults (docs/match.md,
# "In containers"): our referee-box emulator, the simulator, a teamserver per team (cyan
# Carologistics, magenta GRIPS) and three robot agents per team, each its own container of one
# image built from the project's Dockerfile, and a referee service that plays the referee's
# part as `rcll match` does (team names, start, phase changes, game over) and writes
# summary.json. Every process writes into the match folder, a volume at /match
# (./runs/compose-match on the host, or $RCLL_MATCH_DIR):
#
#   docker compose up --build --abort-on-container-exit --exit-code-from referee
#
# Clock and phases (unset: `rcll match`'s defaults, the full match at 1x real time):
#   RCLL_LOCKSTEP=1           lockstep: the world waits for every robot (any non-empty value)
#   RCLL_SPEED=4              game seconds per wall second (> 0; leave unset with lockstep)
#   RCLL_PHASES=exploration   the phases to play [exploration,production]
#   RCLL_EXPLORATION_TIME=60  end exploration after this many game seconds [the rules' 240]
#   RCLL_PRODUCTION_TIME=300  end production after this many game seconds [900 and overtime]
# e.g. a short match: RCLL_LOCKSTEP=1 RCLL_PHASES=exploration RCLL_EXPLORATION_TIME=60 docker ...
#
# The environment alone (emulator and simulator, to attach your own robots as with `rcll sim`):
#
#   docker compose --profile env up --build env-simulator
#   docker compose run --rm refbox-shell referee teams --cyan Carologistics
#
# Needs Docker Engine 20.10 or later and Compose v2 (Compose v1 cannot read the top-level
# `name:`). One service of each group builds the image (refbox for the match, env-refbox for the
# environment, refbox-shell for the tool); the others run the image it tagged.
#
# Networking: host networking. Every container shares the host's loopback, so the referee box's
# UDP broadcasts to the loopback broadcast address 127.255.255.255 reach every program of a team
# (its teamserver and its three agents listen on the same ports; a unicast datagram would reach
# only one of them), exactly as `rcll match` runs on one host (LOOPBACK_BROADCAST in
# match_runner/processes/ports.py),
# and TCP endpoints stay 127.0.0.1:<port>. A bridge network would do as well with its broadcast
# address, but needs a fixed subnet here and service names in every TCP endpoint, so that the
# command lines would differ from `rcll match`'s; tests/test_docker_compose.py checks that they
# do not. Host networking needs a Linux Docker engine (or Docker Desktop with host networking).
# The image is built with host networking too (pip reaches the package index as the host does).
#
# Start order (depends_on): refbox (TCP 4444 listening) -> simulator (robot links on 4450) and
# teamservers (robot servers 4460/4461) -> agents -> referee. The healthchecks look for the
# listening socket in /proc/net/tcp and tcp6 (port in hex: 4444 = 115C, 4450 = 1162, 4460 = 116C,
# 4461 = 116D); they open no connection, so no service logs them. The referee waits until each
# teamserver's log in /match says all its robots attached, checks that the referee box has not
# played yet, then plays. Keys and names: Carologistics=randomkey, GRIPS=grips-key.
name: rcll-match

x-rcll: &rcll
  image: rcll-fleet:latest
  network_mode: host
  init: true  # a small init forwards the stop signal and reaps
  stop_signal: SIGINT  # every process writes its report, store, picture on SIGINT

x-build: &build  # the one service of a group that builds and tags the image
  build:
    context: .
    dockerfile: Dockerfile
    network: host

x-match-service: &match-service
  <<: *rcll
  volumes:
    - ${RCLL_MATCH_DIR:-./runs/compose-match}:/match

x-listening: &listening  # healthy once the port listens; no start_interval (Engine >= 25 only)
  interval: 2s
  timeout: 2s
  start_period: 120s
  retries: 10

services:
  refbox:
    <<: [*match-service, *build]
    command: [refbox, --tcp-port, "4444", --public, "4444/4445", --cyan, "4441/4446", --magenta,
              "4442/4447", --host, "127.255.255.255", --report, /match/refbox-report.json,
              --log-file, /match/refbox.log.jsonl, --wait-for-simulator, --machines, simulator,
              --seed, "0", --team-key, Carologistics=randomkey, --team-key, GRIPS=grips-key,
              --team, Carologistics, --team, GRIPS, --behave, emulator]
    healthcheck:
      <<: *listening
      test: ["CMD", "grep", "-qsE", ":115C [0-9A-F]+:0000 0A", "/proc/net/tcp", "/proc/net/tcp6"]

  simulator:
    <<: *match-service
    command: >-
      simulator --refbox 127.0.0.1:4444 --robot-port 4450 --seed 0 --speed ${RCLL_SPEED:-1.0}
      --picture /match/field.png --log-file /match/simulator.log.jsonl
      --processing-time-scale 1.0 --time-sync-hz 60 --time-sync-wall-hz 0
      --fresh-refbox --refbox-echoes --refire-gap 0 --expected-robots 6
      ${RCLL_LOCKSTEP:+--lockstep --steps-per-tick 1}
    healthcheck:
      <<: *listening
      test: ["CMD", "grep", "-qsE", ":1162 [0-9A-F]+:0000 0A", "/proc/net/tcp", "/proc/net/tcp6"]
    depends_on:
      refbox: {condition: service_healthy}

  teamserver-cyan:
    <<: *match-service
    # --production whatever RCLL_PHASES says: the referee ends the game after the phases it
    # plays, and a teamserver plays production only in the PRODUCTION phase
    command: >-
      teamserver --team-name Carologistics --color cyan --key randomkey
      --store-url sqlite+aiosqlite:////match/teamserver-cyan.sqlite --new-match
      --scheduler exploration --k 0.5 --o-min 25.0 --production --seed 0
      --refbox-host 127.255.255.255 --public 4445/4444 --team 4446/4441 --robot-port 4460
      --game-speed ${RCLL_SPEED:-1.0} --log-level info
      --log-file /match/teamserver-cyan.log.jsonl
    healthcheck:
      <<: *listening
      test: ["CMD", "grep", "-qsE", ":116C [0-9A-F]+:0000 0A", "/proc/net/tcp", "/proc/net/tcp6"]
    depends_on:
      refbox: {condition: service_healthy}

  teamserver-magenta:
    <<: *match-service
    # --production whatever RCLL_PHASES says: the referee ends the game after the phases it
    # plays, and a teamserver plays production only in the PRODUCTION phase
    command: >-
      teamserver --team-name GRIPS --color magenta --key grips-key
      --store-url sqlite+aiosqlite:////match/teamserver-magenta.sqlite --new-match
      --scheduler exploration --k 0.5 --o-min 25.0 --production --seed 0
      --refbox-host 127.255.255.255 --public 4445/4444 --team 4447/4442 --robot-port 4461
      --game-speed ${RCLL_SPEED:-1.0} --log-level info
      --log-file /match/teamserver-magenta.log.jsonl
    healthcheck:
      <<: *listening
      test: ["CMD", "grep", "-qsE", ":116D [0-9A-F]+:0000 0A", "/proc/net/tcp", "/proc/net/tcp6"]
    depends_on:
      refbox: {condition: service_healthy}

  agent-cyan-1:
    <<: *match-service
    command: [agent, --team-name, Carologistics, --color, cyan, --number, "1", --key, randomkey,
              --sim, "127.0.0.1:4450", --teamserver, "127.0.0.1:4460", --refbox-host,
              "127.255.255.255", --public, "4445/4444", --team, "4446/4441", --log-level, info,
              --log-file, /match/agent-cyan-1.log.jsonl]
    depends_on:
      simulator: {condition: service_healthy}
      teamserver-cyan: {condition: service_healthy}

  agent-cyan-2:
    <<: *match-service
    command: [agent, --team-name, Carologistics, --color, cyan, --number, "2", --key, randomkey,
              --sim, "127.0.0.1:4450", --teamserver, "127.0.0.1:4460", --refbox-host,
              "127.255.255.255", --public, "4445/4444", --team, "4446/4441", --log-level, info,
              --log-file, /match/agent-cyan-2.log.jsonl]
    depends_on:
      simulator: {condition: service_healthy}
      teamserver-cyan: {condition: service_healthy}

  agent-cyan-3:
    <<: *match-service
    command: [agent, --team-name, Carologistics, --color, cyan, --number, "3", --key, randomkey,
              --sim, "127.0.0.1:4450", --teamserver, "127.0.0.1:4460", --refbox-host,
              "127.255.255.255", --public, "4445/4444", --team, "4446/4441", --log-level, info,
              --log-file, /match/agent-cyan-3.log.jsonl]
    depends_on:
      simulator: {condition: service_healthy}
      teamserver-cyan: {condition: service_healthy}

  agent-magenta-1:
    <<: *match-service
    command: [agent, --team-name, GRIPS, --color, magenta, --number, "1", --key, grips-key,
              --sim, "127.0.0.1:4450", --teamserver, "127.0.0.1:4461", --refbox-host,
              "127.255.255.255", --public, "4445/4444", --team, "4447/4442", --log-level, info,
              --log-file, /match/agent-magenta-1.log.jsonl]
    depends_on:
      simulator: {condition: service_healthy}
      teamserver-magenta: {condition: service_healthy}

  agent-magenta-2:
    <<: *match-service
    command: [agent, --team-name, GRIPS, --color, magenta, --number, "2", --key, grips-key,
              --sim, "127.0.0.1:4450", --teamserver, "127.0.0.1:4461", --refbox-host,
              "127.255.255.255", --public, "4445/4444", --team, "4447/4442", --log-level, info,
              --log-file, /match/agent-magenta-2.log.jsonl]
    depends_on:
      simulator: {condition: service_healthy}
      teamserver-magenta: {condition: service_healthy}

  agent-magenta-3:
    <<: *match-service
    command: [agent, --team-name, GRIPS, --color, magenta, --number, "3", --key, grips-key,
              --sim, "127.0.0.1:4450", --teamserver, "127.0.0.1:4461", --refbox-host,
              "127.255.255.255", --public, "4445/4444", --team, "4447/4442", --log-level, info,
              --log-file, /match/agent-magenta-3.log.jsonl]
    depends_on:
      simulator: {condition: service_healthy}
      teamserver-magenta: {condition: service_healthy}

  referee:
    <<: *match-service
    command: >-
      match --refbox 127.0.0.1:4444 --referee-only
      --refbox-report /match/refbox-report.json --run-dir /match
      --name cyan=Carologistics --name magenta=GRIPS
      --key cyan=randomkey --key magenta=grips-key --robots 3 --seed 0 --startup-timeout 300
      --speed ${RCLL_SPEED:-1.0} ${RCLL_LOCKSTEP:+--lockstep}
      --phases ${RCLL_PHASES:-exploration,production}
      ${RCLL_EXPLORATION_TIME:+--exploration-time} ${RCLL_EXPLORATION_TIME:-}
      ${RCLL_PRODUCTION_TIME:+--production-time} ${RCLL_PRODUCTION_TIME:-}
    depends_on:
      refbox: {condition: service_healthy}
      simulator: {condition: service_healthy}
      teamserver-cyan: {condition: service_healthy}
      teamserver-magenta: {condition: service_healthy}
      agent-cyan-1: {condition: service_started}
      agent-cyan-2: {condition: service_started}
      agent-cyan-3: {condition: service_started}
      agent-magenta-1: {condition: service_started}
      agent-magenta-2: {condition: service_started}
      agent-magenta-3: {condition: service_started}

  # -- the environment alone (profile env): emulator and simulator, run folder ./runs ---------
  env-refbox:
    <<: [*rcll, *build]
    profiles: ["env"]
    volumes:
      - ./runs:/runs
    command: [refbox, --wait-for-simulator, --machines, simulator, --team, Carologistics,
              --team-key, Carologistics=randomkey, --report, /runs/refbox-report.json,
              --log-file, /runs/refbox.log.jsonl]
    healthcheck:
      <<: *listening
      test: ["CMD", "grep", "-qsE", ":115C [0-9A-F]+:0000 0A", "/proc/net/tcp", "/proc/net/tcp6"]

  env-simulator:
    <<: *rcll
    profiles: ["env"]
    volumes:
      - ./runs:/runs
    command: [simulator, --refbox, "127.0.0.1:4444", --robot-port, "4450", --speed, "1",
              --fresh-refbox,  # env-refbox is this file's own emulator ...
              --refbox-echoes,  # ... with its simulator-link extensions on
              --picture, /runs/field.png, --log-file, /runs/simulator.log.jsonl]
    depends_on:
      env-refbox: {condition: service_healthy}

  refbox-shell:
    <<: [*rcll, *build]
    profiles: ["tools"]
    command: [referee, status]
