# The RCLL simulation environment in containers: the referee-box emulator and the simulator,
# one image built from the project's Dockerfile.
#
#   docker compose up --build            # then attach robots and team software (README)
#   docker compose run --rm refbox-shell referee teams --cyan Carologistics
#
# Host networking: the containers share the host's loopback and interfaces, so the referee
# box's UDP broadcasts (local mode: 127.0.0.1, the refbox's port pairs) reach programs on the
# host and in other host-network containers, exactly as with `rcll sim`. Run folder: ./runs.
name: rcll-sim

x-image: &image
  build:
    context: .
    dockerfile: Dockerfile
  image: rcll-fleet:latest
  network_mode: host
  volumes:
    - ./runs:/runs

services:
  refbox:
    <<: *image
    command:
      - refbox
      - --wait-for-simulator
      - --machines
      - simulator
      - --team
      - Carologistics
      - --team-key
      - Carologistics=randomkey
      - --report
      - /runs/refbox-report.json
      - --log-file
      - /runs/refbox.log.jsonl
    stop_signal: SIGINT
    healthcheck:
      test: ["CMD", "python", "-c", "import socket; socket.create_connection(('127.0.0.1', 4444), 2)"]
      interval: 2s
      retries: 15

  simulator:
    <<: *image
    command:
      - simulator
      - --refbox
      - 127.0.0.1:4444
      - --robot-port
      - "4450"
      - --speed
      - "1"
      - --fresh-refbox  # the refbox service is this compose file's own emulator ...
      - --refbox-echoes  # ... with its simulator-link extensions on
      - --picture
      - /runs/field.png
      - --log-file
      - /runs/simulator.log.jsonl
    stop_signal: SIGINT
    depends_on:
      refbox:
        condition: service_healthy

  refbox-shell:
    <<: *image
    profiles: ["tools"]
    command: ["referee", "status"]
