"""The simulated hall: an I/O-free world that the process shell steps, feeds and drains.

Use::

    world = World(SimConfig(seed=7))
    world.on_machine_info(machine_info)         # follow the referee box (poses, lamps, states)
    rid = world.add_robot(Team.CYAN, 1)         # a robot link said hello
    world.apply(rid, Drive(0.5, 0.0, 0.0))      # commands take effect at the next step
    world.step()                                # one fixed physics step (1 / physics_rate_hz)
    for out in world.drain_outputs(): ...       # SensorFrame / CameraFrame / GripResult
    for report in world.drain_refbox_reports(): ...   # -> refbox_messages.to_refbox_message

No wall clock, sockets or threads: the same inputs at the same steps give bit-identical runs
(all noise comes from generators seeded by ``SimConfig.seed`` and the robot's identity, so the
order in which robots connect does not matter; commands are applied robot by robot in id order).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import cast

import numpy as np
import numpy.typing as npt
import pymunk

from field_model import (
    MACHINE_NAMES,
    MachineType,
    Pose2D,
    Side,
    Team,
    start_positions,
    zone_center,
)
from physics_sim.camera_settings import CameraSettingsState
from physics_sim.clock import RateSchedule, SimClock
from physics_sim.commands import (
    CameraSettings,
    CameraShot,
    Drive,
    Grip,
    GripperAction,
    RobotCommand,
)
from physics_sim.config import SimConfig
from physics_sim.frames import (
    CameraFrame,
    GripOutcome,
    GripperState,
    GripResult,
    RobotOutput,
    SensorFrame,
    TagDetection,
)
from physics_sim.geometry import (
    MACHINE_DEPTH,
    MACHINE_HEIGHT,
    MACHINE_WIDTH,
    HallLayout,
    StationPoint,
    default_hall,
    machine_corners,
    to_local,
    to_world,
    wrap_angle,
)
from physics_sim.lidar import BeamPattern, Circles, RayCaster, StaticGeometry
from physics_sim.machines import Instructions, Lamp, LampState, Machine, lamps_off, machine_shape
from physics_sim.robot import Robot, RobotId
from physics_sim.stations import ProductDiscarded, RefboxReport, Station, StationEvent
from physics_sim.tags import TagSensor, TagTable
from physics_sim.workpieces import BaseColor, CapColor, RingColor, Workpiece, WorkpieceFactory
from wireformat.msgs.llsf_msgs import MachineInfo_pb2

WALL_HEIGHT = 0.6


class WorldError(ValueError):
    """The caller misused the world (unknown robot, duplicate robot, bad machine name)."""


@dataclass(slots=True)
class FloorWorkpiece:
    """A workpiece that fell; it stays where it landed until the referee removes it."""

    workpiece: Workpiece
    x: float
    y: float


@dataclass(slots=True)
class _PendingGrip:
    command: Grip
    done_ns: int


@dataclass(slots=True)
class _RobotSlot:
    robot: Robot
    commands: list[RobotCommand] = field(default_factory=list)
    frame: RateSchedule = field(init=False)
    lidar: RateSchedule = field(init=False)
    tags: RateSchedule = field(init=False)
    camera: CameraSettingsState = field(init=False)
    camera_schedule: RateSchedule | None = None
    camera_shots: list[int] = field(default_factory=list)
    lidar_rng: np.random.Generator = field(init=False)
    tag_rng: np.random.Generator = field(init=False)
    grip: _PendingGrip | None = None
    seq: int = 0
    last_scan: npt.NDArray[np.float32] | None = None
    lidar_noise: npt.NDArray[np.float64] | None = None
    lidar_noise_at: int = 0

    def lidar_noise_row(self, sigma: float, beams: int) -> npt.NDArray[np.float64]:
        """The range noise of this robot's next scan (drawn 16 scans at a time)."""
        noise = self.lidar_noise
        if noise is None or self.lidar_noise_at >= noise.shape[0]:
            noise = self.lidar_noise = self.lidar_rng.normal(0.0, sigma, (16, beams))
            self.lidar_noise_at = 0
        row: npt.NDArray[np.float64] = noise[self.lidar_noise_at]
        self.lidar_noise_at += 1
        return row


@dataclass(frozen=True, slots=True)
class RobotSnapshot:
    id: RobotId
    name: str
    pose: Pose2D
    velocity: tuple[float, float, float]
    radius: float
    holding: Workpiece | None
    last_scan: npt.NDArray[np.float32] | None


