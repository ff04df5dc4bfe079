"""The team link's handshake and sealed frames, without sockets (wireformat.team_auth)."""

from __future__ import annotations

import pytest

from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.errors import AuthRefused
from wireformat.frame import Frame
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, Team_pb2
from wireformat.team_auth import (
    SERVER_TO_ROBOT,
    Sealer,
    TeamLinkSession,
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
    fake_sealer = Sealer("guessed", session_mac_key(team_secret("guessed"), fake._nonce,
                         bytes(16)), SERVER_TO_ROBOT)  # fmt: skip
    with pytest.raises(AuthRefused):
        robot.feed(fake_sealer.seal(CODEC.encode(beacon(0))))
