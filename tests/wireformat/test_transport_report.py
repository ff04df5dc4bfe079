"""The listening sockets' counters in the log: registered while open, a last line at close,
a truncated frame at end of file counted once, periodic lines from the runner."""

from __future__ import annotations

import asyncio
import logging
import socket

import pytest

from tests.conftest import UNIT
from tests.support.netutil import eventually
from wireformat.frame import encode_frame
from wireformat.transport import BroadcastPeer, StreamServer, report
from wireformat.transport.common import TransportStats
from wireformat.transport.runner import run

pytestmark = pytest.mark.timeout(30)


def _lines(caplog: pytest.LogCaptureFixture) -> list[dict[str, object]]:
    return [
        dict(getattr(r, "rcll_fields", {}))
        for r in caplog.records
        if getattr(r, "rcll_event", None) == report.EVENT
    ]


def test_stats_as_dict_sums_the_drops() -> None:
    stats = TransportStats(received=3)
    stats.errors["TruncatedFrame"] += 2
    stats.errors["ResourceLimit"] += 1
    assert stats.dropped == 3
    assert stats.as_dict()["errors"] == {"ResourceLimit": 1, "TruncatedFrame": 2}
    assert stats.as_dict()["received"] == 3


async def test_stream_server_counts_connections_and_a_frame_cut_at_eof(
    caplog: pytest.LogCaptureFixture,
) -> None:
    caplog.set_level(logging.INFO, "wireformat.transport")
    server = StreamServer(0, "127.0.0.1", on_message=lambda c, r: None)
    await server.start()
    assert report.open_sockets()[server.label] is server.stats
    loop = asyncio.get_running_loop()
    for data in (encode_frame(2000, 3, b"")[:6], b"\x02\x00\x00\x00\xff\xff\xff\xff"):
        with socket.create_connection(("127.0.0.1", server.port)) as sock:
            sock.sendall(data)
        await loop.run_in_executor(None, lambda: None)
        await eventually(lambda: not server.connections, 5 * UNIT)
    await eventually(lambda: server.stats.connections == 2, 5 * UNIT)
    # one cut frame (counted at end of file), one oversized header (counted once, not twice)
    assert server.stats.errors == {"TruncatedFrame": 1, "LengthMismatch": 1}
    label = server.label
    await server.close()
    assert label not in report.open_sockets()
    final = [line for line in _lines(caplog) if line["socket"] == label]
    assert final[-1]["final"] is True
    assert final[-1]["dropped"] == 2 and final[-1]["connections"] == 2


async def test_broadcast_peer_registers_under_its_recv_port(
    caplog: pytest.LogCaptureFixture,
) -> None:
    caplog.set_level(logging.INFO, "wireformat.transport")
    peer = BroadcastPeer("127.0.0.1", 9, 0, on_message=lambda r: None, bind_host="127.0.0.1")
    await peer.start()
    assert peer.label == f"udp:{peer.recv_port}"
    report.log_all()
    assert any(line["socket"] == peer.label and not line["final"] for line in _lines(caplog))
    peer.close()
    peer.close()  # closing twice writes one last line
    assert [line["final"] for line in _lines(caplog) if line["socket"] == peer.label] == [
        False,
        True,
    ]


def test_interval_from_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(report.INTERVAL_VARIABLE, "0.5")
    assert report.interval_from_environment() == 0.5
    monkeypatch.setenv(report.INTERVAL_VARIABLE, "0")
    assert report.interval_from_environment() == 0.0
    monkeypatch.setenv(report.INTERVAL_VARIABLE, "soon")
    assert report.interval_from_environment() == report.DEFAULT_INTERVAL
    monkeypatch.delenv(report.INTERVAL_VARIABLE)
    assert report.interval_from_environment() == report.DEFAULT_INTERVAL


def test_runner_reports_periodically(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.INFO, "wireformat.transport")
    monkeypatch.setenv(report.INTERVAL_VARIABLE, "0.02")

    async def main() -> str:
        server = StreamServer(0, "127.0.0.1", on_message=lambda c, r: None)
        await server.start()
        await asyncio.sleep(0.2)
        await server.close()
        return server.label

    label = run(main())
    lines = [line for line in _lines(caplog) if line["socket"] == label]
    assert len(lines) >= 3 and lines[-1]["final"] is True
