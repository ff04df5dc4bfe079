"""Golden frames from the real C++ protobuf_comm library (spec/wire-vectors.json).

Every frame is reproduced byte for byte (with the vector's IV or counter) and decoded back to the
vector's fields; every receiver case behaves as a correct receiver should (the C++ quirks that
the spec says not to copy are not copied: see the EXPECTED table).
"""

from __future__ import annotations

from typing import Any

import pytest

from tests.support.wire_samples import FRAMES, REGISTRY, VECTORS, message_of
from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher, Encryptor, derive_key, iv_from_counter
from wireformat.errors import (
    CryptoModeMismatch,
    DecryptionError,
    FrameTooLarge,
    LengthMismatch,
    MessageParseError,
    MissingRequiredFields,
    ProtocolError,
    TruncatedFrame,
    UnknownMessageType,
    UsageError,
)
from wireformat.frame import (
    StreamDecoder,
    decode_datagram,
    decode_datagram_v1,
    encode_frame,
    encode_frame_v1,
)
from wireformat.msgs.llsf_msgs import AttentionMessage_pb2
from wireformat.registry import MessageRegistry

KEY = "randomkey"


@pytest.mark.parametrize("case", VECTORS["key_derivation"], ids=lambda c: c["cipher"])
def test_key_derivation(case: dict[str, Any]) -> None:
    key = derive_key(case["key_string"], Cipher.from_name(case["cipher"]))
    assert key.hex() == case["derived_key_hex"]
    assert len(key) == case["key_len"]


@pytest.mark.parametrize("case", VECTORS["iv_from_counter"], ids=lambda c: str(c["counter"]))
def test_iv_from_counter(case: dict[str, Any]) -> None:
    assert iv_from_counter(case["counter"]).hex() == case["iv_hex"]


@pytest.mark.parametrize("vector", FRAMES, ids=lambda v: v["id"])
def test_payload_is_byte_identical(vector: dict[str, Any]) -> None:
    message = message_of(vector)
    assert message.SerializeToString().hex() == vector["payload_hex"]
    assert REGISTRY.key_of(message) == (vector["comp_id"], vector["msg_type"])


V2 = [v for v in FRAMES if v["header_version"] == 2]


@pytest.mark.parametrize("vector", V2, ids=lambda v: v["id"])
def test_v2_frame_is_reproduced_and_decoded(vector: dict[str, Any]) -> None:
    message = message_of(vector)
    cipher = Cipher(vector["cipher_id"])
    crypto = CryptoSettings(vector["key_string"], cipher) if cipher else None
    codec = MessageCodec(crypto=crypto)
    iv = bytes.fromhex(vector["iv_hex"]) if vector["iv_hex"] else None
    frame = codec.encode(message, iv)
    assert frame.hex() == vector["frame_hex"]
    if len(frame) <= 1024:  # the datagram path takes the same IV
        assert codec.encode_datagram(message, iv).hex() == vector["frame_hex"]
    # Decoding ignores the uninitialised reserved bytes the C++ sender leaves in its frames.
    for wire in (vector["frame_hex"], vector.get("frame_hex_as_captured", vector["frame_hex"])):
        received = MessageCodec(crypto=crypto).decode(bytes.fromhex(wire))
        assert received == message
        assert received.SerializeToString().hex() == vector["payload_hex"]
    if "ciphertext_hex" in vector:
        assert frame[8:].hex().endswith(vector["ciphertext_hex"])


def test_cbc_counter_sequence_matches_cpp_encryptor() -> None:
    """One encryptor seeded with 0 produces the -0 frame (counter 1), then the -1 frame."""
    for name in ("refbox_beacon", "robot_beacon", "gamestate", "machine_report"):
        for cipher in ("aes-128-cbc", "aes-256-cbc"):
            first, second = (
                next(v for v in FRAMES if v["id"] == f"v2-{cipher}-{name}-{i}") for i in (0, 1)
            )
            assert (first["iv_counter_seed"], first["iv_counter"], second["iv_counter"]) == (
                0,
                1,
                2,
            )
            codec = MessageCodec(
                crypto=CryptoSettings(KEY, Cipher.from_name(cipher)), counter_seed=0
            )
            assert codec.encode(message_of(first)).hex() == first["frame_hex"]
            assert codec.encode(message_of(second)).hex() == second["frame_hex"]


