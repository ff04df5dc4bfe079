"""A robot for our teamserver, written only from docs/team-link.md and docs/robot-link.md.

It uses ``wireformat`` (frames, the generated messages, the team link's handshake) and nothing of
``teamserver`` or ``robot_agent``: what another team would write in its own language. One
process per robot, with the robot agent's command line (``--team-name``, ``--color``,
``--number``, ``--key``, ``--sim``, ``--teamserver``; the referee box's options are accepted and
unused: the teamserver talks to the referee box), so ``rcll match --agent-module
examples.team_robot`` plays a match with it.

* Robot link (plaintext): hello, welcome, then sensor frames; the robot drives with
  SimDriveCommand on every frame (the watchdog stops it 1 s after the last one).
* Team link (sealed with the team's key): handshake, a beacon every 0.25 s of wall time and
  every 0.5 s of simulated time, tasks, results and observations kept until acknowledged and
  sent again after a reconnect.
* Exploration only: every tag it sees, on the way too, becomes a MachineObservation of the
  machine whose centre the tag gives (docs/team-link.md, "Markers"), in the zone that holds
  that centre (the teamserver sends robots where machines were seen). For an explore task it
  drives along corridors that no machine can block (machines stand within 0.15 m of their zone
  centre, so the zone borders x = 0, +-2, +-4 and the line y = 3 are free), stops at up to
  three points on a border of the zone, looking at the zone centre, and at the end turns once
  on the spot to see the machines around (without lamps the teamserver's Algorithm 4 only sends
  robots where machines were seen, so sightings on the way matter). It does not read lamps
  (no LightObservation: the referee box's type points are left out) and refuses other tasks
  (FAIL REJECTED). Robots on a corridor are seen by the lidar: a robot
  waits while one is close ahead, and after a while pushes on.

Not lockstep-ready: run the simulator in real time or faster (``--speed``).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import math
import struct
import time
import traceback
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, Team_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as link
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as sensors
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.team_auth import TeamLinkSession
from wireformat.transport import NotConnected, Received, StreamClient

# -- the field, from docs/team-link.md ("Field, zones, units", "Markers") ----------------------
TAGS = {
    "C-CS1": (1, 2), "C-CS2": (17, 18), "C-RS1": (33, 34), "C-RS2": (177, 178),
    "C-BS": (65, 66), "C-DS": (81, 82), "M-CS1": (97, 98), "M-CS2": (113, 114),
    "M-RS1": (129, 130), "M-RS2": (145, 146), "M-BS": (161, 162), "M-DS": (49, 50),
}  # fmt: skip
MACHINE_OF_TAG = {tag: name for name, pair in TAGS.items() for tag in pair}
TAG_TO_CENTRE = 0.18
CORRIDORS_X = (-4.0, -2.0, 0.0, 2.0, 4.0)  # zone borders no machine can reach
CORRIDOR_Y = 3.0
Y_RANGE = (0.45, 5.55)  # a robot's centre stays this far inside the walls along y = 0 and 6


def zone_bounds(zone: int) -> tuple[float, float, float, float]:
    k = zone if zone <= 12 else zone - 12
    col, row = (k - 1) // 4, (k - 1) % 4
    x0, x1, y0, y1 = 2.0 * col, 2.0 * col + 2.0, 1.5 * row, 1.5 * row + 1.5
    return (x0, x1, y0, y1) if zone <= 12 else (-x1, -x0, y0, y1)


def zone_of(x: float, y: float) -> int | None:
    if not (-6.0 <= x <= 6.0 and 0.0 <= y <= 6.0):
        return None
    k = min(int(abs(x) // 2.0), 2) * 4 + min(int(y // 1.5), 3) + 1
    return k if x >= 0 else k + 12


def zone_confidence(x: float, y: float, zone: int) -> float:
    """0.5 on the zone's border, 0.95 at 0.3 m or more inside it."""
    x0, x1, y0, y1 = zone_bounds(zone)
    margin = min(x - x0, x1 - x, y - y0, y1 - y)
    return 0.5 + 0.45 * max(0.0, min(1.0, margin / 0.3))


