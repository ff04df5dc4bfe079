"""A protobuf_comm UDP peer reads into a 1024-byte buffer: a 1024-byte datagram is legal, 1025 is
not (wire-spec 3.5), on every path that decodes or sends one."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from wireformat.cli import wire
from wireformat.codec import MessageCodec
from wireformat.errors import FrameTooLarge, LengthMismatch
from wireformat.frame import decode_datagram, encode_frame
from wireformat.msgs.llsf_msgs import VersionInfo_pb2

LIMIT = 1024  # stated here, not read from the product


def version_info_of_size(size: int) -> tuple[VersionInfo_pb2.VersionInfo, bytes]:
    """A VersionInfo whose plaintext v2 frame is exactly ``size`` bytes."""
    for n in range(size):
        msg = VersionInfo_pb2.VersionInfo(
            version_major=1, version_minor=2, version_micro=3, version_string="x" * n
        )
        frame = MessageCodec().encode(msg)
        if len(frame) == size:
            return msg, frame
    raise AssertionError(f"no VersionInfo makes a {size}-byte frame")


@pytest.mark.parametrize("size", [LIMIT - 1, LIMIT])
def test_datagrams_up_to_1024_bytes_decode(size: int) -> None:
    msg, frame = version_info_of_size(size)
    assert decode_datagram(frame).payload == msg.SerializeToString()
    decoded_frame, decoded = MessageCodec().decode_with_frame(frame)
    assert decoded == msg and len(decoded_frame.payload) == size - 12
    assert MessageCodec().encode_datagram(msg) == frame
    result = CliRunner().invoke(wire, ["decode", frame.hex()])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["message"]["version_string"] == msg.version_string


def test_a_1025_byte_datagram_is_refused_on_every_path() -> None:
    msg, frame = version_info_of_size(LIMIT + 1)
    with pytest.raises(LengthMismatch):
        decode_datagram(frame)
    with pytest.raises(LengthMismatch):
        MessageCodec().decode_with_frame(frame)
    with pytest.raises(FrameTooLarge):
        MessageCodec().encode_datagram(msg)
    result = CliRunner().invoke(wire, ["decode", frame.hex()])
    assert result.exit_code == 2 and "1024" in result.output


def test_raw_frames_at_the_limit() -> None:
    # The frame layer alone, with a payload that is no protobuf at all.
    assert len(decode_datagram(encode_frame(7, 8, bytes(LIMIT - 12))).payload) == LIMIT - 12
    with pytest.raises(LengthMismatch):
        decode_datagram(encode_frame(7, 8, bytes(LIMIT - 11)))
