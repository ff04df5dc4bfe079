"""The robot link's I/O-free protocol: rcll_sim messages <-> world commands and outputs.

One :class:`RobotSession` per TCP connection. The shell decodes frames into messages and calls
:meth:`RobotSession.receive`; the session answers with messages to write back (a welcome, an
error reply) and queues commands into the world. The world's outputs for the session's robot
become messages through :func:`output_message`. A malformed or out-of-order message from the
peer raises :class:`LinkProtocolError` (the shell logs it, counts it and closes or ignores).
"""

from __future__ import annotations

import enum
import math

import numpy as np
import numpy.typing as npt
from google.protobuf.message import Message

from field_model import Pose2D, Team
from physics_sim.commands import (
    CameraSettings,
    CameraShot,
    Drive,
    Grip,
    GripperAction,
    RobotCommand,
)
from physics_sim.frames import CameraFrame, GripResult, RobotOutput, SensorFrame
from physics_sim.geometry import StationPoint
from physics_sim.robot import RobotId
from physics_sim.workpieces import Workpiece
from physics_sim.world import World, WorldError, WorldSnapshot
from wireformat.msgs.rcll_sim import SimCommon_pb2, SimRobotLink_pb2, SimSensorData_pb2
from wireformat.timestamps import set_time_ns


class LinkProtocolError(Exception):
    """The peer misbehaved: bad hello, command before hello, invalid values."""


class SessionState(enum.Enum):
    AWAIT_HELLO = "await-hello"
    ACTIVE = "active"
    CLOSED = "closed"


def _pose(msg: SimCommon_pb2.SimPose, pose: Pose2D) -> None:
    msg.x = pose.x
    msg.y = pose.y
    msg.yaw = pose.yaw


def _workpiece(msg: SimCommon_pb2.SimWorkpiece, wp: Workpiece) -> None:
    msg.id = wp.id
    msg.base_color = int(wp.base)  # type: ignore[assignment]
    msg.ring_colors.extend(int(r) for r in wp.rings)  # type: ignore[misc]
    if wp.cap is not None:
        msg.cap_color = int(wp.cap)  # type: ignore[assignment]


def command_from_message(msg: Message) -> RobotCommand | None:
    """The world command for a robot-to-simulator message; None for session messages."""
    if isinstance(msg, SimRobotLink_pb2.SimDriveCommand):
        values = (msg.vx, msg.vy, msg.omega)
        if not all(math.isfinite(v) for v in values):
            raise LinkProtocolError("drive command with a non-finite velocity")
        return Drive(*values)
    if isinstance(msg, SimRobotLink_pb2.SimGripperCommand):
        action = GripperAction(int(msg.action))
        point = StationPoint(int(msg.point)) if msg.HasField("point") else None
        if action is not GripperAction.RELEASE and point is None:
            raise LinkProtocolError("PICK and PLACE need a station point")
        machine = msg.machine if msg.HasField("machine") else None
        return Grip(int(msg.seq), action, point, machine)
    if isinstance(msg, SimRobotLink_pb2.SimCameraConfig):
        enc = msg.encoding if msg.HasField("encoding") else None
        return CameraSettings(
            enabled=msg.enabled,
            rate_hz=msg.rate_hz if msg.HasField("rate_hz") else None,
            width=msg.width if msg.HasField("width") else None,
            height=msg.height if msg.HasField("height") else None,
            jpeg=None if enc is None else enc == SimRobotLink_pb2.SimCameraConfig.JPEG,
            jpeg_quality=msg.jpeg_quality if msg.HasField("jpeg_quality") else None,
        )
    if isinstance(msg, SimRobotLink_pb2.SimCameraRequest):
        return CameraShot(int(msg.seq))
    return None


