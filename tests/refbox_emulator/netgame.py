"""A referee-box process shell on real loopback sockets, driven like a team and a simulator.

Time is the simulator's: the service waits for SimTimeSync and the test advances it over TCP,
so every game time is exact and nothing depends on the machine's speed.
"""

from __future__ import annotations

import asyncio
import socket
from collections import defaultdict
from dataclasses import dataclass, field

from google.protobuf.message import Message

from refbox_emulator import Channel, EmulatorConfig, RefereeBox
from refbox_emulator.service import RefboxService
from refbox_emulator.settings import PeerSettings, RefboxSettings
from tests.conftest import UNIT
from tests.wireformat.netutil import eventually
from wireformat.codec import CryptoSettings
from wireformat.msgs.llsf_msgs import SimTimeSync_pb2
from wireformat.transport import BroadcastPeer, Received, StreamClient


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class NetGame:
    """The running service, one TCP client (referee + simulator), and one robot-side peer per
    channel that records what arrives."""

    service: RefboxService
    tcp: StreamClient
    peers: dict[Channel, BroadcastPeer]
    udp_inbox: dict[Channel, list[Message]] = field(default_factory=lambda: defaultdict(list))
    udp_errors: dict[Channel, list[str]] = field(default_factory=lambda: defaultdict(list))
    tcp_inbox: list[Message] = field(default_factory=list)
    sim_time: float = 0.0

    @property
    def box(self) -> RefereeBox:
        return self.service.engine

    async def send_tcp(self, message: Message) -> None:
        """Send over TCP and wait until the refbox has handled it (TCP keeps order)."""
        before = self.service.server.stats.received
        self.tcp.send(message)
        await eventually(lambda: self.service.server.stats.received > before, 2 * UNIT)

    async def send_udp(self, channel: Channel, message: Message) -> None:
        peer = self.service.peers[channel]
        before = peer.stats.received + sum(peer.stats.errors.values())
        self.peers[channel].send(message)
        await eventually(
            lambda: peer.stats.received + sum(peer.stats.errors.values()) > before, 2 * UNIT
        )

    async def advance(self, seconds: float, step: float = 0.04) -> None:
        """Advance simulator time in steps (one refbox tick per step)."""
        end = self.sim_time + seconds
        while self.sim_time < end - 1e-9:
            self.sim_time = round(min(end, self.sim_time + step), 6)
            sync = SimTimeSync_pb2.SimTimeSync(real_time_factor=1.0, paused=False)
            sync.sim_time.sec = int(self.sim_time)
            sync.sim_time.nsec = round((self.sim_time - int(self.sim_time)) * 1e9)
            self.tcp.send(sync)
        await eventually(lambda: abs(self.service.clock.now() - self.sim_time) < 1e-6, 5 * UNIT)

    def robot_crypto(self, channel: Channel, key: str | None) -> None:
        self.peers[channel].set_crypto(CryptoSettings(key) if key else None)

    async def close(self) -> None:
        await self.tcp.close()
        for peer in self.peers.values():
            peer.close()
        await self.service.close()


async def start_net_game(config: EmulatorConfig | None = None) -> NetGame:
    ports = {ch: (free_udp_port(), free_udp_port()) for ch in Channel}
    settings = RefboxSettings(
        tcp_host="127.0.0.1",
        tcp_port=0,
        public=PeerSettings(send_port=ports[Channel.PUBLIC][0], recv_port=ports[Channel.PUBLIC][1]),
        cyan=PeerSettings(send_port=ports[Channel.CYAN][0], recv_port=ports[Channel.CYAN][1]),
        magenta=PeerSettings(
            send_port=ports[Channel.MAGENTA][0], recv_port=ports[Channel.MAGENTA][1]
        ),
        wait_for_simulator=True,
    )
    service = RefboxService(RefereeBox(config or EmulatorConfig()), settings)
    await service.start()
    inbox: dict[Channel, list[Message]] = defaultdict(list)
    errors: dict[Channel, list[str]] = defaultdict(list)
    peers = {}
    for ch, (refbox_send, refbox_recv) in ports.items():
        # a robot mirrors the refbox's pair: it listens where the refbox sends
        def on_message(r: Received, ch: Channel = ch) -> None:
            inbox[ch].append(r.message)

        def on_error(e: Exception, a: object, ch: Channel = ch) -> None:
            errors[ch].append(type(e).__name__)

        peer = BroadcastPeer(
            "127.0.0.1", refbox_recv, refbox_send, on_message=on_message, on_error=on_error
        )
        await peer.start()
        peers[ch] = peer
    tcp_inbox: list[Message] = []
    tcp = StreamClient(
        "127.0.0.1", service.server.port, on_message=lambda r: tcp_inbox.append(r.message)
    )
    await tcp.start()
    await tcp.wait_connected(2 * UNIT)
    game = NetGame(service, tcp, peers, inbox, errors, tcp_inbox)
    await eventually(lambda: len(service.server.connections) == 1)
    return game


async def wait_for(inbox: list[Message], cls: type[Message], timeout: float = 3.0) -> Message:
    """The first message of type cls that arrives in inbox (looking at what is there too)."""
    seen = 0
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout * UNIT
    while loop.time() < deadline:
        for message in inbox[seen:]:
            if isinstance(message, cls):
                return message
        seen = len(inbox)
        await asyncio.sleep(0.01)
    raise AssertionError(f"no {cls.DESCRIPTOR.full_name} arrived")
