"""Robot-link messages (``rcll_sim``, docs/robot-link.md) <-> the low level's own terms. No I/O."""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass

from field_model import Pose2D
from robot_agent.skills.gripper import GripCommand, GripOutcome, GripResult
from robot_agent.skills.machine_map import TagSighting
from robot_agent.skills.motion import Velocity
from robot_agent.skills.scan import LaserScan
from robot_agent.vocabulary import GripAction
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as link
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as sensors
from wireformat.timestamps import seconds


@dataclass(frozen=True, slots=True)
class LidarGeometry:
    """The scanner's fixed geometry from ``SimRobotWelcome``."""

    angle_min: float
    increment: float
    range_min: float
    range_max: float

    @staticmethod
    def of(welcome: link.SimRobotWelcome) -> LidarGeometry:
        return LidarGeometry(
            welcome.lidar_angle_min,
            welcome.lidar_angle_increment,
            welcome.lidar_range_min,
            welcome.lidar_range_max,
        )


@dataclass(frozen=True, slots=True)
class Perception:
    """One sensor frame as ``LowLevel.perceive`` takes it."""

    time: float
    pose: Pose2D
    scan: LaserScan | None
    tags: list[TagSighting] | None
    holding: Hashable


def perception_of(frame: sensors.SimSensorFrame, lidar: LidarGeometry) -> Perception:
    """The low level's view of a ``SimSensorFrame`` (localisation, scan, tags, holding)."""
    loc = frame.localisation
    scan = None
    if frame.has_scan and frame.ranges_f32le:
        scan = LaserScan.from_bytes(
            frame.ranges_f32le, lidar.angle_min, lidar.increment, lidar.range_min, lidar.range_max
        )
    tags = None
    if frame.has_tags:
        tags = [TagSighting(t.tag_id, t.x, t.y, t.yaw) for t in frame.tags]
    holding = frame.holding.id if frame.HasField("holding") else None
    return Perception(seconds(frame.sim_time), Pose2D(loc.x, loc.y, loc.yaw), scan, tags, holding)


def grip_result_of(msg: link.SimGripperResult) -> GripResult:
    """A ``SimGripperResult`` as the gripper skill takes it (unknown outcomes: NO_SUCH_POINT)."""
    try:
        outcome = GripOutcome(int(msg.outcome))
    except ValueError:
        outcome = GripOutcome.NO_SUCH_POINT
    holding = msg.holding.id if msg.HasField("holding") else None
    return GripResult(msg.seq, outcome, msg.workpiece_fell, holding)


def drive_message(v: Velocity) -> link.SimDriveCommand:
    return link.SimDriveCommand(vx=v.vx, vy=v.vy, omega=v.omega)


def grip_message(g: GripCommand) -> link.SimGripperCommand:
    action = (
        link.SimGripperCommand.PICK if g.action is GripAction.PICK else link.SimGripperCommand.PLACE
    )
    return link.SimGripperCommand(seq=g.seq, action=action, point=int(g.point), machine=g.machine)  # type: ignore[arg-type]


def camera_message(rate_hz: float | None) -> link.SimCameraConfig:
    """Stream the camera at ``rate_hz`` (None: stop streaming)."""
    if rate_hz is None:
        return link.SimCameraConfig(enabled=False)
    return link.SimCameraConfig(enabled=True, rate_hz=rate_hz)
