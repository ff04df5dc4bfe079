"""Hostile frames for ``rcll flood``: seeded, pure, one generator per kind of bad input.

Every frame is built from a ``random.Random``, so a seed gives the same bytes every time. Valid
frames come from wireformat's own encoder; everything else is made from them by cutting,
flipping bits, lying in the length header, encrypting with the wrong key, or is random bytes.
:func:`predict_datagram` and :func:`predict_stream` run the same decoder as the services on a
frame, so the flood knows beforehand what each service must count as received or dropped.
"""

from __future__ import annotations

import enum
import random
import struct
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message

from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher
from wireformat.errors import ProtocolError
from wireformat.frame import MAX_DATAGRAM, StreamDecoder
from wireformat.registry import MessageRegistry, default_registry

WRONG_KEY = "not-the-key"
_SIZE = struct.Struct("!I")


class Kind(enum.Enum):
    RANDOM = "random"
    TRUNCATED = "truncated"
    OVERSIZED = "oversized"
    MUTATED = "mutated"
    UNEXPECTED = "unexpected-type"
    UNKNOWN = "unknown-type"
    WRONG_KEY = "wrong-key"
    PLAINTEXT = "plaintext-on-keyed"


#: the kinds that end a TCP connection (the stream cannot go on after them)
STREAM_ENDING = frozenset({Kind.RANDOM, Kind.TRUNCATED, Kind.OVERSIZED})


@dataclass(frozen=True)
class Hostile:
    kind: Kind
    data: bytes


def fill_required(message: Message, rng: random.Random) -> Message:
    """``message`` with every required field set (random scalars, nested ones recursively)."""
    for field in message.DESCRIPTOR.fields:
        if not field.is_required:
            continue
        if field.type == FieldDescriptor.TYPE_MESSAGE:
            fill_required(getattr(message, field.name), rng)
        elif field.type == FieldDescriptor.TYPE_ENUM and field.enum_type is not None:
            setattr(message, field.name, rng.choice(sorted(field.enum_type.values_by_number)))
        elif field.type == FieldDescriptor.TYPE_STRING:
            setattr(message, field.name, rng.choice(("", "x", "Flood", "ÿ" * 3)))
        elif field.type == FieldDescriptor.TYPE_BYTES:
            setattr(message, field.name, rng.randbytes(rng.randint(0, 16)))
        elif field.type == FieldDescriptor.TYPE_BOOL:
            setattr(message, field.name, rng.random() < 0.5)
        elif field.type in (FieldDescriptor.TYPE_FLOAT, FieldDescriptor.TYPE_DOUBLE):
            setattr(message, field.name, rng.uniform(-100, 100))
        else:
            setattr(message, field.name, rng.randint(0, 1000))
    return message


