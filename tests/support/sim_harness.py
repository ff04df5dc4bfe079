"""Shared helpers of the physics_sim tests: F16 machine placement, MachineInfo builders."""

from __future__ import annotations

import math

from field_model import Pose2D, Team, zone_center
from physics_sim import SimConfig, World
from physics_sim.config import StationConfig, StationTimes
from wireformat.msgs.llsf_msgs import MachineInfo_pb2

# Zones of fixture F16 (rules-2016.md 8.0).
F16_ZONES = {
    "C-BS": 9, "C-DS": 4, "C-RS1": 3, "C-RS2": 22, "C-CS1": 24, "C-CS2": 2,
    "M-BS": 21, "M-DS": 16, "M-RS1": 15, "M-RS2": 10, "M-CS1": 12, "M-CS2": 14,
}  # fmt: skip

FAST_STATIONS = StationConfig(
    times=StationTimes(bs=(1.0, 1.0), rs=(2.0, 2.0), cs=(2.0, 2.0), ds=(2.0, 2.0))
)


def f16_poses() -> dict[str, Pose2D]:
    return {n: Pose2D(*zone_center(z), 0.0) for n, z in F16_ZONES.items()}


def make_world(config: SimConfig | None = None, poses: dict[str, Pose2D] | None = None) -> World:
    world = World(config or SimConfig(stations=FAST_STATIONS))
    for name, pose in (poses or f16_poses()).items():
        world.place_machine(name, pose)
    return world


def machine_msg(
    name: str,
    state: str = "",
    lights: dict[int, int] | None = None,
    pose: Pose2D | None = None,
    zone: int | None = None,
) -> MachineInfo_pb2.Machine:
    m = MachineInfo_pb2.Machine(name=name)
    if state:
        m.state = state
    for color, st in (lights or {}).items():
        m.lights.add(color=color, state=st)  # type: ignore[arg-type]
    if pose is not None:
        m.pose.x, m.pose.y, m.pose.ori = pose.x, pose.y, pose.yaw
        m.pose.timestamp.sec = 0
        m.pose.timestamp.nsec = 0
    if zone is not None:
        m.zone = zone  # type: ignore[assignment]
    m.team_color = int(Team.CYAN if name.startswith("C-") else Team.MAGENTA)  # type: ignore[assignment]
    return m


def info(*machines: MachineInfo_pb2.Machine) -> MachineInfo_pb2.MachineInfo:
    msg = MachineInfo_pb2.MachineInfo()
    msg.machines.extend(machines)
    return msg


def pose_in_front(world: World, machine: str, point: int, back: float = 0.0) -> Pose2D:
    """The robot pose that puts the gripper exactly on a station point (``back`` metres off)."""
    from physics_sim.geometry import StationPoint

    m = world.machines[machine]
    px, py, face = m.point_pose(StationPoint(point))
    reach = world.config.gripper.reach + back
    return Pose2D(px + reach * math.cos(face), py + reach * math.sin(face), face + math.pi)
