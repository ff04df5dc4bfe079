"""What the world hands out per robot: sensor frames, camera images, gripper results."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from field_model import Pose2D
from physics_sim.robot import OdometryReading, RobotId
from physics_sim.workpieces import Workpiece
from wireformat.gripper import GripOutcome as GripOutcome


class GripperState(enum.IntEnum):
    """Values equal ``rcll_sim.SimGripperState``."""

    OPEN = 1
    HOLDING = 2
    BUSY = 3


@dataclass(frozen=True, slots=True)
class TagDetection:
    """A marker seen by the robot: id and its pose in the robot frame (yaw = tag normal)."""

    tag_id: int
    x: float
    y: float
    yaw: float
    z: float


@dataclass(frozen=True, slots=True)
class SensorFrame:
    """One robot's periodic frame; ``ranges``/``tags`` are None when that sensor did not fire."""

    robot: RobotId
    time_ns: int
    seq: int
    odometry: OdometryReading
    localisation: Pose2D
    loc_sigma_xy: float
    loc_sigma_yaw: float
    ranges: npt.NDArray[np.float32] | None
    tags: tuple[TagDetection, ...] | None
    gripper: GripperState
    holding: Workpiece | None
    in_contact: bool


@dataclass(frozen=True, slots=True)
class CameraFrame:
    """A rendered colour image (BGR, height x width x 3) and how to encode it."""

    robot: RobotId
    time_ns: int
    image: npt.NDArray[np.uint8]
    jpeg: bool
    jpeg_quality: int
    request_seq: int | None = None


@dataclass(frozen=True, slots=True)
class GripResult:
    robot: RobotId
    time_ns: int
    seq: int
    outcome: GripOutcome
    workpiece_fell: bool
    holding: Workpiece | None


RobotOutput = SensorFrame | CameraFrame | GripResult
