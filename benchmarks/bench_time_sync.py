"""SimTimeSync messages per wall second that the simulator's defaults send, at 1x, 10x and
flat out, to a referee box that does not acknowledge (as a real 2016 refbox) and to the
emulator (which echoes every sync and so paces the simulator).

    python benchmarks/bench_time_sync.py [--seconds 5]

The simulator runs in this process with the defaults of ``python -m physics_sim`` (25 per
simulated second, at most 25 per wall second without acknowledgements), no robots. The
non-acknowledging peer is a TCP port that counts what arrives and sends one GameState; the
emulator runs as a child process (``--wait-for-simulator``, as ``rcll sim`` starts it).
"""

from __future__ import annotations

import argparse
import asyncio
import math
import socket
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from physics_sim import ClockMode, HubConfig, SimulationHub, World
from physics_sim.refbox_gate import GateState
from physics_sim.service import SimService, SimServiceSettings
from wireformat.msgs.llsf_msgs import GameState_pb2, SimTimeSync_pb2
from wireformat.transport import Received, StreamConnection, StreamServer


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


async def _measure(port: int, speed: float, seconds: float) -> tuple[float, float]:
    """(syncs per wall second, real-time factor) once the referee box link is open."""
    hub = SimulationHub(World(), HubConfig(mode=ClockMode.PACED, speed=speed))
    service = SimService(
        hub,
        SimServiceSettings(robot_host="127.0.0.1", robot_port=0, refbox_port=port),
    )
    await service.start()
    try:
        while hub.gate.state is not GateState.OPEN:
            await asyncio.sleep(0.01)
        loop = asyncio.get_running_loop()
        t0, n0, s0 = loop.time(), hub.syncs_sent, hub.world.time
        await asyncio.sleep(seconds)
        t1, n1, s1 = loop.time(), hub.syncs_sent, hub.world.time
    finally:
        await service.close()
    return (n1 - n0) / (t1 - t0), (s1 - s0) / (t1 - t0)


async def _against_silent_peer(speed: float, seconds: float) -> tuple[float, float, int]:
    received = 0

    def on_message(conn: StreamConnection, r: Received) -> None:
        nonlocal received
        received += isinstance(r.message, SimTimeSync_pb2.SimTimeSync)

    def on_connect(conn: StreamConnection) -> None:
        state = GameState_pb2.GameState(
            state=GameState_pb2.GameState.WAIT_START, phase=GameState_pb2.GameState.PRE_GAME
        )
        state.game_time.sec = state.game_time.nsec = 0
        conn.send(state)

    peer = StreamServer(0, "127.0.0.1", on_message=on_message, on_connect=on_connect)
    await peer.start()
    try:
        rate, rtf = await _measure(peer.port, speed, seconds)
    finally:
        await peer.close()
    return rate, rtf, received


async def _against_emulator(speed: float, seconds: float) -> tuple[float, float]:
    tcp, udp = _free_port(), [_free_port() for _ in range(6)]
    args = [
        sys.executable, "-m", "refbox_emulator", "--wait-for-simulator",
        "--tcp-port", str(tcp), "--host", "127.0.0.1",
        "--public", f"{udp[0]}/{udp[1]}", "--cyan", f"{udp[2]}/{udp[3]}",
        "--magenta", f"{udp[4]}/{udp[5]}", "--log-level", "warning",
    ]  # fmt: skip
    child = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", tcp), 0.2).close()
                break
            except OSError:
                await asyncio.sleep(0.1)
        return await _measure(tcp, speed, seconds)
    finally:
        child.terminate()
        child.wait(10)


async def main(seconds: float) -> None:
    for speed, name in ((1.0, "1x"), (10.0, "10x"), (math.inf, "flat out")):
        rate, rtf, received = await _against_silent_peer(speed, seconds)
        print(
            f"real refbox (no echo)  {name:>8}: {rate:6.1f} syncs/wall s "
            f"(world at {rtf:7.1f}x, {received} received)",
            flush=True,
        )
    for speed, name in ((1.0, "1x"), (10.0, "10x"), (math.inf, "flat out")):
        rate, rtf = await _against_emulator(speed, seconds)
        print(f"emulator (echo)        {name:>8}: {rate:6.1f} syncs/wall s (world at {rtf:7.1f}x)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    asyncio.run(main(parser.parse_args().seconds))