def sensor_frame_message(frame: SensorFrame) -> SimSensorData_pb2.SimSensorFrame:
    msg = SimSensorData_pb2.SimSensorFrame()
    set_time_ns(msg.sim_time, frame.time_ns)
    msg.seq = frame.seq
    odo = frame.odometry
    _pose(msg.odometry, odo.pose)
    msg.odom_vx, msg.odom_vy, msg.odom_omega = odo.vx, odo.vy, odo.omega
    _pose(msg.localisation, frame.localisation)
    msg.loc_sigma_xy = frame.loc_sigma_xy
    msg.loc_sigma_yaw = frame.loc_sigma_yaw
    if frame.ranges is not None:
        msg.has_scan = True
        msg.ranges_f32le = frame.ranges.astype("<f4", copy=False).tobytes()
    if frame.tags is not None:
        msg.has_tags = True
        for t in frame.tags:
            msg.tags.add(tag_id=t.tag_id, x=t.x, y=t.y, yaw=t.yaw, z=t.z)
    msg.gripper = int(frame.gripper)  # type: ignore[assignment]
    if frame.holding is not None:
        _workpiece(msg.holding, frame.holding)
    msg.in_contact = frame.in_contact
    return msg


def camera_image_message(frame: CameraFrame) -> SimSensorData_pb2.SimCameraImage:
    from physics_sim.camera import encode_image  # OpenCV only where images are made

    msg = SimSensorData_pb2.SimCameraImage()
    set_time_ns(msg.sim_time, frame.time_ns)
    h, w = frame.image.shape[:2]
    msg.width, msg.height = w, h
    enc = SimRobotLink_pb2.SimCameraConfig
    msg.encoding = enc.JPEG if frame.jpeg else enc.PNG
    msg.data = encode_image(frame.image, frame.jpeg, frame.jpeg_quality)
    if frame.request_seq is not None:
        msg.request_seq = frame.request_seq
    return msg


def grip_result_message(result: GripResult) -> SimRobotLink_pb2.SimGripperResult:
    msg = SimRobotLink_pb2.SimGripperResult(seq=result.seq, outcome=int(result.outcome))  # type: ignore[arg-type]
    msg.workpiece_fell = result.workpiece_fell
    if result.holding is not None:
        _workpiece(msg.holding, result.holding)
    return msg


def output_message(out: RobotOutput) -> Message:
    """The rcll_sim message that carries a world output to its robot."""
    if isinstance(out, SensorFrame):
        return sensor_frame_message(out)
    if isinstance(out, CameraFrame):
        return camera_image_message(out)
    return grip_result_message(out)


def decode_ranges(msg: SimSensorData_pb2.SimSensorFrame) -> npt.NDArray[np.float32]:
    """The lidar ranges of a frame as float32 (for robots and tests)."""
    return np.frombuffer(msg.ranges_f32le, dtype="<f4").astype(np.float32)


def snapshot_message(
    snap: WorldSnapshot, png: bytes | None = None
) -> SimSensorData_pb2.SimWorldSnapshot:
    msg = SimSensorData_pb2.SimWorldSnapshot()
    set_time_ns(msg.sim_time, snap.time_ns)
    for r in snap.robots:
        rs = msg.robots.add(team_color=int(r.id.team), robot_number=r.id.number)
        _pose(rs.pose, r.pose)
        rs.vx, rs.vy, rs.omega = r.velocity
        if r.holding is not None:
            _workpiece(rs.holding, r.holding)
    for m in snap.machines:
        ms = msg.machines.add(name=m.name, state=m.refbox_state, slide_count=m.slide_count)
        _pose(ms.pose, m.pose)
        for lamp, state in sorted(m.lamps.items()):
            ms.lights.add(color=int(lamp), state=int(state))
        for point, wp in m.contents.items():
            if wp is not None:
                pw = msg.workpieces.add(machine=m.name, point=int(point))
                _workpiece(pw.workpiece, wp)
        for wp in m.in_process:
            pw = msg.workpieces.add(machine=m.name, in_process=True)
            _workpiece(pw.workpiece, wp)
    for f in snap.floor:
        pw = msg.workpieces.add()
        _workpiece(pw.workpiece, f.workpiece)
        _pose(pw.floor_pose, Pose2D(f.x, f.y, 0.0))
    if png is not None:
        msg.png = png
    return msg