@pytest.mark.parametrize(
    "vector", [v for v in FRAMES if "wrong_key_result" in v], ids=lambda v: v["id"]
)
def test_wrong_key_and_no_crypto_receivers_drop_encrypted_frames(vector: dict[str, Any]) -> None:
    data = bytes.fromhex(vector["frame_hex"])
    with pytest.raises(ProtocolError):
        MessageCodec(crypto=CryptoSettings("wrongkey", Cipher.AES_128_CBC)).decode(data)
    with pytest.raises(CryptoModeMismatch):
        MessageCodec().decode(data)


def test_v1_frames() -> None:
    udp = next(v for v in FRAMES if v["id"] == "udp-peer-v1-refbox_beacon")
    tcp = next(v for v in FRAMES if v["id"] == "tcp-client-v1-refbox_beacon")
    payload = bytes.fromhex(tcp["payload_hex"])
    # We write v1 correctly (protobuf length), as the C++ TCP client does ...
    assert encode_frame_v1(2000, 1, payload).hex() == tcp["frame_hex"]
    assert decode_datagram_v1(bytes.fromhex(tcp["frame_hex"])).payload == payload
    decoder = StreamDecoder(version=1)
    (frame,) = decoder.feed(bytes.fromhex(tcp["frame_hex"]))
    assert REGISTRY.parse(frame.comp_id, frame.msg_type, frame.payload) == message_of(tcp)
    # ... and do not copy the C++ UDP peer's +4 bug: its frames are rejected like the C++ v1
    # receiver rejects them ("Invalid number of bytes received").
    assert udp["receiver_result_v1_peer"] == ["Invalid number of bytes received"]
    with pytest.raises(LengthMismatch):
        decode_datagram_v1(bytes.fromhex(udp["frame_hex"]))


# -- receiver behaviour ---------------------------------------------------------------------------
# What a correct receiver does for each case (the C++ observation is in the JSON):
#   "received" = delivered; an exception type = dropped with that error.
# Deliberate differences from the C++ library, as the spec asks:
#   * "cipher id 9 to plain peer": C++ parses the body as plaintext anyway; we drop it.
#   * "... then the same GameState in plaintext": C++ may re-deliver the previous message; we
#     deliver once and drop the plaintext frame.
UDP_EXPECTED: dict[str, list[Any]] = {
    "plain frame to crypto peer": [CryptoModeMismatch],
    "unknown msg_type 999": [UnknownMessageType],
    "unknown comp_id 1": [UnknownMessageType],
    "payload_size one too large": [LengthMismatch],
    "one trailing byte": [LengthMismatch],
    "11-byte datagram": [TruncatedFrame],
    "header_version 7 and non-zero reserved bytes": ["received"],
    "cipher id 9 to crypto peer": [DecryptionError],
    "cipher id 9 to plain peer": [CryptoModeMismatch],
    "GameState missing required field phase": [MessageParseError],
    "GameState with unknown field 111": ["received"],
    "encrypted frame with payload_size forced to 0": ["received"],
}
CRYPTO_CASES = {
    "plain frame to crypto peer",
    "cipher id 9 to crypto peer",
    "encrypted frame with payload_size forced to 0",
}
CASES = VECTORS["receiver_behaviour"]


def _outcome(codec: MessageCodec, data: bytes) -> Any:
    try:
        message = codec.decode(data)
    except ProtocolError as error:
        return type(error)
    return ("received", len(message.SerializeToString()))


@pytest.mark.parametrize(
    "case",
    [c for c in CASES if "frame_hex" in c and c["transport"] == "udp peer"],
    ids=lambda c: c["case"],
)
def test_udp_receiver_case(case: dict[str, Any]) -> None:
    crypto = CryptoSettings(KEY) if case["case"] in CRYPTO_CASES else None
    outcome = _outcome(MessageCodec(crypto=crypto), bytes.fromhex(case["frame_hex"]))
    (expected,) = UDP_EXPECTED[case["case"]]
    if expected == "received":
        delivered = [o for o in case["observed"] if o["kind"] == "received"]
        assert outcome == ("received", delivered[0]["payload_len"])
    else:
        assert outcome is expected