@dataclass(frozen=True)
class Pose:
    x: float
    y: float
    yaw: float


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def machine_from_tag(robot: Pose, tag: sensors.SimTagDetection) -> tuple[str, Pose] | None:
    """The machine (name, centre pose) a tag seen from ``robot`` belongs to."""
    name = MACHINE_OF_TAG.get(tag.tag_id)
    if name is None:
        return None
    c, s = math.cos(robot.yaw), math.sin(robot.yaw)
    tx, ty = robot.x + c * tag.x - s * tag.y, robot.y + s * tag.x + c * tag.y
    tyaw = wrap(robot.yaw + tag.yaw)
    centre_x, centre_y = tx - TAG_TO_CENTRE * math.cos(tyaw), ty - TAG_TO_CENTRE * math.sin(tyaw)
    output = tag.tag_id == TAGS[name][1]
    return name, Pose(centre_x, centre_y, wrap(tyaw - math.pi) if output else tyaw)


def viewpoints(zone: int, at: Pose) -> list[Pose]:
    """Where to stand to see a machine in ``zone`` whatever its yaw: on a border corridor, at
    the height of the zone's centre and at its two corners, each looking at the centre."""
    x0, x1, y0, y1 = zone_bounds(zone)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    sides = sorted((x for x in (x0, x1) if x in CORRIDORS_X), key=lambda x: abs(x - at.x))
    points = []
    for x in sides[:1]:
        for y in (cy, y0, y1):
            y = min(max(y, Y_RANGE[0]), Y_RANGE[1])
            points.append(Pose(x, y, math.atan2(cy - y, cx - x)))
    return points


def route(at: Pose, goal: Pose) -> list[tuple[float, float]]:
    """Corridor way-points from ``at`` to ``goal`` (on a corridor); the goal last."""
    line = min(CORRIDORS_X, key=lambda x: abs(x - at.x))
    points = []
    if abs(at.x - line) > 0.15:  # the insertion area: free, go to the nearest corridor
        points.append((line, at.y))
    if abs(line - goal.x) > 0.05:
        points += [(line, CORRIDOR_Y), (goal.x, CORRIDOR_Y)]
    points.append((goal.x, goal.y))
    return points


# -- the robot --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    team_name: str = "Carologistics"
    color: str = "cyan"
    number: int = 1
    key: str = "randomkey"
    sim: tuple[str, int] = ("127.0.0.1", 4450)
    teamserver: tuple[str, int] | None = None

    @property
    def team(self) -> int:
        return Team_pb2.CYAN if self.color == "cyan" else Team_pb2.MAGENTA

    @property
    def teamserver_address(self) -> tuple[str, int]:
        return self.teamserver or ("127.0.0.1", 4460 if self.color == "cyan" else 4461)


SPEED = 0.8  # m/s on corridors
NEAR = 0.6  # a lidar return this close ahead (m) is a robot in the way
PATIENCE = 4.0  # simulated seconds to wait for it before pushing on
LOOK = 3.0  # simulated seconds of tag scans per view point
TURN = 1.2  # rad/s when looking around
ENOUGH = 30  # sightings of the machine in the zone after which the robot stops looking


