"""An example robot client for the RCLL simulation environment: copy it and make it yours.

One robot, two links, using only ``wireformat``:

* the simulator's robot link (TCP, package ``rcll_sim``, see docs/robot-link.md): a hello that
  names team and robot, then sensor frames (odometry, localisation, lidar, tags, gripper) and
  camera images up, drive / gripper / camera commands down; in lockstep mode every ``SimTick``
  is answered with ``SimTickAck`` once this tick's commands are out, and paced with a lead bound
  (``welcome.paced_acks``) once the scripts the data before it woke have acted;
* the referee box's channels (UDP, ``llsf_msgs``): the public channel for GameState,
  ExplorationInfo and OrderInfo, and the team channel for beacons (1 Hz), PrepareMachine and
  MachineReport. The team channel is switched to AES-128-CBC once the public GameState names
  our team, and back to plaintext when the name disappears, as real robots do.

Scripts are plain coroutines: ``await robot.drive_to(pose)``, ``await robot.grip(...)``,
``await robot.wait_until(sim_time)``. Every wait is decided on the simulator's time, so a script
plays the same in real time, N times faster and in lockstep.

Run a small demo against ``rcll sim``:  python -m examples.robot_client --help
"""

from __future__ import annotations

import argparse
import asyncio
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from wireformat.codec import CryptoSettings
from wireformat.msgs.llsf_msgs import (
    BeaconSignal_pb2,
    ExplorationInfo_pb2,
    GameState_pb2,
    MachineInfo_pb2,
    MachineInstructions_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    Team_pb2,
)
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as link
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as sensors
from wireformat.transport import BroadcastPeer, Received, StreamClient

TEAM_PORTS = {"cyan": (4446, 4441), "magenta": (4447, 4442)}  # (send to, listen on), local mode


@dataclass(frozen=True)
class RobotSettings:
    """Who the robot is and where everything is. Ports mirror the referee box's local setup."""

    team_name: str = "Carologistics"
    color: str = "cyan"
    number: int = 1
    key: str | None = "randomkey"  # the team's channel key; None: plaintext only
    host: str = "127.0.0.1"
    sim_port: int = 4450
    public: tuple[int, int] = (4445, 4444)  # (send to, listen on)
    team: tuple[int, int] | None = None  # default by colour (TEAM_PORTS)


