"""Every field of the robot link's messages (docs/robot-link.md) maps to and from the world.

Values are exactly representable in float32 so that equality is exact after the wire.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from field_model import Pose2D, Team
from physics_sim import LinkProtocolError, RobotSession
from physics_sim.commands import CameraSettings, CameraShot, Drive, Grip, GripperAction
from physics_sim.frames import (
    CameraFrame,
    GripOutcome,
    GripperState,
    GripResult,
    SensorFrame,
    TagDetection,
)
from physics_sim.geometry import StationPoint
from physics_sim.link import (
    camera_image_message,
    command_from_message,
    grip_result_message,
    output_message,
    sensor_frame_message,
    snapshot_message,
)
from physics_sim.machines import Lamp, LampState
from physics_sim.robot import OdometryReading, RobotId
from physics_sim.workpieces import BaseColor, CapColor, RingColor, Workpiece
from tests.support.sim_harness import make_world
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as L
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as D

CYAN1 = RobotId(Team.CYAN, 1)
C1 = Workpiece(7, BaseColor.BLACK, [RingColor.GREEN, RingColor.YELLOW], CapColor.GREY)


def workpiece_of(msg: object) -> tuple[int, int, list[int], int | None]:
    cap = msg.cap_color if msg.HasField("cap_color") else None  # type: ignore[attr-defined]
    return msg.id, msg.base_color, list(msg.ring_colors), cap  # type: ignore[attr-defined]


def pose_of(msg: object) -> tuple[float, float, float]:
    return msg.x, msg.y, msg.yaw  # type: ignore[attr-defined]


def pose_tuple(pose: Pose2D) -> tuple[float, float, float]:
    return pose.x, pose.y, pose.yaw


def test_drive_command() -> None:
    assert command_from_message(L.SimDriveCommand(vx=0.5, vy=-0.25, omega=0.75)) == Drive(
        0.5, -0.25, 0.75
    )
    for bad in ({"vx": math.inf}, {"vy": math.nan}, {"omega": -math.inf}):
        values = {"vx": 0.0, "vy": 0.0, "omega": 0.0} | bad
        with pytest.raises(LinkProtocolError, match=r"^drive command with a non-finite velocity$"):
            command_from_message(L.SimDriveCommand(**values))


def test_gripper_command() -> None:
    cmd = L.SimGripperCommand(seq=7, action=L.SimGripperCommand.PLACE, point=3, machine="C-RS1")
    assert command_from_message(cmd) == Grip(
        7, GripperAction.PLACE, StationPoint.RING_SLIDE, "C-RS1"
    )
    nearest = L.SimGripperCommand(seq=8, action=L.SimGripperCommand.PICK, point=2)
    assert command_from_message(nearest) == Grip(
        8, GripperAction.PICK, StationPoint.CONVEYOR_OUTPUT, None
    )
    release = L.SimGripperCommand(seq=9, action=L.SimGripperCommand.RELEASE)
    assert command_from_message(release) == Grip(9, GripperAction.RELEASE, None, None)
    for action in (L.SimGripperCommand.PICK, L.SimGripperCommand.PLACE):
        with pytest.raises(LinkProtocolError, match=r"^PICK and PLACE need a station point$"):
            command_from_message(L.SimGripperCommand(seq=1, action=action))


def test_camera_config_and_request() -> None:
    full = L.SimCameraConfig(
        enabled=True, rate_hz=5.0, width=320, height=240, encoding=L.SimCameraConfig.JPEG
    )
    full.jpeg_quality = 70
    assert command_from_message(full) == CameraSettings(True, 5.0, 320, 240, True, 70)
    png = L.SimCameraConfig(enabled=False, encoding=L.SimCameraConfig.PNG)
    assert command_from_message(png) == CameraSettings(False, None, None, None, False, None)
    assert command_from_message(L.SimCameraConfig(enabled=True)) == CameraSettings(True)
    assert command_from_message(L.SimCameraRequest(seq=12)) == CameraShot(12)
    assert command_from_message(L.SimTickAck(tick=1)) is None


def _frame(**changes: object) -> SensorFrame:
    values: dict[str, object] = {
        "robot": CYAN1,
        "time_ns": 3_250_000_000,
        "seq": 41,
        "odometry": OdometryReading(Pose2D(1.5, -2.25, 0.5), 0.25, -0.125, 0.0625),
        "localisation": Pose2D(1.75, 2.5, -1.25),
        "loc_sigma_xy": 0.03125,
        "loc_sigma_yaw": 0.015625,
        "ranges": np.array([1.0, math.inf], dtype=np.float32),
        "tags": (TagDetection(65, 1.25, -0.5, 3.0, 0.5),),
        "gripper": GripperState.HOLDING,
        "holding": C1,
        "in_contact": True,
    }
    return SensorFrame(**(values | changes))  # type: ignore[arg-type]


def test_sensor_frame_message_carries_every_field() -> None:
    msg = D.SimSensorFrame.FromString(sensor_frame_message(_frame()).SerializeToString())
    assert (msg.sim_time.sec, msg.sim_time.nsec, msg.seq) == (3, 250_000_000, 41)
    assert pose_of(msg.odometry) == (1.5, -2.25, 0.5)
    assert (msg.odom_vx, msg.odom_vy, msg.odom_omega) == (0.25, -0.125, 0.0625)
    assert pose_of(msg.localisation) == (1.75, 2.5, -1.25)
    assert (msg.loc_sigma_xy, msg.loc_sigma_yaw) == (0.03125, 0.015625)
    assert msg.has_scan and len(msg.ranges_f32le) == 8
    assert msg.has_tags
    assert [(t.tag_id, t.x, t.y, t.yaw, t.z) for t in msg.tags] == [(65, 1.25, -0.5, 3.0, 0.5)]
    assert msg.gripper == D.GRIPPER_HOLDING
    assert workpiece_of(msg.holding) == (7, 2, [2, 4], 2)
    assert msg.in_contact


def test_sensor_frame_without_scan_tags_or_workpiece() -> None:
    frame = _frame(
        ranges=None, tags=None, holding=None, gripper=GripperState.OPEN, in_contact=False
    )
    msg = sensor_frame_message(frame)
    assert not msg.HasField("has_scan") and not msg.HasField("ranges_f32le")
    assert not msg.HasField("has_tags") and len(msg.tags) == 0
    assert not msg.HasField("holding") and msg.gripper == D.GRIPPER_OPEN
    assert not msg.in_contact
    capless = sensor_frame_message(_frame(holding=Workpiece(3, BaseColor.RED)))
    assert workpiece_of(capless.holding) == (3, 1, [], None)


def test_grip_result_message() -> None:
    msg = grip_result_message(GripResult(CYAN1, 0, 5, GripOutcome.POINT_OCCUPIED, True, C1))
    assert (msg.seq, msg.outcome, msg.workpiece_fell) == (5, 4, True)
    assert workpiece_of(msg.holding) == (7, 2, [2, 4], 2)
    empty = grip_result_message(GripResult(CYAN1, 0, 6, GripOutcome.SUCCEEDED, False, None))
    assert (empty.outcome, empty.workpiece_fell, empty.HasField("holding")) == (1, False, False)


@pytest.mark.parametrize("jpeg", [True, False])
def test_camera_image_message(jpeg: bool) -> None:
    image = np.zeros((24, 32, 3), np.uint8)
    image[:, 16:] = (0, 0, 255)
    msg = camera_image_message(CameraFrame(CYAN1, 1_500_000_000, image, jpeg, 90, 4))
    assert (msg.sim_time.sec, msg.sim_time.nsec) == (1, 500_000_000)
    assert (msg.width, msg.height, msg.request_seq) == (32, 24, 4)
    assert msg.encoding == (L.SimCameraConfig.JPEG if jpeg else L.SimCameraConfig.PNG)
    assert msg.data.startswith(b"\xff\xd8" if jpeg else b"\x89PNG")
    decoded = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
    assert decoded.shape == (24, 32, 3) and decoded[12, 28, 2] > 200 and decoded[12, 4, 2] < 50
    streamed = camera_image_message(CameraFrame(CYAN1, 0, image, jpeg, 90))
    assert not streamed.HasField("request_seq")


def test_camera_image_uses_the_frame_jpeg_quality() -> None:
    noisy = np.random.default_rng(3).integers(0, 256, (48, 64, 3), dtype=np.uint8)
    sizes = [
        len(camera_image_message(CameraFrame(CYAN1, 0, noisy, True, q)).data) for q in (20, 85, 98)
    ]
    assert sizes[0] < sizes[1] < sizes[2]


def test_snapshot_message_carries_robots_machines_and_every_workpiece() -> None:
    world = make_world()
    rid = world.add_robot(Team.MAGENTA, 3, pose=Pose2D(-2.0, 3.0, 0.5))
    world.robot(rid).holding = Workpiece(90, BaseColor.SILVER, [RingColor.BLUE])
    world.set_lamps("C-BS", {Lamp.RED: LampState.BLINK, Lamp.GREEN: LampState.ON})
    world.put_workpiece("C-BS", StationPoint.CONVEYOR_OUTPUT, Workpiece(91, BaseColor.RED))
    world.machines["C-BS"].refbox_state = "READY-AT-OUTPUT"
    world.machines["C-BS"].slide_count = 2
    world.step()
    snap = world.snapshot()
    msg = snapshot_message(snap, b"picture")
    assert (msg.sim_time.sec, msg.sim_time.nsec) == divmod(snap.time_ns, 1_000_000_000)
    (robot,) = msg.robots
    assert (robot.team_color, robot.robot_number) == (int(Team.MAGENTA), 3)
    truth = snap.robots[0]
    assert pose_of(robot.pose) == pytest.approx(pose_tuple(truth.pose), abs=1e-6)
    assert (robot.vx, robot.vy, robot.omega) == pytest.approx(truth.velocity, abs=1e-6)
    assert workpiece_of(robot.holding) == (90, 3, [1], None)
    machines = {m.name: m for m in msg.machines}
    assert len(machines) == 12
    bs = machines["C-BS"]
    truth_bs = next(m for m in snap.machines if m.name == "C-BS")
    assert pose_of(bs.pose) == pytest.approx(pose_tuple(truth_bs.pose), abs=1e-6)
    assert (bs.state, bs.slide_count) == ("READY-AT-OUTPUT", 2)
    lights = [(li.color, li.state) for li in bs.lights]
    assert lights == sorted((int(k), int(v)) for k, v in truth_bs.lamps.items())
    assert (0, 2) in lights and (2, 1) in lights
    at_point = [w for w in msg.workpieces if w.machine == "C-BS"]
    assert [(w.point, workpiece_of(w.workpiece)) for w in at_point] == [(2, (91, 1, [], None))]
    assert msg.png == b"picture"
    assert not snapshot_message(snap).HasField("png")


def test_snapshot_lists_workpieces_in_process_and_on_the_floor() -> None:
    world = make_world()
    rid = world.add_robot(Team.CYAN, 1, pose=Pose2D(-4.0, 1.0, 0.0))
    world.robot(rid).holding = Workpiece(5, BaseColor.BLACK)
    world.apply(rid, Grip(1, GripperAction.RELEASE))
    world.run(world.config.gripper.action_time + 0.1)
    (fallen,) = world.snapshot().floor
    msg = snapshot_message(world.snapshot())
    (floor,) = [w for w in msg.workpieces if w.HasField("floor_pose")]
    assert workpiece_of(floor.workpiece) == (5, 2, [], None)
    assert not floor.HasField("machine") and not floor.in_process
    assert (floor.floor_pose.x, floor.floor_pose.y) == pytest.approx((fallen.x, fallen.y))
    assert floor.floor_pose.yaw == 0.0
    # A base put at a ring station's input and processed: it is inside the machine meanwhile.
    snap = world.snapshot()
    inside = Workpiece(6, BaseColor.RED)
    busy = [
        m if m.name != "C-RS1" else type(m)(**{**_fields(m), "in_process": (inside,)})
        for m in snap.machines
    ]
    msg = snapshot_message(type(snap)(**{**_fields(snap), "machines": tuple(busy)}))
    (proc,) = [w for w in msg.workpieces if w.in_process]
    assert (proc.machine, workpiece_of(proc.workpiece)) == ("C-RS1", (6, 1, [], None))
    assert not proc.HasField("point")


def _fields(obj: object) -> dict[str, object]:
    return {name: getattr(obj, name) for name in obj.__slots__}  # type: ignore[attr-defined]


def test_a_new_session_waits_for_its_hello() -> None:
    world = make_world()
    session = RobotSession(world)
    assert (session.robot, session.team_name, session.acked_tick) == (None, "", None)
    (welcome,) = session.receive(L.SimRobotHello(team_color=0, robot_number=2))
    assert welcome.accepted and not welcome.lockstep  # type: ignore[attr-defined]
    assert world.robot(session.robot).name == "cyan-2"  # type: ignore[arg-type]  # the default name
    with pytest.raises(LinkProtocolError, match=r"^second SimRobotHello on one link$"):
        session.receive(L.SimRobotHello(team_color=0, robot_number=3))
    session.close()
    assert world.robots() == []
    # The same robot reconnects on a new link; a late second close of the old link is harmless.
    again = RobotSession(world)
    again.receive(L.SimRobotHello(team_color=0, robot_number=2))
    session.close()
    assert world.robots() == [again.robot]


def test_session_ticks_snapshots_and_misuse() -> None:
    world = make_world()
    session = RobotSession(world, lockstep=True)
    with pytest.raises(LinkProtocolError, match=r"^SimTickAck before SimRobotHello$"):
        session.receive(L.SimTickAck(tick=1))
    (welcome,) = session.receive(
        L.SimRobotHello(team_color=1, robot_number=4, team_name="Carologistics", robot_name="R4")
    )
    assert welcome.accepted and welcome.lockstep  # type: ignore[attr-defined]
    assert session.team_name == "Carologistics" and world.robot(session.robot).name == "R4"  # type: ignore[arg-type]
    cfg = world.config
    assert (welcome.lidar_beams, welcome.gripper_reach) == (  # type: ignore[attr-defined]
        cfg.lidar.beams,
        pytest.approx(cfg.gripper.reach),
    )
    assert session.receive(L.SimTickAck(tick=17)) == [] and session.acked_tick == 17
    (snap,) = session.receive(L.SimWorldSnapshotRequest())
    assert isinstance(snap, D.SimWorldSnapshot) and not snap.HasField("png")
    world.step()
    (plain,) = session.receive(L.SimWorldSnapshotRequest(include_png=True))
    (rays,) = session.receive(L.SimWorldSnapshotRequest(include_png=True, include_lidar_rays=True))
    assert plain.png != rays.png  # type: ignore[attr-defined]
    with pytest.raises(LinkProtocolError):
        session.receive(L.SimRobotWelcome(accepted=True))  # not a robot-to-simulator message
    session.close()
    assert world.robots() == []
    with pytest.raises(LinkProtocolError, match=r"^message on a closed session$"):
        session.receive(L.SimTickAck(tick=18))


def test_hello_with_robot_number_0_is_refused() -> None:
    world = make_world()
    (refused,) = RobotSession(world).receive(L.SimRobotHello(team_color=0, robot_number=0))
    assert refused.IsInitialized() and not refused.accepted  # type: ignore[attr-defined]
    reason = "team colour must be CYAN or MAGENTA and the robot number >= 1"
    assert refused.reason == reason  # type: ignore[attr-defined]
    assert world.robots() == []


def test_output_message_dispatch() -> None:
    assert isinstance(output_message(_frame()), D.SimSensorFrame)
    image = CameraFrame(CYAN1, 0, np.zeros((8, 8, 3), np.uint8), False, 90)
    assert isinstance(output_message(image), D.SimCameraImage)
    result = GripResult(CYAN1, 0, 1, GripOutcome.BUSY, False, None)
    assert isinstance(output_message(result), L.SimGripperResult)