@dataclass
class TeamRobot:
    settings: Settings
    pose: Pose | None = None
    sim_time: float = 0.0
    game_time: float | None = None
    sightings: Counter[int] = field(default_factory=Counter)  # zone -> machine sightings
    ranges: tuple[float, ...] = ()
    unacked_observations: dict[int, Any] = field(default_factory=dict)
    unacked_results: dict[int, prs.PrsTask] = field(default_factory=dict)

    def __post_init__(self) -> None:
        s = self.settings
        self.sim = StreamClient(*s.sim, on_message=self._on_sim, on_connect=self._hello)
        sealed = (lambda: TeamLinkSession.robot(s.key, s.team, s.number)) if s.key else None
        self.ts = StreamClient(
            *s.teamserver_address, on_message=self._on_teamserver, on_connect=self._resend,
            session_factory=sealed,
        )  # fmt: skip
        self.welcome: link.SimRobotWelcome | None = None
        self.frame = asyncio.Event()
        self._beacon_seq = 0
        self._last_beacon_sim = -math.inf
        self._next_observation = 1
        self._task: asyncio.Task[None] | None = None
        self._task_msg: prs.PrsTask | None = None
        self._first_move = True

    async def run(self) -> None:
        await self.sim.start()
        await self.ts.start()
        keepalive = asyncio.get_running_loop().create_task(self._keepalive())
        try:
            await asyncio.Event().wait()
        finally:
            keepalive.cancel()
            if self._task is not None:
                self._task.cancel()
            await self.sim.close()
            await self.ts.close()

    # -- robot link ----------------------------------------------------------------------------
    def _hello(self) -> None:
        s = self.settings
        self.sim.send(
            link.SimRobotHello(
                team_color=s.team, robot_number=s.number, team_name=s.team_name,  # type: ignore[arg-type]
                robot_name=f"R-{s.number}",
            )
        )  # fmt: skip

    def _on_sim(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, link.SimRobotWelcome):
            if not msg.accepted:
                raise SystemExit(f"the simulator refused the robot: {msg.reason}")
            self.welcome = msg
        elif isinstance(msg, sensors.SimSensorFrame):
            loc = msg.localisation
            self.pose = Pose(loc.x, loc.y, loc.yaw)
            self.sim_time = msg.sim_time.sec + msg.sim_time.nsec * 1e-9
            if msg.has_tags:
                self._sight(msg.tags)
            if msg.has_scan:
                data = msg.ranges_f32le
                self.ranges = struct.unpack(f"<{len(data) // 4}f", data)
            if self.sim_time - self._last_beacon_sim >= 0.5:
                self._beacon()
            self.frame.set()
            self.frame = asyncio.Event()

    def drive(self, vx: float, vy: float, omega: float) -> None:
        with contextlib.suppress(NotConnected):
            self.sim.send(link.SimDriveCommand(vx=vx, vy=vy, omega=omega))

    async def next_frame(self) -> None:
        await self.frame.wait()

    def blocked(self, heading: float) -> bool:
        """A lidar return closer than NEAR within 30 degrees of ``heading`` (robot frame)."""
        w = self.welcome
        if w is None or not self.ranges:
            return False
        for i, r in enumerate(self.ranges):
            angle = w.lidar_angle_min + i * w.lidar_angle_increment
            if r < NEAR and abs(wrap(angle - heading)) < math.radians(30):
                return True
        return False

    async def go(self, x: float, y: float, yaw: float | None, tol: float = 0.06) -> bool:
        """Drive to (x, y), turning to ``yaw`` (None: keep it); False on a timeout."""
        assert self.pose is not None
        start = self.sim_time
        limit = math.hypot(x - self.pose.x, y - self.pose.y) / 0.3 + 10.0
        waited = 0.0
        last = self.sim_time
        while True:
            await self.next_frame()
            p = self.pose
            dt, last = self.sim_time - last, self.sim_time
            dx, dy = x - p.x, y - p.y
            dist = math.hypot(dx, dy)
            dyaw = 0.0 if yaw is None else wrap(yaw - p.yaw)
            if dist < tol and abs(dyaw) < 0.05:
                self.drive(0.0, 0.0, 0.0)
                return True
            if self.sim_time - start > limit:
                self.drive(0.0, 0.0, 0.0)
                return False
            c, s = math.cos(p.yaw), math.sin(p.yaw)
            vx, vy = c * dx + s * dy, -s * dx + c * dy  # robot frame
            speed = min(SPEED, 1.5 * dist)
            if dist > 1e-6:
                vx, vy = vx / dist * speed, vy / dist * speed
            if dist > NEAR + 0.1 and self.blocked(math.atan2(vy, vx)):
                waited += dt
                if waited < PATIENCE:  # wait for the robot ahead; then push on
                    vx = vy = 0.0
            else:
                waited = 0.0
            self.drive(vx, vy, max(-1.5, min(1.5, 2.0 * dyaw)))

    # -- team link -----------------------------------------------------------------------------
    def _beacon(self) -> None:
        s = self.settings
        self._beacon_seq += 1
        self._last_beacon_sim = self.sim_time
        b = BeaconSignal_pb2.BeaconSignal(
            seq=self._beacon_seq, team_name=s.team_name, peer_name=f"R-{s.number}",
            number=s.number, team_color=s.team,  # type: ignore[arg-type]
        )  # fmt: skip
        t = self.game_time if self.game_time is not None else self.sim_time
        b.time.sec, b.time.nsec = int(t), int((t % 1) * 1e9)
        if self.pose is not None:
            b.pose.x, b.pose.y, b.pose.ori = self.pose.x, self.pose.y, self.pose.yaw
            b.pose.timestamp.CopyFrom(b.time)
        self._send(b)

    async def _keepalive(self) -> None:
        while True:
            await asyncio.sleep(0.25)
            self._beacon()

    def _send(self, message: Any) -> None:
        with contextlib.suppress(NotConnected):
            self.ts.send(message)

    def _resend(self) -> None:
        self._beacon()
        for message in [*self.unacked_observations.values(), *self.unacked_results.values()]:
            self._send(message)

    def _on_teamserver(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, BeaconSignal_pb2.BeaconSignal) and msg.number == 0:
            self.game_time = msg.time.sec + msg.time.nsec * 1e-9
        elif isinstance(msg, obs.TeamLinkAck):
            for oid in msg.observationIds:
                self.unacked_observations.pop(oid, None)
            for tid in msg.resultTaskIds:
                self.unacked_results.pop(tid, None)
        elif isinstance(msg, prs.PrsTask):
            self._on_task(msg)

    def _on_task(self, msg: prs.PrsTask) -> None:
        current = self._task_msg
        if msg.cancel:
            if current is not None and current.taskId == msg.taskId and self._task is not None:
                self._task.cancel()
                self._answer(msg, False, prs.CANCELLED, "cancelled")
            return
        if msg.taskId in self.unacked_results:
            self._send(self.unacked_results[msg.taskId])  # answered already
            return
        if current is not None and current.taskId == msg.taskId:
            return  # the same task again (after a reconnect): it runs
        if not msg.HasField("exploreTask") or current is not None:
            why = "busy" if current is not None else "this robot only explores"
            self._answer(msg, False, prs.REJECTED, why)
            return
        self._task_msg = msg
        self._task = asyncio.get_running_loop().create_task(self._explore(msg))

    def _answer(self, task: prs.PrsTask, ok: bool, reason: int = 0, text: str = "") -> None:
        s = self.settings
        result = prs.PrsTask(
            teamColor=s.team, taskId=task.taskId, robotId=s.number,  # type: ignore[arg-type]
            executionResult=prs.PrsTask.SUCCESS if ok else prs.PrsTask.FAIL,
        )  # fmt: skip
        if not ok:
            result.failureReason = reason  # type: ignore[assignment]
            result.failureText = text
        self.unacked_results[task.taskId] = result
        self._send(result)

    def _observe(self, message: Any) -> None:
        s = self.settings
        message.teamColor, message.robotId = s.team, s.number
        message.observationId = self._next_observation
        self._next_observation += 1
        t = self.game_time if self.game_time is not None else self.sim_time
        message.observationTimeGame.sec = int(t)
        message.observationTimeGame.nsec = int((t % 1) * 1e9)
        if message.HasField("pose"):  # Pose2D's timestamp is required: the game time
            message.pose.timestamp.CopyFrom(message.observationTimeGame)
        now = time.time()
        message.observationTimeAbsolut.sec = int(now)
        message.observationTimeAbsolut.nsec = int((now % 1) * 1e9)
        self.unacked_observations[message.observationId] = message
        self._send(message)

    # -- exploration ---------------------------------------------------------------------------
    async def _explore(self, task: prs.PrsTask) -> None:
        try:
            await self._explore_zone(task)
        except asyncio.CancelledError:
            self.drive(0.0, 0.0, 0.0)
            raise
        except Exception as error:  # a bug here: say so, answer, and stay for the next task
            traceback.print_exc()
            self.drive(0.0, 0.0, 0.0)
            self._answer(task, False, prs.FAILURE_UNSPECIFIED, repr(error))
        finally:
            self._task_msg = None

    async def _explore_zone(self, task: prs.PrsTask) -> None:
        zone_id = task.exploreTask.zoneId
        zone = int(zone_id[1:]) if zone_id[:1] == "Z" and zone_id[1:].isdigit() else 0
        if not 1 <= zone <= 24:
            self._answer(task, False, prs.REJECTED, f"no zone {zone_id!r}")
            return
        while self.pose is None:
            await self.next_frame()
        if self._first_move:  # the robots start side by side: leave one after the other
            self._first_move = False
            start = self.sim_time
            while self.sim_time < start + 2.0 * (self.settings.number - 1):
                await self.next_frame()
        found = 0
        for view in viewpoints(zone, self.pose):
            for x, y in route(self.pose, view):
                last = (x, y) == (view.x, view.y)
                if not await self.go(x, y, view.yaw if last else None, 0.06 if last else 0.15):
                    self._answer(task, False, prs.NAVIGATION_FAILED, f"stuck on the way to {x},{y}")
                    return
            found += await self._look(zone)
            if found >= ENOUGH:
                break
        await self._look_around()  # machines of other zones, for the teamserver's next tasks
        if found:
            self._answer(task, True)
        else:
            self._observe(obs.ZoneObservation(zone=zone, empty=True))  # type: ignore[arg-type]
            self._answer(task, False, prs.MACHINE_NOT_FOUND, f"nothing in {zone_id}")

    async def _look(self, zone: int) -> int:
        """Stand for LOOK simulated seconds (or until ENOUGH sightings); returns the sightings
        of a machine in ``zone`` meanwhile."""
        end, before = self.sim_time + LOOK, self.sightings[zone]
        while self.sim_time < end and self.sightings[zone] - before < ENOUGH:
            await self.next_frame()
        return self.sightings[zone] - before

    async def _look_around(self) -> None:
        """One turn on the spot (TURN rad/s), the tag camera sweeping the field around."""
        assert self.pose is not None
        turned, yaw, end = 0.0, self.pose.yaw, self.sim_time + 2.5 * math.tau / TURN
        while turned < math.tau and self.sim_time < end:
            self.drive(0.0, 0.0, TURN)
            await self.next_frame()
            turned += abs(wrap(self.pose.yaw - yaw))
            yaw = self.pose.yaw
        self.drive(0.0, 0.0, 0.0)

    def _sight(self, tags: Any) -> None:
        """A MachineObservation per machine tag in a tag scan, whatever the robot does (on the
        way too: Algorithm 4 sends robots to the zones where machines were seen)."""
        if self.pose is None:
            return
        for tag in tags:
            seen = machine_from_tag(self.pose, tag)
            if seen is None:
                continue
            name, centre = seen
            where = zone_of(centre.x, centre.y)
            if where is None:
                continue
            m = obs.MachineObservation(
                machineName=name, machineZone=where,  # type: ignore[arg-type]
                machineZoneConfidence=zone_confidence(centre.x, centre.y, where),
                tagId=tag.tag_id,
            )  # fmt: skip
            m.pose.x, m.pose.y, m.pose.ori = centre.x, centre.y, centre.yaw
            self._observe(m)
            self.sightings[where] += 1


def _host_port(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    return host.strip("[]"), int(port)


def main() -> None:
    parser = argparse.ArgumentParser(description="A team-link robot (exploration only).")
    parser.add_argument("--team-name", default="Carologistics")
    parser.add_argument("--color", choices=["cyan", "magenta"], default="cyan")
    parser.add_argument("--number", type=int, default=1)
    parser.add_argument("--key", default="randomkey", help="the team's key ('' for plaintext)")
    parser.add_argument("--sim", default="127.0.0.1:4450", help="simulator HOST:PORT")
    parser.add_argument("--teamserver", help="teamserver HOST:PORT [127.0.0.1:4460 or 4461]")
    for unused in ("--refbox-host", "--public", "--team", "--log-level", "--log-file"):
        parser.add_argument(unused, help="accepted for the agent's command line; unused")
    args = parser.parse_args()
    settings = Settings(
        team_name=args.team_name, color=args.color, number=args.number, key=args.key,
        sim=_host_port(args.sim),
        teamserver=_host_port(args.teamserver) if args.teamserver else None,
    )  # fmt: skip
    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(TeamRobot(settings).run())


if __name__ == "__main__":
    main()
