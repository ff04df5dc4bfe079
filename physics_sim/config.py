"""Typed settings of the simulator core: robot body and drive, sensors, gripper, stations.

Plain frozen dataclasses with defaults that describe a Robotino 3 with the project's sensor
set and the 2016 MPS; the process shell may wrap them in pydantic settings. All times are
simulated seconds, all lengths metres, all angles radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from field_model.products import SHELF_CAP_COLORS
from physics_sim.workpieces import CapColor


@dataclass(frozen=True, slots=True)
class DriveConfig:
    """Omni-drive limits. Motion is force-limited (pymunk joints), so pushing is physical."""

    max_speed: float = 1.0  # m/s, norm of (vx, vy)
    max_omega: float = 2.0  # rad/s
    max_accel: float = 1.2  # m/s^2, norm of the set-point change
    max_alpha: float = 4.0  # rad/s^2
    max_force: float = 150.0  # N the wheels can exert before they slip
    max_torque: float = 40.0  # N m
    command_timeout: float | None = 1.0  # stop when no drive command came for this long


@dataclass(frozen=True, slots=True)
class RobotBodyConfig:
    """A Robotino 3 with the team's top construction."""

    radius: float = 0.23
    mass: float = 22.0
    height: float = 0.95  # for camera occlusion and the picture
    friction: float = 0.6
    elasticity: float = 0.05


@dataclass(frozen=True, slots=True)
class OdometryConfig:
    """Wheel odometry: per-robot systematic scale errors plus noise growing with distance."""

    scale_error_sigma: float = 0.01  # drawn once per robot: wheel radius / calibration error
    yaw_scale_error_sigma: float = 0.02
    noise_per_metre: float = 0.01  # sigma of the translation error per sqrt(metre) driven
    yaw_noise_per_radian: float = 0.02  # sigma of the rotation error per sqrt(radian) turned


@dataclass(frozen=True, slots=True)
class LocalisationConfig:
    """The AMCL stand-in: truth plus a slowly wandering bias and white noise."""

    bias_sigma_xy: float = 0.03
    bias_sigma_yaw: float = 0.015
    bias_time_constant: float = 5.0  # s; the bias decorrelates this slowly
    noise_sigma_xy: float = 0.01
    noise_sigma_yaw: float = 0.005


@dataclass(frozen=True, slots=True)
class LidarConfig:
    """A planar scanner at the robot centre; beam i at angle_min + i * increment."""

    beams: int = 360
    fov: float = 2 * math.pi
    range_min: float = 0.05
    range_max: float = 5.6
    rate_hz: float = 10.0
    noise_sigma: float = 0.01
    mount_height: float = 0.3  # what the plane sees: walls, machine bodies and robots

    @property
    def angle_min(self) -> float:
        return -self.fov / 2 if self.fov < 2 * math.pi else -math.pi

    @property
    def angle_increment(self) -> float:
        full = self.fov >= 2 * math.pi - 1e-9
        return self.fov / self.beams if full else self.fov / max(self.beams - 1, 1)


@dataclass(frozen=True, slots=True)
class CameraConfig:
    """The front colour camera that looks at signal towers (pinhole model)."""

    enabled: bool = False
    rate_hz: float = 2.0
    width: int = 160
    height: int = 120
    hfov: float = math.radians(70.0)
    mount_x: float = 0.18  # ahead of the robot centre
    mount_height: float = 0.85
    pitch: float = math.radians(15.0)  # tilted up towards the towers
    exposure_sigma: float = 0.12  # log-normal gain variation per image
    noise_sigma: float = 4.0  # grey levels
    blur_sigma: float = 0.6  # pixels of defocus
    motion_blur_exposure: float = 0.02  # s; turning smears the image over this time
    jpeg: bool = True  # encoding of streamed images (PNG otherwise)
    jpeg_quality: int = 85


@dataclass(frozen=True, slots=True)
class TagSensorConfig:
    """Marker detection on the front camera: range and angle limits, noise growth."""

    rate_hz: float = 10.0
    hfov: float = math.radians(70.0)
    max_range: float = 3.0
    max_view_angle: float = math.radians(65.0)  # between tag normal and view ray
    mount_x: float = 0.18
    height: float = 0.54  # tag centre above the floor
    sigma_xy_base: float = 0.005
    sigma_xy_per_metre: float = 0.02
    sigma_yaw_base: float = 0.01
    sigma_yaw_per_metre: float = 0.04
    angle_noise_gain: float = 2.0  # sigma multiplier at 90 degrees viewing angle


@dataclass(frozen=True, slots=True)
class GripperConfig:
    """Where the gripper acts and how precisely a robot must stand."""

    reach: float = 0.28  # gripper point ahead of the robot centre
    tolerance: float = 0.025  # metres between gripper point and station point
    yaw_tolerance: float = math.radians(6.0)  # robot heading against the face normal
    knock_radius: float = 0.06  # a miss within this knocks the workpiece off
    action_time: float = 1.5  # s from command to result


@dataclass(frozen=True, slots=True)
class StationTimes:
    """Physical processing durations (uniform ranges, rulebook 2016 by default)."""

    bs: tuple[float, float] = (3.0, 5.0)  # "minimum physical time"
    rs: tuple[float, float] = (40.0, 60.0)
    cs: tuple[float, float] = (15.0, 25.0)
    ds: tuple[float, float] = (20.0, 40.0)


@dataclass(frozen=True, slots=True)
class StationConfig:
    """Station behaviour that the referee box does not model."""

    times: StationTimes = field(default_factory=StationTimes)
    cs1_cap: CapColor = SHELF_CAP_COLORS["CS1"]
    cs2_cap: CapColor = SHELF_CAP_COLORS["CS2"]
    shelf_slots: int = 3
    # A real MPS reports any workpiece at its input; the 2016 simulation only a prepared one.
    report_unprepared_input: bool = False


@dataclass(frozen=True, slots=True)
class SimConfig:
    """Everything the world needs; defaults run a 2016 match."""

    physics_rate_hz: int = 60
    seed: int = 0
    frame_rate_hz: float = 20.0  # odometry / localisation frames
    drive: DriveConfig = field(default_factory=DriveConfig)
    body: RobotBodyConfig = field(default_factory=RobotBodyConfig)
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    localisation: LocalisationConfig = field(default_factory=LocalisationConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    tags: TagSensorConfig = field(default_factory=TagSensorConfig)
    gripper: GripperConfig = field(default_factory=GripperConfig)
    stations: StationConfig = field(default_factory=StationConfig)
    blink_hz: float = 2.0