def _attention(serialized_size: int) -> AttentionMessage_pb2.AttentionMessage:
    """An AttentionMessage whose protobuf is exactly serialized_size bytes."""
    text_len = serialized_size - 3  # tag + 2-byte length varint
    message = AttentionMessage_pb2.AttentionMessage(message="x" * text_len)
    assert message.ByteSize() == serialized_size
    return message


@pytest.mark.parametrize(
    "case",
    [c for c in CASES if c["case"].startswith("size limit")],
    ids=lambda c: f"{c['case']}-{c['serialized_size']}",
)
def test_datagram_size_limit(case: dict[str, Any]) -> None:
    cipher = Cipher.from_name(case["case"].removeprefix("size limit ").replace("plain", "none"))
    crypto = CryptoSettings(KEY, cipher) if cipher else None
    message = _attention(case["serialized_size"])
    codec = MessageCodec(crypto=crypto)
    frame = codec.encode(message)
    assert len(frame) == case["datagram_size"]
    delivered = case["observed"][0]["kind"] == "received"
    if delivered:
        assert len(codec.encode_datagram(message)) == case["datagram_size"]  # not refused
        assert MessageCodec(crypto=crypto).decode(frame) == message
    else:
        # The C++ sender sent it and every receiver lost it; we refuse to send it, and a
        # receiver drops it as a protobuf_comm peer would.
        with pytest.raises(FrameTooLarge):
            codec.encode_datagram(message)
        with pytest.raises(LengthMismatch):
            MessageCodec(crypto=crypto).decode(frame)


def test_oversize_message_is_refused_before_sending() -> None:
    (case,) = [c for c in CASES if c["case"] == "send 1104-byte message"]
    assert case["send_threw"]
    with pytest.raises(FrameTooLarge, match="1024"):
        MessageCodec().encode_datagram(_attention(1104))


def test_plaintext_after_encrypted_is_dropped_not_redelivered() -> None:
    (case,) = [c for c in CASES if c["case"].startswith("crypto peer gets encrypted GameState")]
    vector = next(v for v in FRAMES if v["id"] == "v2-aes-128-cbc-gamestate-0")
    plain = next(v for v in FRAMES if v["id"] == "v2-plain-gamestate")
    receiver = MessageCodec(crypto=CryptoSettings(KEY))
    outcomes = [
        _outcome(receiver, bytes.fromhex(vector["frame_hex"])),
        _outcome(receiver, bytes.fromhex(plain["frame_hex"])),
    ]
    assert outcomes == [("received", 40), CryptoModeMismatch]
    assert case["observed"][0]["kind"] == "received"


TCP_CASES = [c for c in CASES if c["transport"] == "tcp stream server" and "bytes_hex" in c]


@pytest.mark.parametrize("case", TCP_CASES, ids=lambda c: c["case"])
@pytest.mark.parametrize("chunk", [1, 3, 7, 1000])
def test_stream_receiver_case(case: dict[str, Any], chunk: int) -> None:
    data = bytes.fromhex(case["bytes_hex"])
    decoder = StreamDecoder()
    frames = []
    for i in range(0, len(data), chunk):
        frames += decoder.feed(data[i : i + chunk])
    outcomes = []
    for frame in frames:
        try:
            message = REGISTRY.parse(frame.comp_id, frame.msg_type, frame.payload)
        except UnknownMessageType as error:
            outcomes.append(("server_receive_failed", error.comp_id, error.msg_type))
        else:
            outcomes.append(("server_received", message.DESCRIPTOR.full_name, len(frame.payload)))
    expected = []
    for o in case["observed"]:
        if o["kind"] == "server_received":
            expected.append(("server_received", o["type"], o["payload_len"]))
        else:
            expected.append(("server_receive_failed", o["comp_id"], o["msg_type"]))
    assert outcomes == expected
    assert decoder.buffered == 0


