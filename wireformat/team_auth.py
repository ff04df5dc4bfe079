"""The team link's default ports, handshake and sealed frames (docs/team-link.md). No I/O.

The referee box's AES-128-CBC framing hides a message but proves nothing: anyone may replay a
frame, and a wrong key is only noticed by chance in the padding. The team link adds a
handshake and a tag on top of the same framing:

1. teamserver -> robot, plaintext: ``TeamLinkChallenge`` (version 1, 16 random bytes ``Ns``);
2. robot -> teamserver, plaintext: ``TeamLinkAuth`` (colour, number, 16 random bytes ``Nr``,
   ``proof = HMAC-SHA256(S, "rcll-team-link/1 auth" | Ns | Nr | colour byte | BE32 number)``),
   where ``S`` is the team secret: SHA-256 applied 8 times to the key string (the referee box's
   own key derivation, 32 bytes);
3. from then on every frame, both ways, is sealed::

       02 02 00 00 | BE32 size | IV (16) | AES-128-CBC(PKCS7(BE16 comp | BE16 type | pb)) | tag
       tag = HMAC-SHA256(M, direction | BE64 seq | the frame up to the tag)[:16]
       M   = HMAC-SHA256(S, "rcll-team-link/1 mac" | Ns | Nr)

   with the AES key of the team channel (the key string through the same derivation, first 16
   bytes), ``direction`` 0 robot -> teamserver and 1 teamserver -> robot, and ``seq`` the
   frame's number in its direction on this connection (0, 1, ...). ``size`` counts IV,
   ciphertext and the 16-byte tag; ``pb`` is the protobuf message.

A peer without the key cannot make a proof or a tag; a captured session replayed meets a new
``Ns``; a frame replayed, reordered or reflected within a session has the wrong ``seq`` or
direction. Every failure raises :class:`~wireformat.errors.AuthRefused` and the connection is
closed by the transport.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import struct
from collections.abc import Callable, Sequence
from typing import TypeVar

from google.protobuf.message import DecodeError

from wireformat.crypto import Cipher, Decryptor, Encryptor, derive_key
from wireformat.errors import AuthRefused, LengthMismatch, ProtocolError, TruncatedFrame
from wireformat.frame import (
    DEFAULT_MAX_STREAM_PAYLOAD,
    FRAME_HEADER,
    FRAME_HEADER_LEN,
    MESSAGE_HEADER,
    MESSAGE_HEADER_LEN,
    Frame,
    encode_frame,
)
from wireformat.msgs.rcll_team import TeamLinkAuth_pb2 as auth_pb

#: the teamserver's robot-link TCP port by team colour, the default both sides assume
TEAM_LINK_PORTS = {"cyan": 4460, "magenta": 4461}

VERSION = 1
LABEL = b"rcll-team-link/1"
NONCE_LEN = 16
PROOF_LEN = 32
TAG_LEN = 16
ROBOT_TO_SERVER = 0
SERVER_TO_ROBOT = 1
SEALED_CIPHER = Cipher.AES_128_CBC
_SEQ = struct.Struct("!BQ")  # direction, seq
_MIN_SEALED = 16 + 16 + TAG_LEN  # IV, one block, tag
_CHALLENGE_KEY = (auth_pb.TeamLinkChallenge.COMP_ID, auth_pb.TeamLinkChallenge.MSG_TYPE)
_M = TypeVar("_M", auth_pb.TeamLinkChallenge, auth_pb.TeamLinkAuth)
_AUTH_KEY = (auth_pb.TeamLinkAuth.COMP_ID, auth_pb.TeamLinkAuth.MSG_TYPE)


def team_secret(key: str) -> bytes:
    """The 32-byte secret of a team key string (SHA-256 applied 8 times, as the refbox derives)."""
    return derive_key(key, Cipher.AES_256_CBC)


def auth_proof(
    secret: bytes, server_nonce: bytes, robot_nonce: bytes, color: int, number: int
) -> bytes:
    """The robot's proof that it knows the key, bound to this connection and its robot slot."""
    data = LABEL + b" auth" + server_nonce + robot_nonce + bytes((color,)) + number.to_bytes(4)
    return hmac.new(secret, data, hashlib.sha256).digest()


def session_mac_key(secret: bytes, server_nonce: bytes, robot_nonce: bytes) -> bytes:
    """The connection's MAC key."""
    return hmac.new(secret, LABEL + b" mac" + server_nonce + robot_nonce, hashlib.sha256).digest()