@dataclass
class Pose:
    x: float
    y: float
    yaw: float


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def compose(a: Pose, b: Pose) -> Pose:
    """Pose b given in frame a, expressed in a's parent frame."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Pose(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, _wrap(a.yaw + b.yaw))


def invert(a: Pose) -> Pose:
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Pose(-c * a.x - s * a.y, s * a.x - c * a.y, _wrap(-a.yaw))


@dataclass
class _Waiter:
    done: Callable[[], bool]
    future: asyncio.Future[None]
    deadline: float | None  # simulated seconds
    task: asyncio.Task[Any] | None  # the script task that waits


# Lockstep: at most this many event-loop rounds for the woken scripts to reach their next wait
# (a script that waits for something else than the robot, e.g. wall time, is not waited for).
MAX_SCRIPT_ROUNDS = 1000


@dataclass
class ExampleRobot:
    """One robot: links, latest sensor data, what the referee box said, and script actions."""

    settings: RobotSettings
    welcome: link.SimRobotWelcome | None = None
    frame: sensors.SimSensorFrame | None = None
    game_state: GameState_pb2.GameState | None = None
    exploration: ExplorationInfo_pb2.ExplorationInfo | None = None
    orders: OrderInfo_pb2.OrderInfo | None = None
    machines: MachineInfo_pb2.MachineInfo | None = None  # our team's, in production
    detections: list[sensors.SimTagDetection] = field(default_factory=list)  # latest tag scan
    scan: bytes = b""  # latest lidar ranges, float32 little-endian
    images: dict[int, sensors.SimCameraImage] = field(default_factory=dict)
    grip_results: dict[int, link.SimGripperResult] = field(default_factory=dict)
    snapshots: list[sensors.SimWorldSnapshot] = field(default_factory=list)

    def __post_init__(self) -> None:
        s = self.settings
        team_send, team_recv = s.team or TEAM_PORTS[s.color]
        self.team_color = Team_pb2.CYAN if s.color == "cyan" else Team_pb2.MAGENTA
        self._link = StreamClient(s.host, s.sim_port, on_message=self._on_link)
        self._public = BroadcastPeer(s.host, s.public[0], s.public[1], on_message=self._on_public)
        # Until the robot has seen its team named in the public GameState, the referee box may
        # already encrypt: those datagrams are dropped quietly, as by any robot.
        self._team = BroadcastPeer(
            s.host, team_send, team_recv, on_message=self._on_team, on_error=lambda e, a: None
        )
        self._welcomed = asyncio.Event()
        self._waiters: list[_Waiter] = []
        self._goal: tuple[Pose, float, float, float] | None = None  # pose, tol xy, tol yaw, speed
        self._goal_in_odometry = False  # steer on wheel odometry instead of localisation
        self._seq = 0
        self._beacon_seq = 0
        self._last_beacon = -math.inf
        self._script_active = False
        self._outbox: list[Any] = []
        self._woken: list[asyncio.Task[Any]] = []  # scripts woken since the last paced ack

    # -- lifecycle -------------------------------------------------------------------------
    async def start(self, timeout: float = 10.0) -> None:
        """Connect both links and wait for the simulator's welcome."""
        await self._public.start()
        await self._team.start()
        await self._link.start()
        await self._link.wait_connected(timeout)
        hello = link.SimRobotHello(
            team_color=self.team_color,
            robot_number=self.settings.number,
            team_name=self.settings.team_name,
            robot_name=f"R-{self.settings.number}",
        )
        self._link.send(hello)
        await asyncio.wait_for(self._welcomed.wait(), timeout)
        assert self.welcome is not None
        if not self.welcome.accepted:
            raise RuntimeError(f"simulator refused the robot: {self.welcome.reason}")

    async def close(self) -> None:
        await self._link.close()
        self._public.close()
        self._team.close()

    # -- what the robot knows --------------------------------------------------------------
    @property
    def sim_time(self) -> float:
        """The simulator's time of the latest sensor frame (seconds)."""
        if self.frame is None:
            return 0.0
        return self.frame.sim_time.sec + self.frame.sim_time.nsec * 1e-9

    @property
    def pose(self) -> Pose:
        """The localisation estimate (field frame)."""
        if self.frame is None:
            raise RuntimeError("no sensor frame yet")
        p = self.frame.localisation
        return Pose(p.x, p.y, p.yaw)

    def lidar(self) -> list[float]:
        """The latest scan's ranges (metres; inf: nothing hit), beam i at angle_min + i * inc
        (the lidar fires slower than frames come)."""
        import struct

        return list(struct.unpack(f"<{len(self.scan) // 4}f", self.scan))

    def tags(self) -> list[sensors.SimTagDetection]:
        """The tags seen by the latest tag scan (the tag sensor fires slower than frames)."""
        return list(self.detections)

    # -- script actions --------------------------------------------------------------------
    async def wait_for(self, done: Callable[[], bool], timeout: float | None = None) -> None:
        """Wait until ``done()`` holds on a sensor frame; ``timeout`` in simulated seconds."""
        if done():
            return
        future: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        deadline = None if timeout is None else self.sim_time + timeout
        self._waiters.append(_Waiter(done, future, deadline, asyncio.current_task()))
        await future

    async def wait_until(self, sim_time: float) -> None:
        """Wait until the simulator's clock reaches ``sim_time``."""
        await self.wait_for(lambda: self.sim_time >= sim_time - 1e-9)

    async def on_grid(self, period: float = 1.0) -> None:
        """Wait for the next multiple of ``period`` in simulated time; acting there makes a
        script's actions land at the same times in every run, whatever the speed."""
        await self.wait_until(math.ceil(self.sim_time / period + 1e-9) * period)

    async def drive_to(
        self, x: float, y: float, yaw: float, tol: float = 0.015, tol_yaw: float = 0.02,
        speed: float = 0.8, timeout: float = 60.0,
    ) -> None:  # fmt: skip
        """Drive straight to a pose (no planning: give waypoints that avoid machines)."""
        self._goal = (Pose(x, y, yaw), tol, tol_yaw, speed)
        try:
            await self.wait_for(lambda: self._goal is None, timeout)
        finally:
            self._goal = None
            self._send(link.SimDriveCommand(vx=0.0, vy=0.0, omega=0.0))

    @property
    def odometry(self) -> Pose:
        """Integrated wheel odometry: drifts over long runs, smooth over short ones."""
        if self.frame is None:
            raise RuntimeError("no sensor frame yet")
        p = self.frame.odometry
        return Pose(p.x, p.y, p.yaw)

    async def move_by(
        self, dx: float, dy: float, dyaw: float, tol: float = 0.004, tol_yaw: float = 0.006,
        timeout: float = 20.0,
    ) -> None:  # fmt: skip
        """A short precise move relative to where the robot is (robot frame), on odometry."""
        goal = compose(self.odometry, Pose(dx, dy, dyaw))
        self._goal = (goal, tol, tol_yaw, 0.15)
        self._goal_in_odometry = True
        try:
            await self.wait_for(lambda: self._goal is None, timeout)
        finally:
            self._goal, self._goal_in_odometry = None, False
            self._send(link.SimDriveCommand(vx=0.0, vy=0.0, omega=0.0))

    async def tag_scan(self, tag_id: int, samples: int = 6, timeout: float = 10.0) -> Pose:
        """The mean pose of one tag in the robot frame over several tag scans (standing still)."""
        seen: list[Pose] = []
        last_seq = -1

        def collect() -> bool:
            nonlocal last_seq
            if self.frame is not None and self.frame.has_tags and self.frame.seq != last_seq:
                last_seq = self.frame.seq
                seen.extend(Pose(t.x, t.y, t.yaw) for t in self.frame.tags if t.tag_id == tag_id)
            return len(seen) >= samples

        await self.wait_for(collect, timeout)
        n = len(seen)
        yaw = math.atan2(sum(math.sin(p.yaw) for p in seen), sum(math.cos(p.yaw) for p in seen))
        return Pose(sum(p.x for p in seen) / n, sum(p.y for p in seen) / n, yaw)

    async def follow(self, waypoints: list[tuple[float, float, float]], **kw: Any) -> None:
        for x, y, yaw in waypoints:
            await self.drive_to(x, y, yaw, **kw)

    async def grip(
        self, action: str, point: int | None = None, machine: str | None = None,
        timeout: float = 10.0,
    ) -> link.SimGripperResult:  # fmt: skip
        """PICK / PLACE at a station point of a machine, or RELEASE; returns the result."""
        self._seq += 1
        seq = self._seq
        cmd = link.SimGripperCommand(seq=seq, action=link.SimGripperCommand.Action.Value(action))
        if point is not None:
            cmd.point = point  # type: ignore[assignment]
        if machine is not None:
            cmd.machine = machine
        self._send(cmd)
        await self.wait_for(lambda: seq in self.grip_results, timeout)
        return self.grip_results.pop(seq)

    async def camera_image(self, timeout: float = 5.0) -> sensors.SimCameraImage:
        """One colour image (PNG/JPEG bytes) of what the front camera sees now."""
        self._seq += 1
        seq = self._seq
        self._send(link.SimCameraRequest(seq=seq))
        await self.wait_for(lambda: seq in self.images, timeout)
        return self.images.pop(seq)

    async def world_snapshot(
        self, png: bool = False, timeout: float = 5.0
    ) -> sensors.SimWorldSnapshot:
        """The simulator's ground truth (robots, machines with lamps, workpieces): for tests
        and debugging, not for a robot's decisions."""
        count = len(self.snapshots)
        self._send(link.SimWorldSnapshotRequest(include_png=png))
        await self.wait_for(lambda: len(self.snapshots) > count, timeout)
        return self.snapshots[-1]

    # -- referee box actions (team channel) ------------------------------------------------
    def prepare(self, machine: str, **instruction: Any) -> None:
        """PrepareMachine, e.g. prepare("C-BS", bs=(OUTPUT, BASE_BLACK)), prepare("C-DS",
        ds=2), prepare("C-CS1", cs=RETRIEVE_CAP), prepare("C-RS1", rs=RING_BLUE)."""
        msg = MachineInstructions_pb2.PrepareMachine(team_color=self.team_color, machine=machine)
        if "bs" in instruction:
            msg.instruction_bs.side, msg.instruction_bs.color = instruction["bs"]
        if "ds" in instruction:
            msg.instruction_ds.gate = instruction["ds"]
        if "cs" in instruction:
            msg.instruction_cs.operation = instruction["cs"]
        if "rs" in instruction:
            msg.instruction_rs.ring_color = instruction["rs"]
        self._team.send(msg)

    def report(self, name: str, type_string: str | None = None, zone: int | None = None) -> None:
        """MachineReport of one machine (exploration)."""
        msg = MachineReport_pb2.MachineReport(team_color=self.team_color)
        entry = msg.machines.add(name=name)
        if type_string is not None:
            entry.type = type_string
        if zone is not None:
            entry.zone = zone  # type: ignore[assignment]
        self._team.send(msg)

    # -- links -----------------------------------------------------------------------------
    def _send(self, message: Any) -> None:
        # In lockstep, commands wait for the tick's acknowledgement, so they apply at the tick
        # they were decided in; otherwise they go out at once.
        if self.welcome is not None and self.welcome.lockstep:
            self._outbox.append(message)
        elif self._link.connected:
            self._link.send(message)

    def _on_link(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, link.SimRobotWelcome):
            self.welcome = msg
            self._welcomed.set()
        elif isinstance(msg, sensors.SimSensorFrame):
            self.frame = msg
            if msg.has_tags:
                self.detections = list(msg.tags)
            if msg.has_scan:
                self.scan = msg.ranges_f32le
            self._beacon()
            if not (self.welcome is not None and self.welcome.lockstep):
                self._woken += self._control()
        elif isinstance(msg, sensors.SimCameraImage) and msg.HasField("request_seq"):
            self.images[msg.request_seq] = msg
        elif isinstance(msg, link.SimGripperResult):
            self.grip_results[msg.seq] = msg
        elif isinstance(msg, sensors.SimWorldSnapshot):
            self.snapshots.append(msg)
        elif isinstance(msg, link.SimTick):
            if self.welcome is not None and self.welcome.lockstep:
                asyncio.get_running_loop().create_task(self._lockstep_tick(msg.tick))
            else:  # paced with a lead bound: acknowledge once the data before it is handled
                asyncio.get_running_loop().create_task(self._paced_ack(msg.tick))

    async def _paced_ack(self, tick: int) -> None:
        woken, self._woken = self._woken, []
        await self._settle(woken)
        if self._link.connected:
            self._link.send(link.SimTickAck(tick=tick))

    async def _settle(self, woken: list[asyncio.Task[Any]]) -> None:
        """Let the scripts the last data woke run on to their next wait (or their end)."""
        for _ in range(MAX_SCRIPT_ROUNDS):
            if all(task.done() or self._waiting(task) for task in woken):
                return
            await asyncio.sleep(0)

    async def _lockstep_tick(self, tick: int) -> None:
        # Let the scripts this tick woke run on to their next wait (or to their end), so that
        # what they decide goes out with this tick.
        await self._settle(self._control())
        self._control_drive()
        if not self._link.connected:
            return  # the simulator went away (or we are closing): nobody to answer
        for message in self._outbox:
            self._link.send(message)
        self._outbox.clear()
        self._link.send(link.SimTickAck(tick=tick))

    def _control(self) -> list[asyncio.Task[Any]]:
        """Resolve waits and steer, on every sensor frame (or lockstep tick); returns the
        script tasks it woke."""
        self._control_drive()
        now = self.sim_time
        woken: list[asyncio.Task[Any]] = []
        for waiter in list(self._waiters):
            if waiter.future.done():
                self._waiters.remove(waiter)
                continue
            if waiter.done():
                waiter.future.set_result(None)
            elif waiter.deadline is not None and now > waiter.deadline:
                waiter.future.set_exception(TimeoutError("timed out in simulated time"))
            else:
                continue
            self._waiters.remove(waiter)
            if waiter.task is not None:
                woken.append(waiter.task)
        return woken

    def _waiting(self, task: asyncio.Task[Any]) -> bool:
        """The task waits for the robot again."""
        return any(w.task is task and not w.future.done() for w in self._waiters)

    def _control_drive(self) -> None:
        if self._goal is None or self.frame is None:
            return
        goal, tol, tol_yaw, speed = self._goal
        p = self.odometry if self._goal_in_odometry else self.pose
        dx, dy, dyaw = goal.x - p.x, goal.y - p.y, _wrap(goal.yaw - p.yaw)
        if math.hypot(dx, dy) < tol and abs(dyaw) < tol_yaw:
            self._goal = None
            self._send(link.SimDriveCommand(vx=0.0, vy=0.0, omega=0.0))
            return
        # proportional control in the robot frame, saturated; slow down close to the goal
        c, s = math.cos(p.yaw), math.sin(p.yaw)
        vx, vy = c * dx + s * dy, -s * dx + c * dy
        gain = 1.5
        vx, vy = vx * gain, vy * gain
        norm = math.hypot(vx, vy)
        if norm > speed:
            vx, vy = vx * speed / norm, vy * speed / norm
        omega = max(-1.5, min(1.5, 2.0 * dyaw))
        self._send(link.SimDriveCommand(vx=vx, vy=vy, omega=omega))

    def _beacon(self) -> None:
        """A BeaconSignal on the team channel once per simulated second."""
        now = self.sim_time
        if now - self._last_beacon < 1.0 or self.frame is None:
            return
        self._last_beacon = now
        self._beacon_seq += 1
        b = BeaconSignal_pb2.BeaconSignal(
            seq=self._beacon_seq,
            team_name=self.settings.team_name,
            peer_name=f"R-{self.settings.number}",
            number=self.settings.number,
            team_color=self.team_color,
        )
        b.time.sec, b.time.nsec = int(now), int((now % 1) * 1e9)
        p = self.pose
        b.pose.x, b.pose.y, b.pose.ori = p.x, p.y, p.yaw
        b.pose.timestamp.CopyFrom(b.time)
        self._team.send(b)

    def _on_public(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, GameState_pb2.GameState):
            self.game_state = msg
            named = msg.team_cyan if self.team_color == Team_pb2.CYAN else msg.team_magenta
            want = bool(self.settings.key) and named == self.settings.team_name
            if want != self._team.crypto.enabled:
                self._team.set_crypto(CryptoSettings(self.settings.key) if want else None)
        elif isinstance(msg, ExplorationInfo_pb2.ExplorationInfo):
            self.exploration = msg
        elif isinstance(msg, OrderInfo_pb2.OrderInfo):
            self.orders = msg

    def _on_team(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, MachineInfo_pb2.MachineInfo):
            self.machines = msg