class FrameMaker:
    """Makes hostile frames of each kind for one socket.

    ``unexpected``: names of valid message types the service does not expect there (it must
    ignore them); ``key``: the channel's key when it is encrypted (UDP team channel), which
    makes valid frames encrypted and allows the plaintext kind; ``stream``: frames for TCP.
    """

    def __init__(
        self,
        rng: random.Random,
        unexpected: Sequence[str],
        *,
        key: str | None = None,
        stream: bool = False,
        registry: MessageRegistry | None = None,
    ) -> None:
        self.rng = rng
        self.registry = registry or default_registry()
        self.stream = stream
        self.key = key
        self.classes = [self.registry.by_name(name) for name in unexpected]
        keyed = CryptoSettings(key, Cipher.AES_128_CBC) if key else CryptoSettings()
        # the IVs' counters seeded too: a seed gives the same bytes, encrypted ones included
        self.codec = MessageCodec(self.registry, keyed, rng.getrandbits(64))
        self.plain = MessageCodec(self.registry)
        wrong = CryptoSettings(WRONG_KEY, Cipher.AES_128_CBC)
        self.wrong = MessageCodec(self.registry, wrong, rng.getrandbits(64))
        kinds = [k for k in Kind if k is not Kind.PLAINTEXT or key]
        self.kinds = kinds

    def valid(self) -> bytes:
        """A valid frame of an unexpected type, in the channel's crypto mode."""
        message = fill_required(self.rng.choice(self.classes)(), self.rng)
        data = self.codec.encode(message)
        return data if self.stream or len(data) <= MAX_DATAGRAM else self.valid()

    def make(self, kind: Kind) -> Hostile:
        return Hostile(kind, getattr(self, "_" + kind.name.lower())())

    def frames(self, count: int) -> Iterator[Hostile]:
        """``count`` frames, the kinds in turn (an equal share of each)."""
        for i in range(count):
            yield self.make(self.kinds[i % len(self.kinds)])

    # -- the kinds -----------------------------------------------------------------------------
    def _random(self) -> bytes:
        data = bytearray(self.rng.randbytes(self.rng.randint(0, 1100)))
        if self.stream and len(data) >= 8:  # a header whose size no frame can have here
            size = self.rng.choice((self.rng.randint(0, 3), len(data) - 7 + self.rng.randint(0, 9)))
            data[4:8] = _SIZE.pack(size)
        return bytes(data)

    def _truncated(self) -> bytes:
        data = self.valid()
        return data[: self.rng.randint(1 if self.stream else 0, len(data) - 1)]

    def _oversized(self) -> bytes:
        if self.stream:  # a length header over the 64 MiB limit, then a little of a body
            size = self.rng.randint(64 * 1024 * 1024 + 1, 2**32 - 1)
            return bytes([2, 0, 0, 0]) + _SIZE.pack(size) + self.rng.randbytes(16)
        data = self.valid()
        if self.rng.random() < 0.5:  # a datagram over the 1024-byte receive limit
            extra = self.rng.randbytes(self.rng.randint(MAX_DATAGRAM - len(data) + 1, 4000))
            body = data[8:] + extra
            return data[:4] + _SIZE.pack(len(body)) + body
        return data[:4] + _SIZE.pack(self.rng.randint(len(data) - 7, 2**32 - 1)) + data[8:]

    def _mutated(self) -> bytes:
        data = bytearray(self.valid())
        lo = 12 if self.stream else 0
        while len(data) <= lo:  # an empty body: nothing to flip on TCP
            data = bytearray(self.valid())
        # On TCP the header and the type stay: the stream goes on, and a flipped type could
        # make a control command of it (SetTeamName, SetGamePhase) on the unauthenticated
        # control port, which is input to obey, not to drop. Headers and types are hostile
        # in the random, oversized and unknown-type kinds there.
        for _ in range(self.rng.randint(1, 8)):
            data[self.rng.randrange(lo, len(data))] ^= 1 << self.rng.randrange(8)
        return bytes(data)

    def _unexpected(self) -> bytes:
        return self.valid()

    def _unknown(self) -> bytes:
        while True:
            comp, typ = self.rng.randrange(65536), self.rng.randrange(65536)
            if (comp, typ) not in self.registry:
                break
        body = struct.pack("!HH", comp, typ) + self.rng.randbytes(self.rng.randint(0, 64))
        return bytes([2, 0, 0, 0]) + _SIZE.pack(len(body)) + body

    def _wrong_key(self) -> bytes:
        return self.wrong.encode(fill_required(self.rng.choice(self.classes)(), self.rng))

    def _plaintext(self) -> bytes:
        return self.plain.encode(fill_required(self.rng.choice(self.classes)(), self.rng))


@dataclass
class Prediction:
    """What a service must count for some frames: accepted messages and drops by error kind."""

    received: int = 0
    dropped: Counter[str] | None = None

    def __post_init__(self) -> None:
        if self.dropped is None:
            self.dropped = Counter()

    @property
    def drops(self) -> Counter[str]:
        assert self.dropped is not None
        return self.dropped

    def add(self, other: Prediction) -> None:
        self.received += other.received
        self.drops.update(other.drops)


def predict_datagram(codec: MessageCodec, data: bytes) -> Prediction:
    """What a BroadcastPeer with ``codec`` counts for one datagram."""
    try:
        codec.decode(data)
    except ProtocolError as error:
        return Prediction(0, Counter({type(error).__name__: 1}))
    return Prediction(1)


def predict_stream(codec: MessageCodec, chunks: Sequence[bytes]) -> Prediction:
    """What a stream server counts for one connection that sends ``chunks`` and then ends."""
    decoder = StreamDecoder(max_payload=64 * 1024 * 1024)
    out = Prediction()
    for chunk in chunks:
        try:
            frames = decoder.feed(chunk)
        except ProtocolError as error:
            out.drops[type(error).__name__] += 1
            return out
        for frame in frames:
            try:
                codec.parse(frame)
            except ProtocolError as error:
                out.drops[type(error).__name__] += 1
            else:
                out.received += 1
        if decoder.failed is not None:
            out.drops[type(decoder.failed).__name__] += 1
            return out
    if decoder.buffered:
        out.drops["TruncatedFrame"] += 1
    return out