class Sealer:
    """Seals plaintext v2 frames for one direction of one connection."""

    def __init__(self, key: str, mac_key: bytes, direction: int) -> None:
        self._encryptor = Encryptor(key, SEALED_CIPHER)
        self._mac_key = mac_key
        self._direction = direction
        self.seq = 0

    def seal(self, plain_frame: bytes, iv: bytes | None = None) -> bytes:
        """The sealed frame of a plaintext v2 frame (as ``encode_frame`` makes it); ``iv``
        fixes the CBC IV (worked examples; by default a fresh random one)."""
        body = self._encryptor.encrypt(plain_frame[FRAME_HEADER_LEN:], iv)
        head = FRAME_HEADER.pack(2, int(SEALED_CIPHER), len(body) + TAG_LEN) + body
        tag = _tag(self._mac_key, self._direction, self.seq, head)
        self.seq += 1
        return head + tag


class Opener:
    """Checks and opens sealed frames of one direction of one connection."""

    def __init__(self, key: str, mac_key: bytes, direction: int) -> None:
        self._decryptor = Decryptor(key)
        self._mac_key = mac_key
        self._direction = direction
        self.seq = 0

    def open(self, cipher: int, frame: bytes) -> Frame:
        """The message frame inside a whole sealed frame; raises :class:`AuthRefused`."""
        if cipher != SEALED_CIPHER:
            raise AuthRefused(f"frame {self.seq} is not sealed (cipher byte {cipher})")
        if len(frame) < FRAME_HEADER_LEN + _MIN_SEALED:
            raise AuthRefused(f"sealed frame of {len(frame)} bytes is too short")
        head, tag = frame[:-TAG_LEN], frame[-TAG_LEN:]
        if not hmac.compare_digest(tag, _tag(self._mac_key, self._direction, self.seq, head)):
            raise AuthRefused(f"frame {self.seq}: bad tag (forged, replayed or out of order)")
        self.seq += 1
        try:
            plain = self._decryptor.decrypt(cipher, head[FRAME_HEADER_LEN:])
        except ProtocolError as error:  # a tagged frame always decrypts; only our peer's bug
            raise AuthRefused(f"sealed frame does not decrypt: {error}") from None
        if len(plain) < MESSAGE_HEADER_LEN:
            raise AuthRefused("sealed frame holds no message header")
        comp_id, msg_type = MESSAGE_HEADER.unpack_from(plain)
        return Frame(comp_id, msg_type, plain[MESSAGE_HEADER_LEN:], SEALED_CIPHER)


def _tag(mac_key: bytes, direction: int, seq: int, head: bytes) -> bytes:
    return hmac.new(mac_key, _SEQ.pack(direction, seq) + head, hashlib.sha256).digest()[:TAG_LEN]


