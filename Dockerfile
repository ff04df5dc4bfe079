# One image for every process of the framework (referee-box emulator, simulator, teamserver,
# robot agent, match runner); docker-compose.yml picks the `rcll` subcommand per service.
FROM python:3.11-slim

ENV PYTHONUNBUFFERED=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /opt/rcll
COPY pyproject.toml README.md ./
COPY protos ./protos
COPY wireformat ./wireformat
COPY field_model ./field_model
COPY refbox_emulator ./refbox_emulator
COPY physics_sim ./physics_sim
COPY rcll_cli ./rcll_cli
COPY teamserver ./teamserver
COPY robot_agent ./robot_agent
COPY match_runner ./match_runner
RUN pip install --no-cache-dir .

# TCP 4444 (refbox control), UDP 4441-4447 (public and team channels), TCP 4450 (robot links),
# TCP 4460-4461 (the teamservers' robot servers)
EXPOSE 4444/tcp 4441-4447/udp 4450/tcp 4460-4461/tcp
ENTRYPOINT ["rcll"]
CMD ["--help"]