LAMPS = ("RED", "YELLOW", "GREEN")


def lamps_on(image: sensors.SimCameraImage) -> set[str]:
    """Which lamps of a signal tower are lit in a camera image: bright, saturated pixels of
    each lamp's hue (a minimal classifier; needs OpenCV)."""
    import cv2
    import numpy as np

    bgr = cv2.imdecode(np.frombuffer(image.data, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError("camera image does not decode")
    hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    lit = (v > 190) & (s > 90)
    hues = {
        "RED": (h < 10) | (h > 170),
        "YELLOW": (h >= 18) & (h <= 38),
        "GREEN": (h >= 45) & (h <= 80),
    }
    min_pixels = max(6, image.width * image.height // 1500)
    return {lamp for lamp, mask in hues.items() if int(np.count_nonzero(lit & mask)) >= min_pixels}


async def _demo(settings: RobotSettings, seconds: float) -> None:
    robot = ExampleRobot(settings)
    await robot.start()
    try:
        await robot.wait_for(lambda: robot.frame is not None)
        start = robot.pose
        print(
            f"welcome: start pose ({start.x:.2f}, {start.y:.2f}); lidar {len(robot.lidar())} beams"
        )
        await robot.drive_to(start.x, start.y + 1.0, math.pi / 2)  # one metre into the field
        image = await robot.camera_image()
        nearest = min(robot.lidar())
        print(
            f"t={robot.sim_time:.1f}s pose {robot.pose}; nearest obstacle {nearest:.2f} m; "
            f"camera {image.width}x{image.height}; tags {[t.tag_id for t in robot.tags()]}"
        )
        await robot.wait_until(robot.sim_time + seconds)
    finally:
        await robot.close()


def main() -> None:
    parser = argparse.ArgumentParser(description="Example robot: drive a metre, look, report.")
    parser.add_argument("--team-name", default="Carologistics")
    parser.add_argument("--color", choices=["cyan", "magenta"], default="cyan")
    parser.add_argument("--number", type=int, default=1)
    parser.add_argument("--key", default="randomkey", help="team channel key ('' for none)")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--sim-port", type=int, default=4450)
    parser.add_argument("--seconds", type=float, default=2.0, help="stay this long at the end")
    args = parser.parse_args()
    settings = RobotSettings(
        team_name=args.team_name, color=args.color, number=args.number, key=args.key or None,
        host=args.host, sim_port=args.sim_port,
    )  # fmt: skip
    asyncio.run(_demo(settings, args.seconds))


if __name__ == "__main__":
    main()
