"""Listen on UDP ports and TCP connections and print every message as one readable line.

Each UDP port is bound with SO_REUSEADDR, so the sniffer can share a port with the programs
that use it: it sees every *broadcast* datagram. (Linux hands a unicast datagram to one socket
only, so to see local-mode unicast traffic, sniff a port nobody else binds.)
"""

from __future__ import annotations

import asyncio
import contextlib
import datetime
import functools
import socket
from collections.abc import Callable
from dataclasses import dataclass, field

from google.protobuf.message import Message

from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import CIPHER_BY_ID
from wireformat.errors import ProtocolError
from wireformat.jsonmap import one_line
from wireformat.transport.common import Address, Received, format_address
from wireformat.transport.stream import StreamClient


def format_line(
    when: datetime.datetime, channel: str, sender: Address, message: Message, cipher: str
) -> str:
    """time, channel, sender, type, fields: one line per message."""
    crypt = f" [{cipher}]" if cipher != "none" else ""
    return (
        f"{when:%H:%M:%S.%f}"[:-3]
        + f" {channel} {format_address(sender)}{crypt} {message.DESCRIPTOR.full_name} "
        + one_line(message)
    )


@dataclass
class Sniffer:
    """Prints (through ``emit``) every message on the given UDP ports and TCP endpoints."""

    udp_ports: list[int]
    tcp_endpoints: list[tuple[str, int]]
    keys: dict[int, str] = field(default_factory=dict)  # UDP port -> key string
    emit: Callable[[str], None] = print
    count: int | None = None
    seen: int = 0
    done: asyncio.Event = field(default_factory=asyncio.Event)

    def _show(self, channel: str, sender: Address, message: Message, cipher: str) -> None:
        if self.done.is_set():
            return
        now = datetime.datetime.now()
        self.emit(format_line(now, channel, sender, message, cipher))
        self.seen += 1
        if self.count is not None and self.seen >= self.count:
            self.done.set()

    def _error(self, channel: str, sender: Address, error: ProtocolError) -> None:
        self.emit(
            f"{datetime.datetime.now():%H:%M:%S.%f}"[:-3]
            + f" {channel} {format_address(sender)} ! {type(error).__name__}: {error}"
        )

    async def run(self, duration: float | None = None) -> None:
        closers: list[Callable[[], object]] = []
        loop = asyncio.get_running_loop()
        try:
            for port in self.udp_ports:
                proto = _UdpTap(self, port, self.keys.get(port))
                sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
                sock.bind(("0.0.0.0", port))
                transport, _ = await loop.create_datagram_endpoint(
                    functools.partial(_identity, proto), sock=sock
                )
                closers.append(transport.close)
            for host, port in self.tcp_endpoints:
                client = _tcp_tap(self, host, port)
                await client.start()
                closers.append(client.close)
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self.done.wait(), duration)
        finally:
            for close in closers:
                result = close()
                if asyncio.iscoroutine(result):
                    await result


def _identity(tap: _UdpTap) -> _UdpTap:
    return tap


def _tcp_tap(sniffer: Sniffer, host: str, port: int) -> StreamClient:
    channel = f"tcp:{host}:{port}"

    def on_message(received: Received) -> None:
        sniffer._show(channel, received.source, received.message, "none")

    def on_error(error: ProtocolError, source: Address) -> None:
        sniffer._error(channel, source, error)

    return StreamClient(host, port, on_message=on_message, on_error=on_error)


class _UdpTap(asyncio.DatagramProtocol):
    def __init__(self, sniffer: Sniffer, port: int, key: str | None) -> None:
        self.sniffer = sniffer
        self.channel = f"udp:{port}"
        self.plain = MessageCodec()
        self.keyed = MessageCodec(crypto=CryptoSettings(key)) if key else None

    def datagram_received(self, data: bytes, addr: Address) -> None:
        cipher = CIPHER_BY_ID.get(data[1]) if len(data) > 1 else None
        codec = self.plain if not data[1:2] or data[1] == 0 or self.keyed is None else self.keyed
        try:
            message = codec.decode(data)
        except ProtocolError as error:
            self.sniffer._error(self.channel, addr, error)
            return
        self.sniffer._show(self.channel, addr, message, "?" if cipher is None else cipher.wire_name)