def test_every_receiver_case_is_covered() -> None:
    """A new case in the vectors file must get an explicit expectation here."""
    covered = (
        set(UDP_EXPECTED)
        | {c["case"] for c in TCP_CASES}
        | {
            "size limit plain",
            "size limit aes-128-cbc",
            "size limit aes-128-ecb",
            "send 1104-byte message",
            "crypto peer gets encrypted GameState then the same GameState in plaintext",
            # these two and the next two are exercised on real sockets in test_broadcast/test_stream
            "peer sends to its own recv port (same port mode), filter_self default",
            "same, after set_filter_self(false)",
            "frame split over two writes 200 ms apart",
            "client closes socket",
        }
    )
    assert {c["case"] for c in CASES} <= covered


@pytest.mark.parametrize("vector", V2, ids=lambda v: v["id"])
def test_frame_layer_alone_reproduces_every_v2_vector(vector: dict[str, Any]) -> None:
    # wireformat.frame.encode_frame without the codec's fast path: same bytes as the C++ peer.
    cipher = Cipher(vector["cipher_id"])
    encryptor = Encryptor(vector["key_string"], cipher) if cipher else None
    iv = bytes.fromhex(vector["iv_hex"]) if vector["iv_hex"] else None
    payload = bytes.fromhex(vector["payload_hex"])
    frame = encode_frame(vector["comp_id"], vector["msg_type"], payload, encryptor, iv)
    assert frame.hex() == vector["frame_hex"]


def test_comp_id_and_msg_type_must_fit_16_bits() -> None:
    assert decode_datagram(encode_frame(0xFFFF, 0, b"")).key == (0xFFFF, 0)
    assert decode_datagram(encode_frame(0, 0xFFFF, b"")).key == (0, 0xFFFF)
    for comp_id, msg_type in ((0x10000, 1), (1, 0x10000), (-1, 1), (1, -1)):
        with pytest.raises(
            UsageError, match=f"^COMP_ID and MSG_TYPE must fit 16 bits, got {comp_id}:{msg_type}$"
        ):
            encode_frame(comp_id, msg_type, b"")
        with pytest.raises(UsageError):
            encode_frame_v1(comp_id, msg_type, b"")


@pytest.mark.parametrize("vector", V2, ids=lambda v: v["id"])
def test_a_codec_with_an_empty_registry_still_sends_every_vector(vector: dict[str, Any]) -> None:
    # Message types the registry does not know are sent by their CompType enum (the slow path).
    cipher = Cipher(vector["cipher_id"])
    crypto = CryptoSettings(vector["key_string"], cipher) if cipher else None
    iv = bytes.fromhex(vector["iv_hex"]) if vector["iv_hex"] else None
    codec = MessageCodec(MessageRegistry(), crypto=crypto)
    assert codec.encode(message_of(vector), iv).hex() == vector["frame_hex"]


def test_a_message_without_its_required_fields_is_refused_on_both_paths() -> None:
    for registry in (REGISTRY, MessageRegistry()):
        with pytest.raises(MissingRequiredFields):
            MessageCodec(registry).encode(AttentionMessage_pb2.AttentionMessage())


@pytest.mark.parametrize("crypto", [None, CryptoSettings(KEY, Cipher.AES_128_CBC)])
def test_a_known_type_with_a_malformed_payload_raises(crypto: CryptoSettings | None) -> None:
    # The fast path must not hand back anything for bytes that do not parse.
    codec = MessageCodec(crypto=crypto)
    good = codec.encode(AttentionMessage_pb2.AttentionMessage(message="x"))
    comp_id, msg_type = REGISTRY.key_of(AttentionMessage_pb2.AttentionMessage())
    encryptor = Encryptor(KEY, Cipher.AES_128_CBC) if crypto else None
    for payload in (b"\x0a\x05ab", b"\xff\xff\xff", b""):  # truncated, bad tag, missing field
        frame = encode_frame(comp_id, msg_type, payload, encryptor)
        with pytest.raises(MessageParseError):
            codec.decode(frame)
    # SimTickAck (tick = field 1): "08 08 | 08 08 | 08" is truncated, while its tail from the
    # second byte would parse as a valid message: no part of the payload may be decoded alone.
    with pytest.raises(MessageParseError):
        codec.decode(encode_frame(5010, 31, b"\x08" * 5, encryptor))
    assert codec.decode(good) == AttentionMessage_pb2.AttentionMessage(message="x")
