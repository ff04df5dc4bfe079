"""The teamserver process with a robot on loopback: the reported store bugs, end to end.

A MachineObservation with observationId 2^63 used to end the store writer (and with it every
acknowledgement), and the first SIGINT then hung; now it is refused and answered, the process
goes on acknowledging, and SIGINT ends it within 2 s. A store that cannot be written (another
program holds the SQLite file) makes the process say so and exit with status 1.
"""

from __future__ import annotations

import asyncio
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from google.protobuf.message import Message

from tests.conftest import UNIT
from tests.support.netutil import eventually, free_tcp_port, free_udp_port
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.transport import Received, StreamClient

pytestmark = [pytest.mark.network, pytest.mark.timeout(90 * UNIT)]


def start(tmp_path: Path, give_up: float = 30.0) -> tuple[subprocess.Popen[bytes], int, Path]:
    port, db = free_tcp_port(), tmp_path / "store.sqlite"
    args = [
        sys.executable, "-m", "teamserver", "--color", "cyan", "--key", "",
        "--store-url", f"sqlite+aiosqlite:///{db}", "--robot-port", str(port),
        "--public", f"{free_udp_port()}/{free_udp_port()}",
        "--team", f"{free_udp_port()}/{free_udp_port()}",
    ]  # fmt: skip
    env = dict(
        os.environ, RCLL_TEAMSERVER_ROBOT_HOST="127.0.0.1",
        RCLL_TEAMSERVER_STORE_GIVE_UP=str(give_up),
    )  # fmt: skip
    out = (tmp_path / "teamserver.out").open("wb")
    process = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, env=env)
    return process, port, db


class Robot:
    def __init__(self, port: int) -> None:
        self.inbox: list[Message] = []
        self.client = StreamClient("127.0.0.1", port, on_message=self._on)

    def _on(self, received: Received) -> None:
        self.inbox.append(received.message)

    def acks(self) -> list[obs.TeamLinkAck]:
        return [m for m in self.inbox if isinstance(m, obs.TeamLinkAck)]

    def acked(self) -> set[int]:
        return {o for a in self.acks() for o in a.observationIds}

    def refused(self) -> dict[int, int]:
        return {r.observationId: r.reason for a in self.acks() for r in a.refused}

    async def connect(self, deadline: float) -> None:
        while True:  # the process may still be starting
            try:
                await self.client.start()
                await self.client.wait_connected(2 * UNIT)
                break
            except (OSError, TimeoutError):
                await self.client.close()
                if time.monotonic() > deadline:
                    raise
                await asyncio.sleep(0.2)
        b = BeaconSignal_pb2.BeaconSignal(
            seq=1, team_name="Carologistics", peer_name="R-1", number=1, team_color=0,  # type: ignore[arg-type]
        )  # fmt: skip
        b.time.sec, b.time.nsec = 0, 0
        self.client.send(b)

    def observe(self, oid: int) -> None:
        msg = obs.MachineObservation(observationId=oid, robotId=1, machineName="C-CS1")
        msg.teamColor, msg.machineZone, msg.machineZoneConfidence = 0, 3, 0.9  # type: ignore[assignment]
        self.client.send(msg)


def wait_exit(process: subprocess.Popen[bytes], timeout: float) -> tuple[int, float]:
    started = time.monotonic()
    code = process.wait(timeout)
    return code, time.monotonic() - started


def test_an_id_of_2_63_is_refused_acks_go_on_and_sigint_exits_within_2_s(
    tmp_path: Path,
) -> None:  # one event loop is enough: the process under test is what is checked
    process, port, db = start(tmp_path)
    try:
        asyncio.run(_refused_and_acked(port))
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    code, seconds = wait_exit(process, 10 * UNIT)
    assert code == 0 and seconds < 2.0 * UNIT
    with sqlite3.connect(db) as conn:
        ids = {i for (i,) in conn.execute("select robot_observation_id from robot_observations")}
    assert ids == {1, 3, 4}


async def _refused_and_acked(port: int) -> None:
    robot = Robot(port)
    try:
        await robot.connect(time.monotonic() + 60 * UNIT)
        robot.observe(1)
        robot.observe(2**63)
        robot.observe(3)
        await eventually(lambda: robot.acked() >= {1, 3} and 2**63 in robot.refused(), 10 * UNIT)
        assert robot.refused() == {2**63: obs.OUT_OF_RANGE} and 2**63 not in robot.acked()
        robot.observe(4)  # the store still takes and acknowledges
        await eventually(lambda: 4 in robot.acked(), 10 * UNIT)
    finally:
        await robot.client.close()


def test_a_store_that_cannot_be_written_stops_the_process_with_status_1(
    tmp_path: Path,
) -> None:
    process, port, db = start(tmp_path, give_up=0.5)
    try:
        acked = asyncio.run(_locked(process, port, db))
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 1
    out = (tmp_path / "teamserver.out").read_text(errors="replace")
    assert "the store is broken" in out and "locked" in out
    assert 2 not in acked


async def _locked(process: subprocess.Popen[bytes], port: int, db: Path) -> set[int]:
    robot = Robot(port)
    lock: sqlite3.Connection | None = None
    try:
        await robot.connect(time.monotonic() + 60 * UNIT)
        robot.observe(1)
        await eventually(lambda: 1 in robot.acked(), 10 * UNIT)
        lock = sqlite3.connect(db, isolation_level=None)
        lock.execute("BEGIN EXCLUSIVE")  # another program holds the file from now on
        robot.observe(2)
        await eventually(lambda: process.poll() is not None, 20 * UNIT)
        return robot.acked()
    finally:
        await robot.client.close()
        if lock is not None:
            lock.close()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_the_store_is_stuck_still_exits_within_2_s(
    tmp_path: Path, sig: signal.Signals
) -> None:
    """Rows wait for a store that does not take them (a locked file, retried for 30 s): a
    signal still ends the process within 2 s, and what was acknowledged was stored."""
    process, port, db = start(tmp_path, give_up=30.0)
    try:
        code, seconds = asyncio.run(_stuck(port, db, process, sig))
    finally:
        if process.poll() is None:
            process.kill()
    assert seconds < 2.0 * UNIT, seconds
    assert code in (0, 1), code  # a clean stop, or "the store is broken" (never a hang)
    with sqlite3.connect(db) as conn:
        ids = {i for (i,) in conn.execute("select robot_observation_id from robot_observations")}
    assert 1 in ids and 2 not in ids


async def _stuck(
    port: int, db: Path, process: subprocess.Popen[bytes], sig: int
) -> tuple[int, float]:
    """Lock the store with a row pending, signal: (exit status, seconds to the exit)."""
    robot = Robot(port)
    lock: sqlite3.Connection | None = None
    try:
        await robot.connect(time.monotonic() + 60 * UNIT)
        robot.observe(1)
        await eventually(lambda: 1 in robot.acked(), 10 * UNIT)
        lock = sqlite3.connect(db, isolation_level=None)
        lock.execute("BEGIN EXCLUSIVE")
        robot.observe(2)
        await asyncio.sleep(1.0)  # the writer is retrying the locked file now
        assert process.poll() is None and 2 not in robot.acked()
        process.send_signal(sig)  # the file stays locked until the process is gone
        return await asyncio.to_thread(wait_exit, process, 10 * UNIT)
    finally:
        await robot.client.close()
        if lock is not None:
            lock.close()
