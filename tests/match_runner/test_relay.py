"""The drills' fault relays on loopback: a seeded lossy UDP relay (to a broadcast address too)
and a TCP proxy that delays a link."""

from __future__ import annotations

import asyncio
import signal
import socket
import subprocess
import sys
import time

import pytest

from match_runner.drills.relay import LossPolicy, TcpDelayProxy, UdpRelay
from tests.conftest import UNIT

ASYNC = pytest.mark.asyncio(loop_factories=["asyncio"])


def test_the_policy_drops_its_share_and_the_seed_fixes_which() -> None:
    assert all(LossPolicy(0.0).forward() for _ in range(1000))
    assert not any(LossPolicy(1.0).forward() for _ in range(1000))
    a, b, c = LossPolicy(0.2, seed=7), LossPolicy(0.2, seed=7), LossPolicy(0.2, seed=8)
    runs = [[p.forward() for _ in range(10_000)] for p in (a, b, c)]
    assert runs[0] == runs[1] != runs[2]
    for run in runs:
        assert 0.18 < run.count(False) / len(run) < 0.22
    with pytest.raises(ValueError):
        LossPolicy(1.5)


def _receiver(port: int) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(("", port))
    sock.settimeout(0.2)
    return sock


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@ASYNC
@pytest.mark.network
@pytest.mark.parametrize("target_host", ["127.0.0.1", "127.255.255.255"])
async def test_the_udp_relay_forwards_exactly_what_its_policy_lets_through(
    target_host: str,
) -> None:
    port = _free_udp_port()
    receivers = [_receiver(port) for _ in range(2 if target_host.endswith("255") else 1)]
    relay = UdpRelay(("127.0.0.1", 0), (target_host, port), LossPolicy(0.2, seed=3))
    await relay.start()
    count = 300
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
            for i in range(count):
                sender.sendto(i.to_bytes(4, "big") * 8, ("127.0.0.1", relay.port))
                await asyncio.sleep(0)  # the relay reads as it goes, as on a real channel
        deadline = time.monotonic() + 10 * UNIT
        while relay.stats.received < count and time.monotonic() < deadline:
            await asyncio.sleep(0.01)
        heard = []
        for sock in receivers:
            got = []
            while True:
                try:
                    got.append(int.from_bytes(sock.recv(2048)[:4], "big"))
                except TimeoutError:
                    break
            heard.append(got)
    finally:
        relay.close()
        for sock in receivers:
            sock.close()
    policy = LossPolicy(0.2, seed=3)
    expected = [i for i in range(count) if policy.forward()]
    assert relay.stats.received == count
    assert relay.stats.forwarded == len(expected) and relay.stats.dropped == count - len(expected)
    assert all(got == expected for got in heard)  # every listener of a broadcast hears the same
    assert 0.15 < relay.stats.dropped / count < 0.25


async def _echo(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
    while chunk := await reader.read(65536):
        writer.write(chunk)
        await writer.drain()
    writer.close()


@ASYNC
@pytest.mark.network
async def test_the_tcp_proxy_delays_every_chunk_both_ways_in_order() -> None:
    upstream = await asyncio.start_server(_echo, "127.0.0.1", 0)
    target = ("127.0.0.1", int(upstream.sockets[0].getsockname()[1]))
    proxy = TcpDelayProxy(("127.0.0.1", 0), target, delay=0.2)
    await proxy.start()
    try:
        reader, writer = await asyncio.open_connection("127.0.0.1", proxy.port)
        started = time.monotonic()
        writer.write(b"ping")
        await writer.drain()
        assert await asyncio.wait_for(reader.readexactly(4), 30 * UNIT) == b"ping"
        round_trip = time.monotonic() - started
        payload = bytes(range(256)) * 400  # many chunks: order and content kept
        writer.write(payload)
        await writer.drain()
        assert await asyncio.wait_for(reader.readexactly(len(payload)), 30 * UNIT) == payload
        writer.close()  # closing one side closes the other: the echo's end reaches us
        assert await asyncio.wait_for(reader.read(), 30 * UNIT) == b""
    finally:
        await proxy.close()
        upstream.close()
    # a lower bound only: load can add to a delay, never take from it
    assert round_trip >= 2 * 0.2
    assert proxy.connections == 1


@pytest.mark.network
@ASYNC
@pytest.mark.network
async def test_a_cut_closes_the_relayed_link_and_refuses_until_it_listens_again() -> None:
    upstream = await asyncio.start_server(_echo, "127.0.0.1", 0)
    target = ("127.0.0.1", int(upstream.sockets[0].getsockname()[1]))
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    proxy = TcpDelayProxy(("127.0.0.1", port), target, delay=0.0)
    await proxy.start()
    try:
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        writer.write(b"ping")
        assert await asyncio.wait_for(reader.readexactly(4), 30 * UNIT) == b"ping"
        await proxy.cut()
        assert await asyncio.wait_for(reader.read(), 30 * UNIT) == b""  # closed on us
        writer.close()
        with pytest.raises(OSError):
            await asyncio.open_connection("127.0.0.1", port)  # refused while cut
        await proxy.start()
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        writer.write(b"back")
        assert await asyncio.wait_for(reader.readexactly(4), 30 * UNIT) == b"back"
        writer.close()
    finally:
        await proxy.close()
        upstream.close()
    assert proxy.connections == 2


def test_rcll_relay_udp_relays_until_stopped_and_says_what_it_did() -> None:
    port, target = _free_udp_port(), _free_udp_port()
    receiver = _receiver(target)
    relay = subprocess.Popen(
        [sys.executable, "-m", "match_runner", "relay", "udp", f"127.0.0.1:{port}",
         f"127.0.0.1:{target}", "--drop", "0"],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert relay.stderr is not None
        assert "relaying udp" in relay.stderr.readline()  # it listens
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
            for i in range(20):
                sender.sendto(bytes([i]), ("127.0.0.1", port))
        receiver.settimeout(30 * UNIT)
        assert [receiver.recv(16) for _ in range(20)] == [bytes([i]) for i in range(20)]
        relay.send_signal(signal.SIGINT)
        _, said = relay.communicate(timeout=30 * UNIT)
        assert relay.returncode == 0
        assert "received 20, forwarded 20, dropped 0" in said
    finally:
        relay.kill()
        receiver.close()