class TeamLinkSession:
    """One end of one team-link connection: the handshake, then sealed frames.

    Used by the stream transport in place of its plain decoder (``feed``, ``buffered``,
    ``failed``); ``opening`` is what to write when the connection is made, ``take_output`` what
    to write after each ``feed`` (the handshake's answer, and frames sealed before the
    handshake was done), ``seal`` turns plaintext frames into what to write now. The teamserver
    side learns the robot's ``identity`` (colour, number) from its proof.
    """

    def __init__(
        self,
        key: str,
        robot: tuple[int, int] | None = None,
        max_payload: int = DEFAULT_MAX_STREAM_PAYLOAD,
        random: Callable[[int], bytes] = os.urandom,
    ) -> None:
        if not key:
            raise ValueError("the team link needs the team's key")
        self._key = key
        self._secret = team_secret(key)
        self._max_payload = max_payload
        self.identity: tuple[int, int] | None = robot
        self._is_robot = robot is not None
        self._nonce = random(NONCE_LEN)
        self._buffer = bytearray()
        self._failed: ProtocolError | None = None
        self._sealer: Sealer | None = None
        self._opener: Opener | None = None
        self._queued: list[bytes] = []
        self._output = bytearray()

    @classmethod
    def server(cls, key: str, max_payload: int = DEFAULT_MAX_STREAM_PAYLOAD) -> TeamLinkSession:
        return cls(key, None, max_payload)

    @classmethod
    def robot(cls, key: str, color: int, number: int) -> TeamLinkSession:
        return cls(key, (color, number))

    @property
    def established(self) -> bool:
        return self._opener is not None

    @property
    def buffered(self) -> int:
        return len(self._buffer)

    @property
    def failed(self) -> ProtocolError | None:
        return self._failed

    def opening(self) -> bytes:
        """The first bytes of the connection: the teamserver's challenge (a robot sends none)."""
        if self._is_robot:
            return b""
        challenge = auth_pb.TeamLinkChallenge(version=VERSION, nonce=self._nonce)
        return encode_frame(*_CHALLENGE_KEY, challenge.SerializeToString())

    def seal(self, plain_frames: Sequence[bytes]) -> bytes:
        """What to write for these plaintext frames: sealed, or b"" while they wait for the
        handshake (they go out with ``take_output`` once it is done)."""
        if self._sealer is None:
            self._queued.extend(plain_frames)
            return b""
        return b"".join(map(self._sealer.seal, plain_frames))

    def take_output(self) -> bytes:
        out, self._output = bytes(self._output), bytearray()
        return out

    def feed(self, data: bytes) -> list[Frame]:
        """Every message frame completed by ``data`` (as ``StreamDecoder.feed``)."""
        if self._failed is not None:
            raise self._failed
        self._buffer += data
        frames: list[Frame] = []
        try:
            while (raw := self._next()) is not None:
                cipher, frame = raw
                if self._opener is None:
                    self._handshake(cipher, frame)
                else:
                    frames.append(self._opener.open(cipher, frame))
        except ProtocolError as error:
            self._failed = error
            if frames:
                return frames
            raise
        return frames

    def _next(self) -> tuple[int, bytes] | None:
        buf = self._buffer
        if len(buf) < FRAME_HEADER_LEN:
            return None
        _version, cipher, size = FRAME_HEADER.unpack_from(buf)
        if size < MESSAGE_HEADER_LEN:
            raise TruncatedFrame(f"stream frame with payload_size {size} < 4")
        if size > self._max_payload:
            raise LengthMismatch(f"stream frame of {size} bytes exceeds {self._max_payload}")
        end = FRAME_HEADER_LEN + size
        if len(buf) < end:
            return None
        frame = bytes(buf[:end])
        del buf[:end]
        return cipher, frame

    def _handshake(self, cipher: int, frame: bytes) -> None:
        if cipher != 0:
            raise AuthRefused("an encrypted frame before the handshake (no TeamLinkAuth)")
        key = MESSAGE_HEADER.unpack_from(frame, FRAME_HEADER_LEN)
        payload = frame[FRAME_HEADER_LEN + MESSAGE_HEADER_LEN :]
        if self._is_robot:
            self._on_challenge(key, payload)
        else:
            self._on_auth(key, payload)
        assert self._sealer is not None
        self._output += b"".join(map(self._sealer.seal, self._queued))
        self._queued.clear()

    def _on_challenge(self, key: tuple[int, int], payload: bytes) -> None:
        if key != _CHALLENGE_KEY:
            raise AuthRefused(f"expected TeamLinkChallenge {_CHALLENGE_KEY}, got {key}")
        challenge = _parse(auth_pb.TeamLinkChallenge(), payload)
        if challenge.version != VERSION or len(challenge.nonce) != NONCE_LEN:
            raise AuthRefused(f"unsupported challenge (version {challenge.version})")
        assert self.identity is not None
        color, number = self.identity
        proof = auth_proof(self._secret, challenge.nonce, self._nonce, color, number)
        answer = auth_pb.TeamLinkAuth(
            team_color=color,  # type: ignore[arg-type]
            number=number,
            nonce=self._nonce,
            proof=proof,
        )
        self._output += encode_frame(*_AUTH_KEY, answer.SerializeToString())
        self._start(challenge.nonce, self._nonce, ROBOT_TO_SERVER)

    def _on_auth(self, key: tuple[int, int], payload: bytes) -> None:
        if key != _AUTH_KEY:
            raise AuthRefused(f"expected TeamLinkAuth {_AUTH_KEY}, got {key[0]}:{key[1]}")
        answer = _parse(auth_pb.TeamLinkAuth(), payload)
        if len(answer.nonce) != NONCE_LEN or len(answer.proof) != PROOF_LEN:
            raise AuthRefused("TeamLinkAuth: nonce or proof of the wrong length")
        color, number = int(answer.team_color), answer.number
        expected = auth_proof(self._secret, self._nonce, answer.nonce, color, number)
        if not hmac.compare_digest(expected, answer.proof):
            raise AuthRefused("TeamLinkAuth: the proof does not match the team's key")
        self.identity = (color, number)
        self._start(self._nonce, answer.nonce, SERVER_TO_ROBOT)

    def _start(self, server_nonce: bytes, robot_nonce: bytes, sending: int) -> None:
        mac_key = session_mac_key(self._secret, server_nonce, robot_nonce)
        self._sealer = Sealer(self._key, mac_key, sending)
        self._opener = Opener(self._key, mac_key, 1 - sending)


def _parse(message: _M, payload: bytes) -> _M:
    try:
        message.ParseFromString(payload)
    except DecodeError as error:
        raise AuthRefused(f"{message.DESCRIPTOR.name} does not parse: {error}") from None
    if not message.IsInitialized():
        raise AuthRefused(f"{message.DESCRIPTOR.name} lacks required fields")
    return message
