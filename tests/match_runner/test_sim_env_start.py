"""The simulation environment's start on loopback: a port held by another program, or a child
that dies at start, stops the run at once with one line, and nothing reaches a foreign port."""

from __future__ import annotations

import asyncio
import socket
import time
from pathlib import Path

import pytest
from google.protobuf.message import Message

from match_runner.match.sim_env import SimEnvironment, SimEnvSettings
from match_runner.processes.child import EnvironmentError_
from match_runner.processes.ports import Ports
from tests.conftest import UNIT
from wireformat.transport import Received, StreamConnection, StreamServer

pytestmark = [pytest.mark.timeout(60), pytest.mark.asyncio(loop_factories=["asyncio"])]


def _free_base() -> int:
    """A port base whose run ports (base+1 .. base+10) are free right now."""
    for _ in range(50):
        with socket.socket() as sock:
            sock.bind(("127.0.0.1", 0))
            base = int(sock.getsockname()[1]) - 20
        if base < 2000:
            continue
        try:
            for port in range(base + 1, base + 11):
                with socket.socket() as t, socket.socket(type=socket.SOCK_DGRAM) as u:
                    t.bind(("127.0.0.1", port))
                    u.bind(("127.0.0.1", port))
        except OSError:
            continue
        return base
    raise AssertionError("no free port range")


def _settings(tmp_path: Path, base: int) -> SimEnvSettings:
    return SimEnvSettings(
        run_dir=tmp_path / "run",
        ports=Ports.offset(base),
        cyan="Carologistics",
        startup_timeout=STARTUP_TIMEOUT,
    )


STARTUP_TIMEOUT = 120 * UNIT


async def _start_fails(env: SimEnvironment) -> str:
    started = time.monotonic()
    with pytest.raises(EnvironmentError_) as caught:
        async with env:
            pass
    # at once: a run that waited for its startup timeout would take all of it
    assert time.monotonic() - started < STARTUP_TIMEOUT
    assert not env.refbox.running and not env.simulator.running
    message = str(caught.value)
    assert "\n" not in message
    return message


async def test_a_foreign_referee_box_on_the_port_stops_the_run_untouched(tmp_path: Path) -> None:
    base = _free_base()
    ports = Ports.offset(base)
    connections: list[StreamConnection] = []
    received: list[Message] = []

    def on_message(conn: StreamConnection, r: Received) -> None:
        received.append(r.message)

    foreign = StreamServer(
        ports.refbox_tcp, "127.0.0.1", on_message=on_message, on_connect=connections.append
    )
    await foreign.start()
    try:
        env = SimEnvironment(_settings(tmp_path, base))
        message = await _start_fails(env)
        await asyncio.sleep(0.2)  # anything on its way would have arrived
    finally:
        await foreign.close()
    assert f"port {ports.refbox_tcp} (referee box TCP) is already in use" in message
    assert "--port-base" in message
    assert env.refbox.process is None and env.simulator.process is None  # nothing started
    assert connections == [] and received == []


async def test_a_child_that_cannot_listen_stops_the_run_with_one_line(tmp_path: Path) -> None:
    base = _free_base()
    ports = Ports.offset(base)
    # the emulator's public receive port, held without SO_REUSEADDR: the TCP check passes, the
    # child dies with "Address already in use"
    with socket.socket(type=socket.SOCK_DGRAM) as holder:
        holder.bind(("0.0.0.0", ports.public[1]))
        env = SimEnvironment(_settings(tmp_path, base))
        message = await _start_fails(env)
    assert message.startswith("refbox could not listen") and "--port-base" in message
    assert str(ports.refbox_tcp) in message
    assert env.simulator.process is None  # the simulator never started


async def test_a_child_that_exits_at_start_says_why_in_one_line(tmp_path: Path) -> None:
    fixture = tmp_path / "broken.yaml"
    fixture.write_text("machines: [this is not a game\n")
    settings = SimEnvSettings(
        run_dir=tmp_path / "run", ports=Ports.offset(_free_base()), fixture=fixture
    )
    env = SimEnvironment(settings)
    message = await _start_fails(env)
    assert message.startswith("refbox exited at start with code")
    assert str(settings.run_dir / "refbox.out") in message
    assert env.simulator.process is None
