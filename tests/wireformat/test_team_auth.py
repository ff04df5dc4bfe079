"""The team link's handshake and sealed frames, without sockets (wireformat.team_auth)."""

from __future__ import annotations

from pathlib import Path

import pytest

from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher, derive_key
from wireformat.errors import AuthRefused
from wireformat.frame import Frame
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, Team_pb2
from wireformat.team_auth import (
    ROBOT_TO_SERVER,
    SERVER_TO_ROBOT,
    Sealer,
    TeamLinkSession,
    auth_proof,
    session_mac_key,
    team_secret,
)

KEY = "randomkey"
CODEC = MessageCodec()


def beacon(number: int = 2, seq: int = 1) -> BeaconSignal_pb2.BeaconSignal:
    b = BeaconSignal_pb2.BeaconSignal(
        seq=seq, number=number, team_name="Carologistics", peer_name=f"R-{number}",
        team_color=Team_pb2.CYAN,
    )  # fmt: skip
    b.time.sec = 0
    b.time.nsec = 0
    return b


def messages(frames: list[Frame]) -> list[object]:
    return [CODEC.parse(f) for f in frames]


def connect(
    server_key: str = KEY, robot_key: str = KEY, number: int = 2
) -> tuple[TeamLinkSession, TeamLinkSession, bytes]:
    """A server and a robot session after the handshake; also the robot's bytes so far."""
    server = TeamLinkSession.server(server_key)
    robot = TeamLinkSession.robot(robot_key, Team_pb2.CYAN, number)
    assert robot.opening() == b""
    assert robot.feed(server.opening()) == []
    sent = robot.take_output() + robot.seal([CODEC.encode(beacon(number))])
    return server, robot, sent


def test_a_robot_with_the_key_is_known_by_the_slot_it_proved_and_frames_pass_both_ways() -> None:
    server, robot, sent = connect()
    assert messages(server.feed(sent)) == [beacon()]
    assert server.identity == (Team_pb2.CYAN, 2) and server.established
    reply = server.seal([CODEC.encode(beacon(0, 7)), CODEC.encode(beacon(0, 8))])
    assert messages(robot.feed(reply[:5]) + robot.feed(reply[5:])) == [beacon(0, 7), beacon(0, 8)]


def test_frames_sealed_before_the_challenge_go_out_after_the_answer() -> None:
    server = TeamLinkSession.server(KEY)
    robot = TeamLinkSession.robot(KEY, Team_pb2.CYAN, 1)
    assert robot.seal([CODEC.encode(beacon(1))]) == b""  # waits for the handshake
    robot.feed(server.opening())
    assert messages(server.feed(robot.take_output())) == [beacon(1)]


@pytest.mark.parametrize(
    ("what", "make"),
    [
        ("wrong key", lambda: connect(robot_key="otherkey")[2]),
        ("no key: a plaintext beacon", lambda: CODEC.encode(beacon())),
        ("no handshake: a beacon encrypted as on the refbox's team channel",
         lambda: MessageCodec(crypto=CryptoSettings(KEY)).encode(beacon())),
        ("a captured session replayed", lambda: connect()[2]),
    ],
)  # fmt: skip
def test_a_peer_without_the_key_is_refused_before_any_message(what: str, make: object) -> None:
    server = TeamLinkSession.server(KEY)
    server.opening()
    with pytest.raises(AuthRefused):
        server.feed(make())  # type: ignore[operator]
    assert server.identity is None and not server.established
    with pytest.raises(AuthRefused):  # and stays refused
        server.feed(b"")


def _in_session(what: str) -> tuple[TeamLinkSession, bytes]:
    """A teamserver session after the handshake and the beacon, and ``what`` an attacker on the
    same connection makes of the robot's next two frames."""
    server, robot, sent = connect()
    server.feed(sent)
    first = robot.seal([CODEC.encode(beacon(2, 2))])
    second = robot.seal([CODEC.encode(beacon(2, 3))])
    data = {
        "replayed": first + first,
        "reordered": second + first,
        "tampered": first[:-20] + bytes([first[-20] ^ 1]) + first[-19:],
        "reflected": server.seal([CODEC.encode(beacon(2, 2))]),
        "plaintext": CODEC.encode(beacon(2, 2)),
    }[what]
    return server, data


@pytest.mark.parametrize("what", ["replayed", "reordered", "tampered", "reflected", "plaintext"])
def test_a_frame_replayed_reordered_tampered_reflected_or_plain_in_a_session_is_refused(
    what: str,
) -> None:
    server, data = _in_session(what)
    delivered = server.feed(data) if what == "replayed" else []
    if what == "replayed":  # the first copy is good; the copy breaks the stream
        assert messages(delivered) == [beacon(2, 2)]
        assert isinstance(server.failed, AuthRefused)
    else:
        with pytest.raises(AuthRefused):
            server.feed(data)


def test_a_robot_refuses_a_teamserver_that_does_not_know_the_key() -> None:
    fake = TeamLinkSession.server("guessed")  # a challenge costs nothing to make
    robot = TeamLinkSession.robot(KEY, Team_pb2.CYAN, 1)
    robot.feed(fake.opening())
    answer = robot.take_output()
    with pytest.raises(AuthRefused):
        fake.feed(answer)  # the fake cannot check the proof, and accepting it does not help:
    mac = session_mac_key(team_secret("guessed"), bytes(16), bytes(16))
    fake_sealer = Sealer("guessed", mac, SERVER_TO_ROBOT)
    with pytest.raises(AuthRefused):
        robot.feed(fake_sealer.seal(CODEC.encode(beacon(0))))


def _doc_example() -> dict[str, bytes]:
    """The worked example's hex values from docs/team-link.md (continuation lines joined)."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "team-link.md").read_text()
    block = text[text.index("### Worked example") :]
    block = block[block.index("```\n") + 4 :]
    values: dict[str, str] = {}
    last = ""
    for line in block[: block.index("```")].splitlines():
        name, hex_part = line[:14].strip(), line[14:].strip()
        if name:
            last = name
            values[last] = hex_part
        else:
            values[last] += hex_part
    return {name: bytes.fromhex(v) for name, v in values.items()}


def test_the_docs_worked_example_is_what_the_implementation_makes() -> None:
    doc = _doc_example()
    ns, nr, iv = bytes(range(16)), bytes(range(16, 32)), bytes(range(32, 48))
    secret = team_secret(KEY)
    assert doc["S"] == secret and doc["AES key"] == derive_key(KEY, Cipher.AES_128_CBC)
    server = TeamLinkSession(KEY, random=lambda n: ns)  # the example's nonces
    robot = TeamLinkSession(KEY, (Team_pb2.CYAN, 1), random=lambda n: nr)
    assert server.opening() == doc["challenge"]
    robot.feed(doc["challenge"])
    assert robot.take_output() == doc["auth frame"]
    assert auth_proof(secret, ns, nr, Team_pb2.CYAN, 1) == doc["proof"]
    assert session_mac_key(secret, ns, nr) == doc["M"]
    plain = CODEC.encode(beacon(1))
    assert plain == doc["plain beacon"]
    sealed = Sealer(KEY, doc["M"], ROBOT_TO_SERVER).seal(plain, iv)
    assert sealed == doc["sealed beacon"]
    server.feed(doc["auth frame"])
    assert messages(server.feed(sealed)) == [beacon(1)]
