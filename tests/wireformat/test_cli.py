"""The wire command line: decode and encode every golden frame, errors, and a live sniff."""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
from typing import Any

import pytest
from click.testing import CliRunner
from google.protobuf import json_format

from tests.conftest import UNIT
from tests.support.netutil import eventually, free_udp_port
from tests.support.wire_samples import FRAMES, game_state, message_of
from wireformat.cli import wire
from wireformat.codec import CryptoSettings
from wireformat.transport import BroadcastPeer, StreamServer

V2 = [v for v in FRAMES if v["header_version"] == 2]


def run(*args: str) -> Any:
    return CliRunner().invoke(wire, list(args))


@pytest.mark.parametrize("vector", V2, ids=lambda v: v["id"])
def test_decode_every_vector(vector: dict[str, Any]) -> None:
    args = [
        "decode",
        vector["frame_hex_as_captured"]
        if "frame_hex_as_captured" in vector
        else vector["frame_hex"],
    ]
    if vector["key_string"]:
        args += ["--key", vector["key_string"]]
    result = run(*args)
    assert result.exit_code == 0, result.output
    out = json.loads(result.output)
    assert out["comp_id"] == vector["comp_id"] and out["msg_type"] == vector["msg_type"]
    assert out["type"] == vector["message_type"]
    assert out["cipher"] == vector["cipher"]
    assert out["payload_hex"] == vector["payload_hex"]
    cls = type(message_of(vector))
    assert json_format.ParseDict(out["message"], cls()) == message_of(vector)


@pytest.mark.parametrize("vector", V2, ids=lambda v: v["id"])
def test_encode_every_vector(vector: dict[str, Any]) -> None:
    message_json = json.dumps(
        json_format.MessageToDict(message_of(vector), preserving_proto_field_name=True)
    )
    args = ["encode", "--type", vector["message_type"], "--json", message_json]
    if vector["key_string"]:
        args += ["--cipher", vector["cipher"], "--key", vector["key_string"]]
    if vector["iv_hex"]:
        args += ["--iv", vector["iv_hex"]]
    result = run(*args)
    assert result.exit_code == 0, result.output
    assert result.output.strip() == vector["frame_hex"]


@pytest.mark.parametrize(
    "args",
    [
        ["decode", "zz"],
        ["decode", "0200"],
        [
            "decode",
            "020000000000002c07d003e70a08087d1080cab5ee01180220142808320d4361726f6c6f6769737469637340004a054752495053",
        ],
        ["decode", "0202000000000030" + "00" * 48],
        ["decode", "0202000000000030" + "00" * 48, "--key", "randomkey"],
        ["encode", "--type", "llsf_msgs.Nope", "--json", "{}"],
        ["encode", "--type", "llsf_msgs.GameState", "--json", "{not json"],
        ["encode", "--type", "llsf_msgs.GameState", "--json", '{"state": "RUNNING"}'],
        ["encode", "--type", "llsf_msgs.Time", "--json", '{"sec": 1, "nsec": 2}'],
        ["encode", "--type", "GameInfo", "--json", "{}", "--cipher", "aes-128-cbc"],
    ],
)
def test_bad_input_gives_one_line_error_and_exit_code_2(args: list[str]) -> None:
    result = run(*args)
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")


def test_module_and_rcll_entry_points() -> None:
    frame = V2[0]["frame_hex"]
    for cmd in ([sys.executable, "-m", "wireformat"], [sys.executable, "-m", "rcll_cli", "wire"]):
        done = subprocess.run(
            [*cmd, "decode", frame], capture_output=True, text=True, timeout=30 * UNIT
        )
        assert done.returncode == 0, done.stderr
        assert json.loads(done.stdout)["type"] == "llsf_msgs.BeaconSignal"
        bad = subprocess.run(
            [*cmd, "decode", "00"], capture_output=True, text=True, timeout=30 * UNIT
        )
        assert bad.returncode == 2 and bad.stderr.startswith("error:")


@pytest.mark.timeout(240)
async def test_sniff_prints_udp_and_tcp_messages() -> None:
    plain_port, team_port, src_port = free_udp_port(), free_udp_port(), free_udp_port()
    got: list[Any] = []
    async with StreamServer(0, "127.0.0.1", on_message=lambda c, r: None) as server:
        proc = await asyncio.create_subprocess_exec(
            sys.executable,
            "-m",
            "wireformat",
            "sniff",
            "--udp",
            str(plain_port),
            "--udp",
            str(team_port),
            "--key",
            f"{team_port}=randomkey",
            "--tcp",
            f"127.0.0.1:{server.port}",
            "--count",
            "3",
            "--duration",
            str(120 * UNIT),  # --count 3 ends it as soon as the three messages are in
            stdout=asyncio.subprocess.PIPE,
            stderr=asyncio.subprocess.PIPE,
        )
        try:
            await eventually(lambda: len(server.connections) == 1, timeout=60 * UNIT)
            # connected: its UDP taps are bound too (the sniffer binds them first)
            async with BroadcastPeer(
                "127.255.255.255", plain_port, src_port, on_message=got.append
            ) as a:
                a.send(game_state(11))
                a.set_crypto(CryptoSettings("randomkey"))
                a.send(game_state(12), to=("127.255.255.255", team_port))
                server.broadcast(game_state(13))
                out, err = await asyncio.wait_for(proc.communicate(), 120 * UNIT)
        finally:
            if proc.returncode is None:
                proc.kill()
                await proc.wait()
    lines = out.decode().strip().splitlines()
    assert proc.returncode == 0, err.decode()
    assert len(lines) == 3, lines
    by_time = {int(line.split("sec: ")[1].split()[0]): line for line in lines}
    assert f"udp:{plain_port} 127.0.0.1:{src_port} llsf_msgs.GameState" in by_time[11]
    assert f"udp:{team_port}" in by_time[12] and "[aes-128-cbc]" in by_time[12]
    assert f"tcp:127.0.0.1:{server.port}" in by_time[13]
    assert "phase: EXPLORATION" in by_time[13]
