"""The robot link's I/O-free session: hello, commands, frames as rcll_sim messages."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from field_model import Pose2D, Team
from physics_sim import LinkProtocolError, RobotSession
from physics_sim.frames import GripperState, SensorFrame
from physics_sim.link import decode_ranges, output_message, sensor_frame_message
from physics_sim.robot import OdometryReading, RobotId
from tests.support.sim_harness import make_world
from wireformat.codec import MessageCodec
from wireformat.frame import StreamDecoder
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as L
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as D


def test_hello_then_commands_then_frames() -> None:
    world = make_world()
    session = RobotSession(world)
    with pytest.raises(LinkProtocolError):
        session.receive(L.SimDriveCommand(vx=0.1, vy=0, omega=0))
    (welcome,) = session.receive(L.SimRobotHello(team_color=1, robot_number=2, team_name="M"))
    assert isinstance(welcome, L.SimRobotWelcome) and welcome.accepted
    assert welcome.lidar_beams == 360 and welcome.start_pose.x < 0
    session.receive(L.SimDriveCommand(vx=0.5, vy=0.0, omega=0.0))
    world.run(0.5)
    frames = [output_message(o) for o in world.drain_outputs()]
    scans = [f for f in frames if isinstance(f, D.SimSensorFrame) and f.has_scan]
    assert len(scans) == 6  # 10 Hz: at the first step, then at 0.1, 0.2, ... 0.5 s
    ranges = decode_ranges(scans[-1])
    assert ranges.shape == (360,) and ranges.dtype == np.float32 and np.isfinite(ranges).any()
    assert all(f.IsInitialized() for f in frames)
    # The robot drove forward (+y from its start spot) and odometry followed.
    assert scans[-1].odometry.y > welcome.start_pose.y + 0.05
    assert scans[-1].sim_time.sec == 0 and math.isclose(
        scans[-1].sim_time.nsec, 0.5e9, rel_tol=0.01
    )


def test_frames_survive_the_wire_codec() -> None:
    world = make_world()
    session = RobotSession(world)
    session.receive(L.SimRobotHello(team_color=0, robot_number=1))
    world.step()
    codec = MessageCodec()
    data = b"".join(codec.encode(output_message(o)) for o in world.drain_outputs())
    decoded = [codec.parse(f) for f in StreamDecoder().feed(data)]
    assert isinstance(decoded[0], D.SimSensorFrame)
    assert len(decode_ranges(decoded[0])) == 360  # type: ignore[arg-type]


def documented_ranges(msg: D.SimSensorFrame) -> list[float]:
    """docs/robot-link.md: ranges_f32le holds one little-endian float32 per beam. Read with
    struct alone, as a client in another language would."""
    data = msg.ranges_f32le
    assert len(data) % 4 == 0
    return list(struct.unpack(f"<{len(data) // 4}f", data))


def test_lidar_ranges_are_little_endian_float32_on_the_wire() -> None:
    ranges = np.array([0.5, 1.25, math.inf, 7.75], dtype=np.float32)
    frame = SensorFrame(
        RobotId(Team.CYAN, 1), 0, 1, OdometryReading(Pose2D(0, 0, 0), 0, 0, 0), Pose2D(0, 0, 0),
        0.0, 0.0, ranges, None, GripperState.OPEN, None, False,
    )  # fmt: skip
    codec = MessageCodec()
    (wire_frame,) = StreamDecoder().feed(codec.encode(sensor_frame_message(frame)))
    msg = codec.parse(wire_frame)
    assert isinstance(msg, D.SimSensorFrame) and msg.has_scan
    # IEEE 754 binary32: 0.5 = 3f000000, 1.25 = 3fa00000, +inf = 7f800000, 7.75 = 40f80000;
    # little-endian puts the low byte first.
    assert msg.ranges_f32le == bytes.fromhex("0000003f0000a03f0000807f0000f840")
    assert documented_ranges(msg) == [0.5, 1.25, math.inf, 7.75]


def test_simulated_scan_decodes_to_ranges_within_the_announced_limits() -> None:
    world = make_world()
    session = RobotSession(world)
    (welcome,) = session.receive(L.SimRobotHello(team_color=1, robot_number=1, team_name="C"))
    world.step()
    (scan,) = [
        m for m in map(output_message, world.drain_outputs())
        if isinstance(m, D.SimSensorFrame) and m.has_scan
    ]  # fmt: skip
    ranges = documented_ranges(scan)
    assert len(ranges) == welcome.lidar_beams
    hits = [r for r in ranges if not math.isinf(r)]
    assert hits and all(r > 0 for r in ranges)
    assert all(welcome.lidar_range_min <= r <= welcome.lidar_range_max for r in hits)


def test_refusals_and_errors() -> None:
    world = make_world()
    a = RobotSession(world)
    a.receive(L.SimRobotHello(team_color=0, robot_number=1))
    b = RobotSession(world)
    (refused,) = b.receive(L.SimRobotHello(team_color=0, robot_number=1))
    assert not refused.accepted and "already" in refused.reason  # type: ignore[attr-defined]
    with pytest.raises(LinkProtocolError):
        a.receive(L.SimRobotHello(team_color=0, robot_number=1))
    with pytest.raises(LinkProtocolError):
        a.receive(L.SimDriveCommand(vx=math.nan, vy=0, omega=0))
    with pytest.raises(LinkProtocolError):
        a.receive(L.SimGripperCommand(seq=1, action=L.SimGripperCommand.PICK))  # no point
    a.close()
    assert world.robots() == []


def test_snapshot_request_with_png() -> None:
    world = make_world()
    session = RobotSession(world)
    session.receive(L.SimRobotHello(team_color=0, robot_number=1))
    (snap,) = session.receive(L.SimWorldSnapshotRequest(include_png=True))
    assert isinstance(snap, D.SimWorldSnapshot)
    assert len(snap.machines) == 12 and len(snap.robots) == 1
    assert snap.png.startswith(b"\x89PNG")
    shelf = [w for w in snap.workpieces if w.machine == "C-CS1"]
    assert len(shelf) == 3  # the cap station's shelf carriers