@dataclass(frozen=True, slots=True)
class MachineSnapshot:
    name: str
    pose: Pose2D
    lamps: dict[Lamp, LampState]
    refbox_state: str
    contents: dict[StationPoint, Workpiece | None]
    in_process: tuple[Workpiece, ...]
    slide_count: int


@dataclass(frozen=True, slots=True)
class WorldSnapshot:
    """Ground truth at one instant, for pictures, debugging and the snapshot message."""

    time_ns: int
    robots: tuple[RobotSnapshot, ...]
    machines: tuple[MachineSnapshot, ...]
    floor: tuple[FloorWorkpiece, ...]
    hall: HallLayout
    blink_hz: float


def _seed(config: SimConfig, *parts: int) -> np.random.Generator:
    return np.random.default_rng([config.seed & 0xFFFFFFFF, *parts])


class World:
    """The hall with its machines, robots, sensors and stations."""

    def __init__(
        self,
        config: SimConfig | None = None,
        placement: Mapping[str, Pose2D] | None = None,
        hall: HallLayout | None = None,
    ) -> None:
        self.config = config or SimConfig()
        self.clock = SimClock(self.config.physics_rate_hz)
        self.hall = hall or default_hall()
        self.placement = dict(placement or {})
        self.space = pymunk.Space()
        self.space.iterations = 10
        for a, b in self.hall.segments:
            wall = pymunk.Segment(self.space.static_body, a, b, 0.0)
            wall.friction = 0.6
            wall.elasticity = 0.05
            self.space.add(wall)
        self.machines: dict[str, Machine] = {}
        self.stations: dict[str, Station] = {}
        self.floor: list[FloorWorkpiece] = []
        self._slots: dict[RobotId, _RobotSlot] = {}
        self._order: list[RobotId] = []
        self._slot_list: list[_RobotSlot] = []
        self._tag_sensor = TagSensor(self.config.tags)
        self._factory = WorkpieceFactory()
        self._outputs: list[RobotOutput] = []
        self._reports: list[RefboxReport] = []
        self._events: list[StationEvent] = []
        lid = self.config.lidar
        self._pattern = BeamPattern(lid.beams, lid.angle_min, lid.angle_increment)
        self._static_dirty = True
        self._caster = RayCaster(StaticGeometry.build([], 0.0, [], 0.0))
        self._tags = TagTable([], [])
        self._machine_order: list[str] = []
        loc = self.config.localisation
        self._loc_sigma = (
            math.hypot(loc.bias_sigma_xy, loc.noise_sigma_xy),
            math.hypot(loc.bias_sigma_yaw, loc.noise_sigma_yaw),
        )
        # No sensor of any robot is due before this time (0: look at every schedule).
        self._next_sense_ns = 0
        self._views: tuple[int, list[object]] | None = None  # camera machine views per step

    # -- time ----------------------------------------------------------------------------------
    @property
    def time_ns(self) -> int:
        return self.clock.time_ns

    @property
    def time(self) -> float:
        return self.clock.time

    # -- machines ------------------------------------------------------------------------------
    def place_machine(self, name: str, pose: Pose2D) -> None:
        """Put (or move) a machine; moving clears what lay on it, as a new game does."""
        if name not in MACHINE_NAMES:
            raise WorldError(f"unknown machine {name!r}")
        old = self.machines.get(name)
        if old is not None:
            if old.pose == pose:
                return
            self.space.remove(old.shape)
        shape = machine_shape(self.space.static_body, pose)
        self.space.add(shape)
        if old is None:
            machine = Machine(name, pose, shape)
            self.machines[name] = machine
            index = MACHINE_NAMES.index(name)
            self.stations[name] = Station(
                machine, self.config.stations, _seed(self.config, 100, index), self._factory
            )
        else:
            old.pose = pose
            old.shape = shape
            for p in old.contents:
                old.contents[p] = None
            station = self.stations[name]
            station.job = station.finished = None
            station.awaiting_retrieval = None
            if old.kind is MachineType.CS:
                station._refill_shelf()
        self._static_dirty = True

    def remove_machine(self, name: str) -> None:
        machine = self.machines.pop(name, None)
        if machine is not None:
            self.space.remove(machine.shape)
            del self.stations[name]
            self._static_dirty = True

    def machine_pose_from_zone(self, name: str, zone: int) -> Pose2D:
        """A 2016 referee box names zones only: use the placement file, else the zone centre
        with yaw 0."""
        if name in self.placement:
            return self.placement[name]
        x, y = zone_center(zone)
        return Pose2D(x, y, 0.0)

    def on_machine_info(self, info: MachineInfo_pb2.MachineInfo, late_steps: int = 0) -> None:
        """Follow a ``llsf_msgs.MachineInfo``: poses (or zones), lamps, states, instructions.
        ``late_steps``: how many physics steps ago the referee box sent it, if known; state
        changes then take effect on the stations' processing as of that time."""
        for m in info.machines:
            self._follow_machine(m, late_steps)

    def _follow_machine(self, msg: MachineInfo_pb2.Machine, late_steps: int) -> None:
        name = msg.name
        if name not in MACHINE_NAMES:
            return
        if msg.HasField("pose"):
            p = msg.pose
            self.place_machine(name, Pose2D(float(p.x), float(p.y), float(p.ori)))
        elif msg.HasField("zone") and int(msg.zone) != 0:
            self.place_machine(name, self.machine_pose_from_zone(name, int(msg.zone)))
        machine = self.machines.get(name)
        if machine is None:
            return
        lamps = lamps_off()
        for spec in msg.lights:
            lamps[Lamp(int(spec.color))] = LampState(int(spec.state))
        machine.lamps = lamps
        ins = Instructions()
        if msg.HasField("instruction_bs"):
            ins.bs_side = Side(int(msg.instruction_bs.side))
            ins.bs_color = BaseColor(int(msg.instruction_bs.color))
        if msg.HasField("instruction_rs"):
            ins.rs_ring = RingColor(int(msg.instruction_rs.ring_color))
        if msg.HasField("instruction_cs"):
            ins.cs_retrieve = int(msg.instruction_cs.operation) == 1  # RETRIEVE_CAP
        if msg.HasField("instruction_ds"):
            ins.ds_gate = int(msg.instruction_ds.gate)
        machine.instructions = ins
        if msg.HasField("loaded_with") and machine.kind is MachineType.RS:
            # Bases the ring station used up leave the slide.
            machine.slide_count = min(machine.slide_count, int(msg.loaded_with))
        state = msg.state if msg.HasField("state") else ""
        previous = machine.refbox_state
        machine.refbox_state = state
        if state != previous:
            station = self.stations[name]
            self._station_events(
                station.on_refbox_state(previous, state, late_steps, self.clock.dt)
            )

    def set_lamps(self, name: str, lamps: Mapping[Lamp, LampState]) -> None:
        """Set a machine's lamps directly (tests, or running without a referee box)."""
        machine = self._machine(name)
        machine.lamps = {lamp: lamps.get(lamp, LampState.OFF) for lamp in Lamp}

    def _machine(self, name: str) -> Machine:
        try:
            return self.machines[name]
        except KeyError:
            raise WorldError(f"machine {name!r} is not placed") from None

    def _station_events(self, events: list[StationEvent]) -> None:
        for e in events:
            if isinstance(e, ProductDiscarded):
                self._events.append(e)
            else:
                self._reports.append(e)
                self._events.append(e)

    def _rebuild_static(self) -> None:
        self._machine_order = sorted(self.machines)
        faces: list[tuple[tuple[tuple[float, float], tuple[float, float]], int]] = []
        tags = []
        owners = []
        for i, name in enumerate(self._machine_order):
            m = self.machines[name]
            c = machine_corners(m.pose)
            faces += [((c[k], c[(k + 1) % 4]), i) for k in range(4)]
            for t in m.tags():
                tags.append(t)
                owners.append(i)
        walls = list(self.hall.segments)
        self._caster = RayCaster(StaticGeometry.build(walls, WALL_HEIGHT, faces, MACHINE_HEIGHT))
        self._tags = TagTable(tags, owners)
        self._static_dirty = False

    # -- robots --------------------------------------------------------------------------------
    def add_robot(
        self, team: Team, number: int, name: str = "", pose: Pose2D | None = None
    ) -> RobotId:
        """Spawn a robot (at its team's start spot by default); its sensors start now."""
        rid = RobotId(Team(team), int(number))
        if rid in self._slots:
            raise WorldError(f"robot {rid} is already in the world")
        if number < 1:
            raise WorldError("robot numbers start at 1")
        if pose is None:
            pose = self._start_pose(rid)
        t, n = int(rid.team), rid.number
        robot = Robot(self.space, rid, pose, self.config, _seed(self.config, 1, t, n), name)
        slot = _RobotSlot(robot)
        now = self.time_ns
        cfg = self.config
        slot.frame = RateSchedule(cfg.frame_rate_hz, now)
        slot.lidar = RateSchedule(cfg.lidar.rate_hz, now)
        slot.tags = RateSchedule(cfg.tags.rate_hz, now)
        slot.camera = CameraSettingsState.from_config(cfg.camera)
        if slot.camera.enabled:
            slot.camera_schedule = RateSchedule(slot.camera.rate_hz, now)
        slot.lidar_rng = _seed(cfg, 2, t, n)
        slot.tag_rng = _seed(cfg, 3, t, n)
        slot.camera.rng = _seed(cfg, 4, t, n)
        robot.last_command_time = self.time
        self._slots[rid] = slot
        self._reorder()
        self._next_sense_ns = 0
        return rid

    def _reorder(self) -> None:
        self._order = sorted(self._slots)
        self._slot_list = [self._slots[rid] for rid in self._order]

    def _start_pose(self, rid: RobotId) -> Pose2D:
        spots = start_positions(rid.team)
        base = spots[(rid.number - 1) % len(spots)]
        # Numbers beyond three get spots further into the field, clear of the others.
        row = (rid.number - 1) // len(spots)
        return Pose2D(base.x, base.y + 0.8 * row, base.yaw)

    def remove_robot(self, rid: RobotId) -> None:
        """A robot's link closed: the robot leaves; what it held falls to the floor."""
        slot = self._slots.pop(rid, None)
        if slot is None:
            return
        r = slot.robot
        if r.holding is not None:
            gx, gy = r.gripper_point()
            self.floor.append(FloorWorkpiece(r.holding, gx, gy))
            r.holding = None
        r.remove()
        self._reorder()
        self._next_sense_ns = 0

    def robots(self) -> list[RobotId]:
        return list(self._order)

    def robot(self, rid: RobotId) -> Robot:
        return self._slot(rid).robot

    def _slot(self, rid: RobotId) -> _RobotSlot:
        try:
            return self._slots[rid]
        except KeyError:
            raise WorldError(f"no robot {rid} in the world") from None

    def apply(self, rid: RobotId, command: RobotCommand) -> None:
        """Queue a robot command; it takes effect at the start of the next step."""
        self._slot(rid).commands.append(command)

    # -- stepping ------------------------------------------------------------------------------
    def step(self) -> None:
        """Advance the world by one physics step."""
        if self._static_dirty:
            self._rebuild_static()
        dt = self.clock.dt
        now_ns = self.time_ns
        now = now_ns / 1e9
        for slot in self._slot_list:
            if slot.commands:
                cmds, slot.commands = slot.commands, []
                for cmd in cmds:
                    self._execute(slot, cmd, now_ns)
            slot.robot.before_step(dt, now)
        self.space.step(dt)
        now_ns = self.clock.advance()
        for slot in self._slot_list:
            if slot.grip is not None and slot.grip.done_ns <= now_ns:
                self._finish_grip(slot, slot.grip.command, now_ns)
        for name in self._machine_order:
            self._station_events(self.stations[name].advance(dt))
        if now_ns >= self._next_sense_ns:
            self._sense(now_ns)

    def run(self, seconds: float) -> None:
        """Step for ``seconds`` of simulated time (convenience for tests and tools)."""
        for _ in range(self.clock.steps_for(seconds)):
            self.step()

    def _execute(self, slot: _RobotSlot, cmd: RobotCommand, now_ns: int) -> None:
        robot = slot.robot
        if isinstance(cmd, Drive):
            robot.command_velocity(cmd.vx, cmd.vy, cmd.omega, now_ns / 1e9)
        elif isinstance(cmd, Grip):
            self._start_grip(slot, cmd, now_ns)
        elif isinstance(cmd, CameraSettings):
            cam = slot.camera.update(cmd)
            slot.camera = cam
            slot.camera_schedule = RateSchedule(cam.rate_hz, now_ns) if cam.enabled else None
            self._next_sense_ns = 0
        elif isinstance(cmd, CameraShot):
            slot.camera_shots.append(cmd.seq)
            self._next_sense_ns = 0

    # -- gripper -------------------------------------------------------------------------------
    def _start_grip(self, slot: _RobotSlot, cmd: Grip, now_ns: int) -> None:
        robot = slot.robot
        if slot.grip is not None:
            self._grip_result(slot, cmd.seq, GripOutcome.BUSY, False, now_ns)
            return
        done = now_ns + round(self.config.gripper.action_time * 1e9)
        slot.grip = _PendingGrip(cmd, done)
        robot.gripper_busy_until = done / 1e9

    def _grip_result(
        self, slot: _RobotSlot, seq: int, outcome: GripOutcome, fell: bool, now_ns: int
    ) -> None:
        holding = slot.robot.holding
        self._outputs.append(
            GripResult(slot.robot.id, now_ns, seq, outcome, fell, _copy_wp(holding))
        )

    def _target(self, robot: Robot, cmd: Grip) -> tuple[Machine, StationPoint] | None:
        point = cmd.point
        if point is None:
            return None
        if cmd.machine is not None:
            m = self.machines.get(cmd.machine)
            if m is None or point not in m.points:
                return None
            return m, point
        gx, gy = robot.gripper_point()
        best: tuple[float, Machine] | None = None
        for name in sorted(self.machines):
            m = self.machines[name]
            if point in m.points:
                px, py, _ = m.point_pose(point)
                d = math.hypot(px - gx, py - gy)
                if best is None or d < best[0]:
                    best = (d, m)
        return (best[1], point) if best is not None else None

    def _finish_grip(self, slot: _RobotSlot, cmd: Grip, now_ns: int) -> None:
        slot.grip = None
        robot = slot.robot
        robot.gripper_busy_until = None
        cfg = self.config.gripper
        gx, gy = robot.gripper_point()
        if cmd.action is GripperAction.RELEASE:
            fell = robot.holding is not None
            if robot.holding is not None:
                self._drop(robot.holding, gx, gy, None)
                robot.holding = None
            self._grip_result(slot, cmd.seq, GripOutcome.SUCCEEDED, fell, now_ns)
            return
        if cmd.action is GripperAction.PICK and robot.holding is not None:
            self._grip_result(slot, cmd.seq, GripOutcome.ALREADY_HOLDING, False, now_ns)
            return
        if cmd.action is GripperAction.PLACE and robot.holding is None:
            self._grip_result(slot, cmd.seq, GripOutcome.NOT_HOLDING, False, now_ns)
            return
        target = self._target(robot, cmd)
        if target is None:
            self._grip_result(slot, cmd.seq, GripOutcome.NO_SUCH_POINT, False, now_ns)
            return
        machine, point = target
        station = self.stations[machine.name]
        px, py, face = machine.point_pose(point)
        dist = math.hypot(px - gx, py - gy)
        # The robot must face the machine: its heading opposite to the face's outward normal.
        yaw_err = abs(wrap_angle(robot.pose.yaw - (face + math.pi)))
        within = dist <= cfg.tolerance and yaw_err <= cfg.yaw_tolerance
        if cmd.action is GripperAction.PICK:
            wp = machine.contents.get(point)
            if within and wp is not None:
                machine.contents[point] = None
                robot.holding = wp
                self._station_events(station.on_picked(point))
                self._grip_result(slot, cmd.seq, GripOutcome.SUCCEEDED, False, now_ns)
            elif within:
                self._grip_result(slot, cmd.seq, GripOutcome.NOTHING_THERE, False, now_ns)
            else:
                fell = wp is not None and dist <= cfg.knock_radius
                if fell and wp is not None:
                    # Fingers closing next to the workpiece push it off the conveyor's end.
                    machine.contents[point] = None
                    self._drop(wp, px, py, machine)
                    self._station_events(station.on_picked(point))
                self._grip_result(slot, cmd.seq, GripOutcome.OUT_OF_TOLERANCE, fell, now_ns)
            return
        wp = robot.holding
        assert wp is not None
        if not within:
            # The gripper opens where it is; without a conveyor below, the workpiece falls.
            robot.holding = None
            self._drop(wp, gx, gy, machine)
            self._grip_result(slot, cmd.seq, GripOutcome.OUT_OF_TOLERANCE, True, now_ns)
            return
        if point is StationPoint.RING_SLIDE:
            robot.holding = None  # the base rolls down the slide into the station
            self._station_events(station.on_placed(point))
            self._grip_result(slot, cmd.seq, GripOutcome.SUCCEEDED, False, now_ns)
            return
        if machine.contents.get(point) is not None:
            self._grip_result(slot, cmd.seq, GripOutcome.POINT_OCCUPIED, False, now_ns)
            return
        robot.holding = None
        machine.contents[point] = wp
        self._station_events(station.on_placed(point))
        self._grip_result(slot, cmd.seq, GripOutcome.SUCCEEDED, False, now_ns)

    def _drop(self, wp: Workpiece, x: float, y: float, machine: Machine | None) -> None:
        if machine is not None:
            lx, ly = to_local(machine.pose, x, y)
            hx, hy = MACHINE_DEPTH / 2, MACHINE_WIDTH / 2
            if abs(lx) < hx + 0.03 and abs(ly) < hy:
                # It lands on the floor beside the face it fell from, not inside the machine.
                lx = math.copysign(hx + 0.04, lx if lx != 0 else 1.0)
                x, y = to_world(machine.pose, lx, ly)
        self.floor.append(FloorWorkpiece(wp, x, y))

    # -- sensors -------------------------------------------------------------------------------
    def _circles(self) -> Circles:
        n = len(self._slot_list)
        centers = np.empty((n, 2))
        for i, slot in enumerate(self._slot_list):
            p = slot.robot.body.position
            centers[i, 0] = p.x
            centers[i, 1] = p.y
        r = self.config.body
        return Circles(centers, np.full(n, r.radius), np.full(n, r.height))

    def _sense(self, now_ns: int) -> None:
        if not self._slot_list:
            return
        scanning: list[int] = []
        framing: list[int] = []
        tagging: list[int] = []
        for i, slot in enumerate(self._slot_list):
            scan = slot.lidar.due(now_ns)
            tags = slot.tags.due(now_ns)
            if slot.frame.due(now_ns) or scan or tags:
                framing.append(i)
            if scan:
                scanning.append(i)
            if tags:
                tagging.append(i)
        circles = self._circles() if scanning or tagging else None
        scans: dict[int, npt.NDArray[np.float32]] = {}
        if scanning and circles is not None:
            scans = self._scan(scanning, circles)
        detections: dict[int, tuple[TagDetection, ...]] = {}
        if tagging and circles is not None:
            robots = [
                (self._slot_list[i].robot.pose, self._slot_list[i].tag_rng, i) for i in tagging
            ]
            found = self._tag_sensor.detect(robots, self._tags, self._caster, circles)
            detections = dict(zip(tagging, found, strict=True))
        for i in framing:
            self._emit_frame(self._slot_list[i], now_ns, scans.get(i), detections.get(i))
        for slot in self._slot_list:
            streamed = slot.camera_schedule is not None and slot.camera_schedule.due(now_ns)
            if streamed or slot.camera_shots:
                self._emit_images(slot, now_ns, streamed)
        self._next_sense_ns = min(
            min(s.frame.next_ns, s.lidar.next_ns, s.tags.next_ns)
            if s.camera_schedule is None
            else min(s.frame.next_ns, s.lidar.next_ns, s.tags.next_ns, s.camera_schedule.next_ns)
            for s in self._slot_list
        )

    def _scan(self, indices: list[int], circles: Circles) -> dict[int, npt.NDArray[np.float32]]:
        lid = self.config.lidar
        origins = circles.centers[indices]
        headings = np.array([self._slot_list[i].robot.body.angle for i in indices])
        true = self._caster.scan(
            origins,
            headings,
            self._pattern,
            circles,
            np.asarray(indices, dtype=np.int64),
            lid.range_max,
        )
        # Each robot's own generator, drawn in blocks of scans; one array op for all robots.
        true += np.stack(
            [self._slot_list[i].lidar_noise_row(lid.noise_sigma, lid.beams) for i in indices]
        )
        true[(true < lid.range_min) | (true > lid.range_max)] = np.inf
        scans = true.astype(np.float32)
        out: dict[int, npt.NDArray[np.float32]] = {}
        for row, i in enumerate(indices):
            scan = scans[row]
            self._slot_list[i].last_scan = scan
            out[i] = scan
        return out

    def _emit_frame(
        self,
        slot: _RobotSlot,
        now_ns: int,
        scan: npt.NDArray[np.float32] | None,
        tags: tuple[TagDetection, ...] | None,
    ) -> None:
        robot = slot.robot
        if slot.grip is not None:
            state = GripperState.BUSY
        elif robot.holding is not None:
            state = GripperState.HOLDING
        else:
            state = GripperState.OPEN
        slot.seq += 1
        self._outputs.append(
            SensorFrame(
                robot=robot.id,
                time_ns=now_ns,
                seq=slot.seq,
                odometry=robot.read_odometry(),
                localisation=robot.read_localisation(now_ns / 1e9),
                loc_sigma_xy=self._loc_sigma[0],
                loc_sigma_yaw=self._loc_sigma[1],
                ranges=scan,
                tags=tags,
                gripper=state,
                holding=_copy_wp(robot.holding),
                in_contact=robot.in_contact(),
            )
        )

    def _emit_images(self, slot: _RobotSlot, now_ns: int, streamed: bool) -> None:
        from physics_sim.camera import MachineView, RobotView  # OpenCV only when images are used

        renderer = slot.camera.renderer()
        # All cameras of a step see the same machines: build their views once per step.
        if self._views is None or self._views[0] != now_ns:
            views = [MachineView(m.pose, m.lamps, m.team) for _, m in sorted(self.machines.items())]
            self._views = (now_ns, list(views))
        machines = cast(list[MachineView], self._views[1])
        me = slot.robot
        others = [
            RobotView(p.x, p.y, r.radius, r.height)
            for s in self._slot_list
            if (r := s.robot) is not me
            for p in (r.body.position,)
        ]
        image = renderer.render(
            me.pose,
            machines,
            others,
            now_ns / 1e9,
            me.body.angular_velocity,
            self.config.blink_hz,
        )
        cam = slot.camera
        if streamed:
            self._outputs.append(
                CameraFrame(me.id, now_ns, image, cam.jpeg, cam.jpeg_quality, None)
            )
        for seq in slot.camera_shots:
            self._outputs.append(CameraFrame(me.id, now_ns, image, cam.jpeg, cam.jpeg_quality, seq))
        slot.camera_shots = []

    # -- draining ------------------------------------------------------------------------------
    def drain_outputs(self) -> list[RobotOutput]:
        """Everything produced for robots since the last call, in production order."""
        out, self._outputs = self._outputs, []
        return out

    def drain_refbox_reports(self) -> list[RefboxReport]:
        """Machine events for the referee box since the last call (see refbox_messages)."""
        out, self._reports = self._reports, []
        return out

    def drain_events(self) -> list[StationEvent]:
        """All station events (also those the referee box is not told about), for logs."""
        out, self._events = self._events, []
        return out

    # -- ground truth --------------------------------------------------------------------------
    def snapshot(self) -> WorldSnapshot:
        robots = tuple(
            RobotSnapshot(
                rid,
                s.robot.name,
                s.robot.pose,
                s.robot.velocity,
                s.robot.radius,
                _copy_wp(s.robot.holding),
                s.last_scan,
            )
            for rid in self._order
            for s in (self._slots[rid],)
        )
        machines = tuple(
            MachineSnapshot(
                m.name,
                m.pose,
                dict(m.lamps),
                m.refbox_state,
                {p: _copy_wp(w) for p, w in m.contents.items()},
                tuple(_copy(w) for w in self.stations[m.name].in_process()),
                m.slide_count,
            )
            for _, m in sorted(self.machines.items())
        )
        floor = tuple(FloorWorkpiece(_copy(f.workpiece), f.x, f.y) for f in self.floor)
        return WorldSnapshot(self.time_ns, robots, machines, floor, self.hall, self.config.blink_hz)

    def put_workpiece(self, machine: str, point: StationPoint, wp: Workpiece) -> None:
        """Place a workpiece directly (tests and scenario setup); no events are raised."""
        m = self._machine(machine)
        if point not in m.contents:
            raise WorldError(f"{machine} has no point {point.name}")
        m.contents[point] = wp

    def new_workpiece(
        self, base: BaseColor, rings: list[RingColor] | None = None, cap: CapColor | None = None
    ) -> Workpiece:
        """A workpiece with a world-unique id (for scenario setup)."""
        return self._factory.make(base, rings, cap)


def _copy_wp(wp: Workpiece | None) -> Workpiece | None:
    return _copy(wp) if wp is not None else None


def _copy(wp: Workpiece) -> Workpiece:
    return replace(wp, rings=list(wp.rings))
