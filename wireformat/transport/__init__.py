"""asyncio transports of protobuf_comm: TCP stream server/client and the UDP broadcast peer.

A thin shell around the I/O-free codec: they feed it bytes and write out what it returns.
"""

from wireformat.transport.broadcast import BroadcastPeer, local_ipv4_addresses
from wireformat.transport.common import Address, Received, TransportStats
from wireformat.transport.stream import (
    Backoff,
    NotConnected,
    StreamClient,
    StreamConnection,
    StreamLimits,
    StreamServer,
)

__all__ = [
    "Address",
    "Backoff",
    "BroadcastPeer",
    "NotConnected",
    "Received",
    "StreamClient",
    "StreamConnection",
    "StreamLimits",
    "StreamServer",
    "TransportStats",
    "local_ipv4_addresses",
]
