"""The physics simulator of the RCLL hall (replaces the thesis's Gazebo), I/O-free core.

A pymunk world of the 2016 field with machines placed where the referee box says, Robotino-like
omni-drive robots, lidar, odometry and localisation noise, a gripper and workpieces, machine
lamps, a camera that renders signal towers, a marker-tag sensor, and station processes that
report to the referee box as the 2016 Gazebo simulation did. The asyncio shell around it owns
sockets and wall time; see :mod:`physics_sim.world` (the world) and :mod:`physics_sim.hub`
(sessions, clock modes, lockstep). OpenCV is imported only by the camera and the picture.
"""

from physics_sim.commands import CameraSettings, CameraShot, Drive, Grip, GripperAction
from physics_sim.config import SimConfig
from physics_sim.frames import CameraFrame, GripOutcome, GripResult, SensorFrame, TagDetection
from physics_sim.geometry import StationPoint
from physics_sim.hub import ClockMode, HubConfig, SimulationHub
from physics_sim.link import LinkProtocolError, RobotSession
from physics_sim.machines import Lamp, LampState
from physics_sim.placement import load_placement
from physics_sim.refbox_messages import sim_time_sync, to_refbox_message
from physics_sim.robot import RobotId
from physics_sim.stations import DeliveryReport, MachineStateReport, MpsEvent, SlideBaseReport
from physics_sim.workpieces import BaseColor, CapColor, RingColor, Workpiece
from physics_sim.world import World, WorldError, WorldSnapshot

__all__ = [
    "BaseColor",
    "CameraFrame",
    "CameraSettings",
    "CameraShot",
    "CapColor",
    "ClockMode",
    "DeliveryReport",
    "Drive",
    "Grip",
    "GripOutcome",
    "GripResult",
    "GripperAction",
    "HubConfig",
    "Lamp",
    "LampState",
    "LinkProtocolError",
    "MachineStateReport",
    "MpsEvent",
    "RingColor",
    "RobotId",
    "RobotSession",
    "SensorFrame",
    "SimConfig",
    "SimulationHub",
    "SlideBaseReport",
    "StationPoint",
    "TagDetection",
    "Workpiece",
    "World",
    "WorldError",
    "WorldSnapshot",
    "load_placement",
    "sim_time_sync",
    "to_refbox_message",
]
