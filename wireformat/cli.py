"""``rcll wire`` / ``python -m wireformat``: decode, encode and sniff protobuf_comm frames."""

from __future__ import annotations

import asyncio
import json
import re
import sys
from typing import NoReturn

import click

from wireformat.cli_params import parse_endpoint
from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import CIPHER_BY_ID, Cipher
from wireformat.errors import UsageError, WireError
from wireformat.frame import decode_datagram_v1
from wireformat.jsonmap import from_json, to_json_dict
from wireformat.registry import default_registry

CIPHER_NAMES = [c.wire_name for c in Cipher if c is not Cipher.NONE]


def _fail(message: str) -> NoReturn:
    click.echo(f"error: {message}", err=True)
    sys.exit(2)


def _hex_bytes(text: str, what: str) -> bytes:
    cleaned = re.sub(r"[\s:]", "", text)
    if cleaned.lower().startswith("0x"):
        cleaned = cleaned[2:]
    try:
        return bytes.fromhex(cleaned)
    except ValueError:
        _fail(f"{what} is not valid hex: {text[:40]!r}")
        raise AssertionError("unreachable") from None


@click.group(name="wire", help="Decode, encode and sniff protobuf_comm frames (RCLL wire format).")
def wire() -> None:
    pass


@wire.command(help="Decode one frame given as HEX and print it as one JSON object.")
@click.argument("frame_hex", metavar="HEX")
@click.option(
    "--key", help="Key string for an encrypted frame (the cipher is read from the frame)."
)
@click.option("--v1", is_flag=True, help="Read a legacy protocol-version-1 frame.")
def decode(frame_hex: str, key: str | None, v1: bool) -> None:
    data = _hex_bytes(frame_hex, "HEX")
    registry = default_registry()
    try:
        if v1:
            frame = decode_datagram_v1(data)
        else:
            if len(data) > 1 and data[1] != 0 and not key:
                known = CIPHER_BY_ID.get(data[1])
                _fail(f"frame is encrypted ({known.wire_name if known else data[1]}); give --key")
            frame = MessageCodec(registry, CryptoSettings(key) if key else None).decode_frame(data)
        message = registry.parse(frame.comp_id, frame.msg_type, frame.payload)
    except WireError as error:
        _fail(str(error))
        return
    click.echo(
        json.dumps(
            {
                "comp_id": frame.comp_id,
                "msg_type": frame.msg_type,
                "type": message.DESCRIPTOR.full_name,
                "cipher": frame.cipher.wire_name,
                "payload_hex": frame.payload.hex(),
                "message": to_json_dict(message),
            }
        )
    )


@wire.command(help="Encode a message given as JSON and print the frame as hex.")
@click.option(
    "--type", "type_name", required=True, help="Message type, e.g. llsf_msgs.BeaconSignal."
)
@click.option("--json", "json_text", required=True, help="The message in protobuf JSON mapping.")
@click.option(
    "--cipher", type=click.Choice(CIPHER_NAMES), help="Encrypt (default aes-128-cbc with --key)."
)
@click.option("--key", help="Key string; turns encryption on.")
@click.option("--iv", "iv_hex", help="16-byte CBC IV as hex, for deterministic output.")
def encode(
    type_name: str, json_text: str, cipher: str | None, key: str | None, iv_hex: str | None
) -> None:
    registry = default_registry()
    if cipher and not key:
        _fail("--cipher needs --key")
    try:
        message = from_json(json_text, registry.by_name(type_name)())
        crypto = CryptoSettings(key, Cipher.from_name(cipher or "aes-128-cbc")) if key else None
        iv = _hex_bytes(iv_hex, "--iv") if iv_hex else None
        if iv is not None and len(iv) != 16:
            _fail(f"--iv must be 16 bytes, got {len(iv)}")
        frame = MessageCodec(registry, crypto).encode(message, iv)
    except UsageError as error:
        _fail(str(error))
        return
    click.echo(frame.hex())


def _echo_flushed(line: str) -> None:
    click.echo(line)
    sys.stdout.flush()  # one line at a time, also when piped into another program


def _parse_keys(values: tuple[str, ...], ports: tuple[int, ...]) -> dict[int, str]:
    keys: dict[int, str] = {}
    for value in values:
        port_text, sep, key = value.partition("=")
        if sep and port_text.isdigit():
            keys[int(port_text)] = key
        else:
            keys.update({port: value for port in ports})
    return keys


def _parse_endpoint(text: str) -> tuple[str, int]:
    try:
        return parse_endpoint(text)
    except ValueError as error:
        _fail(f"--tcp {error}")


@wire.command(help="Print every message on UDP ports and/or TCP endpoints, one line each.")
@click.option("--udp", "udp_ports", type=int, multiple=True, help="UDP port to listen on (repeat).")
@click.option("--tcp", "tcp", multiple=True, help="HOST:PORT of a stream server (repeat).")
@click.option(
    "--key",
    "keys",
    multiple=True,
    help="Key string for all UDP ports, or PORT=KEY for one (repeat).",
)
@click.option("--count", type=int, help="Stop after this many messages.")
@click.option("--duration", type=float, help="Stop after this many seconds.")
def sniff(
    udp_ports: tuple[int, ...],
    tcp: tuple[str, ...],
    keys: tuple[str, ...],
    count: int | None,
    duration: float | None,
) -> None:
    from wireformat.sniff import Sniffer

    if not udp_ports and not tcp:
        _fail("give at least one --udp PORT or --tcp HOST:PORT")
    sniffer = Sniffer(
        list(udp_ports),
        [_parse_endpoint(t) for t in tcp],
        _parse_keys(keys, udp_ports),
        emit=_echo_flushed,
        count=count,
    )
    try:
        asyncio.run(sniffer.run(duration))
    except KeyboardInterrupt:
        pass
    except OSError as error:
        _fail(str(error))


def main() -> None:
    wire(prog_name="python -m wireformat")