def welcome_message(
    world: World, rid: RobotId, lockstep: bool, paced_acks: bool = False
) -> SimRobotLink_pb2.SimRobotWelcome:
    lid = world.config.lidar
    msg = SimRobotLink_pb2.SimRobotWelcome(accepted=True, lockstep=lockstep)
    if paced_acks:
        msg.paced_acks = True
    _pose(msg.start_pose, world.robot(rid).pose)
    msg.lidar_angle_min = lid.angle_min
    msg.lidar_angle_increment = lid.angle_increment
    msg.lidar_beams = lid.beams
    msg.lidar_range_min = lid.range_min
    msg.lidar_range_max = lid.range_max
    msg.gripper_reach = world.config.gripper.reach
    return msg


class RobotSession:
    """One robot link: hello first, then commands; lockstep acks go to ``acked_tick``."""

    def __init__(self, world: World, lockstep: bool = False, paced_acks: bool = False) -> None:
        self.world = world
        self.lockstep = lockstep
        self.paced_acks = paced_acks  # paced with a lead bound: SimTicks to answer
        self.state = SessionState.AWAIT_HELLO
        self.robot: RobotId | None = None
        self.team_name = ""
        self.acked_tick: int | None = None
        self.welcomed_tick = 0  # the hub's tick when this robot was welcomed

    def receive(self, msg: Message) -> list[Message]:
        """Handle one message from the robot; returns the messages to send back."""
        if self.state is SessionState.CLOSED:
            raise LinkProtocolError("message on a closed session")
        if isinstance(msg, SimRobotLink_pb2.SimRobotHello):
            return self._hello(msg)
        if self.state is SessionState.AWAIT_HELLO or self.robot is None:
            raise LinkProtocolError(f"{msg.DESCRIPTOR.name} before SimRobotHello")
        if isinstance(msg, SimRobotLink_pb2.SimTickAck):
            self.acked_tick = int(msg.tick)
            return []
        if isinstance(msg, SimRobotLink_pb2.SimWorldSnapshotRequest):
            return [self._snapshot(msg)]
        try:
            command = command_from_message(msg)
        except ValueError as exc:  # an enum value out of range
            raise LinkProtocolError(str(exc)) from None
        if command is None:
            raise LinkProtocolError(f"unexpected message {msg.DESCRIPTOR.full_name}")
        self.world.apply(self.robot, command)
        return []

    def _hello(self, msg: SimRobotLink_pb2.SimRobotHello) -> list[Message]:
        if self.state is not SessionState.AWAIT_HELLO:
            raise LinkProtocolError("second SimRobotHello on one link")
        refuse = SimRobotLink_pb2.SimRobotWelcome(accepted=False)
        if int(msg.team_color) not in (0, 1) or msg.robot_number < 1:
            refuse.reason = "team colour must be CYAN or MAGENTA and the robot number >= 1"
            return [refuse]
        name = msg.robot_name if msg.HasField("robot_name") else ""
        try:
            rid = self.world.add_robot(Team(int(msg.team_color)), int(msg.robot_number), name)
        except WorldError as exc:
            refuse.reason = str(exc)
            return [refuse]
        self.robot = rid
        self.team_name = msg.team_name
        self.state = SessionState.ACTIVE
        return [welcome_message(self.world, rid, self.lockstep, self.paced_acks)]

    def _snapshot(self, req: SimRobotLink_pb2.SimWorldSnapshotRequest) -> Message:
        snap = self.world.snapshot()
        png = None
        if req.include_png:
            from physics_sim.render import top_down_png

            lidar = self.world.config.lidar if req.include_lidar_rays else None
            png = top_down_png(snap, lidar=lidar)
        return snapshot_message(snap, png)

    def close(self) -> None:
        """The connection ended: the robot leaves the world."""
        if self.robot is not None and self.state is SessionState.ACTIVE:
            self.world.remove_robot(self.robot)
        self.state = SessionState.CLOSED
