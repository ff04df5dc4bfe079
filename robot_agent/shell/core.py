"""The agent's decision side: messages and the simulator's time in, messages out. No I/O.

``AgentCore`` holds the executive, the plan library and the low level of one robot. The shell
feeds it every message of its links (``on_*``) and calls :meth:`AgentCore.decide` once per
sensor frame (or lockstep tick); what to send collects in ``to_robot`` (the simulator's robot
link), ``to_teamserver`` (the team link) and ``to_refbox`` (the referee box's team channel),
and ``notes`` holds what happened for the structured log. Time is the simulator's time of the
latest sensor frame; the referee box's game time (public GameState) stamps observations and
beacons when known. Nothing here reads ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from google.protobuf.message import Message

from field_model import MACHINE_NAMES, ZONES, Pose2D, Team, in_field, zone_bounds, zone_of
from robot_agent.executive import Executive, Intention, SkillTable, Status, Var, achieve, fact
from robot_agent.plans import RobotTask, TaskError, TaskKind, plan_library, task_goal
from robot_agent.shell.link_skills import light_skill, prepare_skill, report_skill
from robot_agent.shell.pending_reports import LightReading, PendingReports
from robot_agent.shell.robot_link import (
    LidarGeometry,
    camera_message,
    drive_message,
    grip_message,
    grip_result_of,
    perception_of,
)
from robot_agent.shell.tasks import (
    FailureReason,
    capabilities_message,
    failure_reason_of,
    result_message,
    robot_task_of,
    task_content,
)
from robot_agent.skills.low_level import LowLevel
from robot_agent.skills.waypoints import NavigationGoal
from robot_agent.vocabulary import (
    CLASSIFY_LIGHT,
    MACHINE_STATE,
    PREPARE_MACHINE,
    REPORT_OBSERVATION,
    RUNNING,
)
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, GameState_pb2, MachineInfo_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as link
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as sensors
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.timestamps import seconds, set_time

if TYPE_CHECKING:
    from robot_agent.vision import LightClassifier, LightFrame, LightReader

BEACON_PERIOD = 1.0  # s of simulated time, on the team channel (the referee box's rate)
LINK_BEACON_PERIOD = 0.5  # s of simulated time on the team link: twice per robot_timeout
MIN_SIGHTINGS = 3  # a machine is reported once its fused pose rests on this many sightings
CAMERA_RATE_HZ = 5.0  # robot_agent.vision.CAMERA_RATE_HZ, without importing cv2 here
# An idle robot standing at a machine's way-point blocks the next robot sent there (a 2016
# robot holding a base at the BS output, waiting for a task that may never come): after this
# many seconds without a task it drives to its start spot in the insertion area.
PARK_AFTER = 5.0
PARK_NEAR = 0.8  # m: "at a machine's way-point"
BELIEF_MARGIN = 1.0  # m around the field where a believed machine pose may lie
_ANY = Var[Hashable]("_any")


@dataclass(frozen=True)
class Identity:
    """Who the robot is."""

    team_name: str
    team: Team
    number: int

    @property
    def peer_name(self) -> str:
        return f"R-{self.number}"


@dataclass
class CurrentTask:
    task: RobotTask
    intention: Intention
    started: float


def zone_confidence(x: float, y: float, zone: int) -> float:
    """How sure a machine centre at (x, y) is in ``zone``: 0.5 on the zone's border, up to
    0.95 at 0.3 m or more inside it (a fused pose is good to a few centimetres)."""
    x0, x1, y0, y1 = zone_bounds(zone)
    margin = min(x - x0, x1 - x, y - y0, y1 - y)
    return round(0.5 + 0.45 * max(0.0, min(1.0, margin / 0.3)), 3)


@dataclass
class AgentCore:
    """One robot's decisions over its links; see the module docstring."""

    identity: Identity
    wall_clock: Callable[[], float] = field(default=lambda: 0.0)
    first_observation_id: int = 1
    classifier_factory: Callable[[], LightClassifier] | None = None

    def __post_init__(self) -> None:
        self.low = LowLevel(self.identity.team)
        table = self.low.bind(SkillTable())
        table.bind(CLASSIFY_LIGHT, light_skill(self))
        table.bind(REPORT_OBSERVATION, report_skill(self))
        table.bind(PREPARE_MACHINE, prepare_skill(self))
        self.executive = Executive(plan_library(), table)
        self.low.define_knowledge(self.executive.database)
        self.reports = PendingReports(
            self.identity.team, self.identity.number, self.first_observation_id
        )
        self.to_robot: list[Message] = []
        self.to_teamserver: list[Message] = []
        self.to_refbox: list[Message] = []
        self.notes: list[tuple[str, dict[str, Any]]] = []
        self.now = 0.0
        self.lockstep = False
        self.welcomed = False
        self.game_time: float | None = None
        self.game_state: int | None = None
        self.current: CurrentTask | None = None
        self.parking: Intention | None = None
        self._idle_since = 0.0
        self.finished: dict[int, prs.PrsTask] = {}  # task id -> its result
        self._asked: dict[int, bytes] = {}  # task id -> what it asked (task_content)
        self.results: list[prs.PrsTask] = []
        self._lidar: LidarGeometry | None = None
        self._states: dict[str, str] = {}
        self._reported: dict[str, int] = {}  # machine -> sightings when last reported
        self._readers: list[LightReader] = []
        self._camera_sent: float | None = None
        self._classifier: LightClassifier | None = None
        self._beacon_seq = 0
        self._last_beacon = -math.inf
        self._last_link_beacon = -math.inf
        self._last_skill: dict[int, tuple[str, bool]] = {}  # intention -> (skill, failed)
        self._set_running()

    # -- robot link in -----------------------------------------------------------------------
    def on_welcome(self, msg: link.SimRobotWelcome) -> None:
        if not msg.accepted:
            raise ConnectionRefusedError(f"the simulator refused the robot: {msg.reason}")
        self.welcomed = True
        self.lockstep = msg.lockstep
        self._lidar = LidarGeometry.of(msg)
        if msg.HasField("gripper_reach"):
            self.low.reach = msg.gripper_reach
        self.to_robot.append(camera_message(None))
        self._note("welcomed", lockstep=msg.lockstep, reach=round(self.low.reach, 3))

    def on_frame(self, msg: sensors.SimSensorFrame) -> None:
        if self._lidar is None:
            return  # a frame before the welcome: nothing to read it with
        p = perception_of(msg, self._lidar)
        self.now = max(self.now, p.time)
        self.low.perceive(p.time, p.pose, p.scan, p.tags, p.holding)
        if p.tags:
            self._observe_machines()

    def on_grip_result(self, msg: link.SimGripperResult) -> None:
        result = grip_result_of(msg)
        s = self.low.senses
        if s.pose is not None:
            self.low.perceive(s.time, s.pose, holding=result.holding, grip_results=[result])

    @property
    def reading_light(self) -> bool:
        """Whether a light reading wants camera images now."""
        return bool(self._readers)

    def on_camera_image(self, msg: sensors.SimCameraImage) -> None:
        """Classify an image here and feed it (see ``on_light_frame`` for off-loop work)."""
        if not self._readers:
            return
        try:
            frame = self.classifier().classify_encoded(msg.data)
        except ValueError as error:
            self._note("camera image unreadable", error=str(error))
            return
        self.on_light_frame(seconds(msg.sim_time), frame)

    def on_light_frame(self, time: float, frame: LightFrame) -> None:
        """A classified camera image taken at ``time`` (simulated seconds)."""
        for reader in list(self._readers):
            reader.add_frame(time, frame)

    # -- referee box in ----------------------------------------------------------------------
    def on_game_state(self, msg: GameState_pb2.GameState) -> None:
        self.game_time = seconds(msg.game_time)
        if msg.state != self.game_state:
            self._note("game state", state=GameState_pb2.GameState.State.Name(msg.state))
        self.game_state = msg.state
        self._set_running()

    def on_machine_info(self, msg: MachineInfo_pb2.MachineInfo) -> None:
        """The team's MachineInfo: keep ``(machine_state M S)`` current."""
        db = self.executive.database
        for m in msg.machines:
            if not m.HasField("state") or self._states.get(m.name) == m.state:
                continue
            self._states[m.name] = m.state
            db.remove(fact(MACHINE_STATE, m.name, _ANY))
            db.add(fact(MACHINE_STATE, m.name, m.state))

    # -- team link in ------------------------------------------------------------------------
    def on_teamserver_connected(self) -> None:
        """A (re)connected team link: introduce ourselves (beacon, then what we run), send
        again what is unacknowledged."""
        self.to_teamserver.append(self.beacon())
        self.to_teamserver.append(capabilities_message(self.identity.team, self.identity.number))
        self.to_teamserver.extend(self.reports.unacknowledged())

    def on_field_belief(self, msg: obs.TeamFieldBelief) -> None:
        """The team's field: machines this robot has not seen get their believed pose, so that
        it can go to them (way-points) and plan around them; a machine without a pose gets its
        zone, where the robot looks for it."""
        for m in msg.machines:
            if m.name not in MACHINE_NAMES:
                continue
            if m.HasField("pose"):
                x, y, ori = m.pose.x, m.pose.y, m.pose.ori
                if not (math.isfinite(ori) and in_field(x, y, BELIEF_MARGIN)):  # NaN: False
                    self._note("belief refused", machine=m.name, pose=(x, y, ori), level="warning")
                    continue
                self.low.machines.believe(m.name, Pose2D(x, y, ori))
            elif m.HasField("zone") and m.zone in ZONES:
                self.low.machines.believe_zone(m.name, int(m.zone))

    def on_ack(self, msg: obs.TeamLinkAck) -> None:
        for refusal in self.reports.acknowledged(msg):
            self._note(
                "refused by the teamserver", observation=refusal.observationId or None,
                task=refusal.resultTaskId or None, reason=obs.RefusalReason.Name(refusal.reason),
                why=refusal.text, level="warning",
            )  # fmt: skip

    def on_task(self, msg: prs.PrsTask) -> None:
        """A task or a cancel from the teamserver. Every one is answered (docs/team-link.md):
        a task for another robot number, a reused id with other content, a task while busy or
        one the agent cannot run with FAIL REJECTED, a cancel of a task it does not run with
        its result if it finished it, else FAIL CANCELLED."""
        tid = msg.taskId
        if msg.robotId != self.identity.number:
            why = f"task {tid} is for robot {msg.robotId}, this is robot {self.identity.number}"
            self._answer_rejected(msg, why)
            return
        if msg.cancel:
            self._cancel(tid)
            return
        content = task_content(msg)
        asked = self._asked.get(tid)
        if asked is not None and asked != content:
            self._answer_rejected(msg, f"task id {tid} reused with a different task")
            return
        if self.current is not None and self.current.task.task_id == tid:
            return  # sent again (e.g. after a teamserver restart): already on it
        if tid in self.finished:
            self.to_teamserver.append(self.finished[tid])  # it missed our result
            return
        self._asked[tid] = content
        self._stop_parking()
        if self.current is not None:
            busy = f"busy with task {self.current.task.task_id}"
            self._finish_rejected(msg, busy)
            return
        try:
            task, point = robot_task_of(msg, self.identity.team)
        except TaskError as error:
            self._finish_rejected(msg, str(error))
            return
        if point is not None and task.waypoint is not None:
            x, y, ori = point
            self.low.waypoints.define(task.waypoint, NavigationGoal(x, y, ori))
        intention = self.executive.post(task_goal(task), f"task-{tid}")
        self.current = CurrentTask(task, intention, self.now)
        self._note("task started", task=tid, kind=task.kind.value, what=_describe(task))

    # -- deciding ----------------------------------------------------------------------------
    def decide(self) -> None:
        """One decision round at the time of the latest sensor frame."""
        now = self.now
        self.low.update_facts(self.executive.database)
        finished = self.executive.tick(now)
        self._log_events()
        for intention in finished:
            if intention is self.parking:
                self.parking = None
                self._note("parked" if intention.status is Status.SUCCESS else "parking failed")
            self._finished(intention)
        self._park_if_in_the_way()
        self.to_robot.append(drive_message(self.low.drive))
        self.to_robot.extend(grip_message(g) for g in self.low.grip_commands())
        wanted = CAMERA_RATE_HZ if self._readers else None
        if wanted != self._camera_sent:
            self._camera_sent = wanted
            self.to_robot.append(camera_message(wanted))
        if self.low.senses.pose is not None:
            refbox = now - self._last_beacon >= BEACON_PERIOD - 1e-9
            if refbox or now - self._last_link_beacon >= LINK_BEACON_PERIOD - 1e-9:
                beacon = self.beacon()
                self._last_link_beacon = now
                self.to_teamserver.append(beacon)
                if refbox:
                    self._last_beacon = now
                    self.to_refbox.append(beacon)

    def beacon(self) -> BeaconSignal_pb2.BeaconSignal:
        """Name, team, number, pose and (game) time, for the team link and the team channel."""
        self._beacon_seq += 1
        me = self.identity
        b = BeaconSignal_pb2.BeaconSignal(
            seq=self._beacon_seq, team_name=me.team_name, peer_name=me.peer_name,
            number=me.number, team_color=int(me.team),  # type: ignore[arg-type]
        )  # fmt: skip
        set_time(b.time, self.game_time if self.game_time is not None else self.now)
        pose = self.low.senses.pose
        if pose is not None:
            b.pose.x, b.pose.y, b.pose.ori = pose.x, pose.y, pose.yaw
            b.pose.timestamp.CopyFrom(b.time)
        return b

    def drain(self) -> tuple[list[Message], list[Message], list[Message]]:
        """(to the robot link, to the teamserver, to the referee box), emptied."""
        out = (self.to_robot, self.to_teamserver, self.to_refbox)
        self.to_robot, self.to_teamserver, self.to_refbox = [], [], []
        return out

    # -- the link skills' side (robot_agent.shell.link_skills.ShellSide) ----------------------
    def start_camera(self, reader: LightReader) -> None:
        self._readers.append(reader)

    def stop_camera(self, reader: LightReader) -> None:
        if reader in self._readers:
            self._readers.remove(reader)

    def classifier(self) -> LightClassifier:
        if self._classifier is None:
            if self.classifier_factory is not None:
                self._classifier = self.classifier_factory()
            else:
                from robot_agent.vision import LightClassifier

                self._classifier = LightClassifier()
        return self._classifier

    def send_light(self, machine: str, zone: int, light: LightReading) -> None:
        gt, wall = self._game_now(), self.wall_clock()
        estimate = self.low.machines.get(machine)
        if estimate is not None:
            p = estimate.pose
            conf = zone_confidence(p.x, p.y, zone)
            self.to_teamserver.append(self.reports.machine_seen(machine, zone, conf, p, gt, wall))
        self.to_teamserver.append(self.reports.light_seen(machine, zone, light, gt, wall))
        self._note(
            "light observed", machine=machine, zone=zone, red=light.red, yellow=light.yellow,
            green=light.green, confidence=light.confidence,
        )  # fmt: skip

    def machine_state(self, machine: str) -> str | None:
        return self._states.get(machine)

    # -- internals -----------------------------------------------------------------------------
    def _park_if_in_the_way(self) -> None:
        pose = self.low.senses.pose
        if self.current is not None or self.parking is not None or pose is None:
            return
        if self.now - self._idle_since < PARK_AFTER:
            return
        near = None
        for name in self.low.machines.machines:
            for side in ("input", "output"):
                wp = self.low.waypoints.resolve(f"{name}-{side}")
                if wp is not None and math.hypot(wp.x - pose.x, wp.y - pose.y) < PARK_NEAR:
                    near = f"{name}-{side}"
        if near is None:
            return
        spot = f"{self.identity.team.prefix}-START{(self.identity.number - 1) % 3 + 1}"
        self.parking = self.executive.post(achieve("fail_safe_waypoint", spot, 1), "park")
        self._idle_since = self.now  # one try per idle spell at a machine
        self._note("parking", at=near, to=spot)

    def _stop_parking(self) -> None:
        if self.parking is not None:
            self.executive.drop(self.parking)
            self._log_events()
            self.low.drive = self.low.drive.zero()
            self.parking = None

    def _game_now(self) -> float:
        return self.game_time if self.game_time is not None else self.now

    def _set_running(self) -> None:
        # No GameState heard yet (no referee box, e.g. trying plans by hand): the robot may act.
        running = self.game_state in (None, GameState_pb2.GameState.RUNNING)
        db = self.executive.database
        db.remove(fact(RUNNING))
        if running:
            db.add(fact(RUNNING))

    def _observe_machines(self) -> None:
        """A MachineObservation for every new trusted tag sighting of a settled machine."""
        gt, wall = self._game_now(), self.wall_clock()
        for name, est in sorted(self.low.machines.machines.items()):
            if est.sightings < MIN_SIGHTINGS or est.sightings == self._reported.get(name):
                continue
            if est.last_seen < self.now - 1e-9:
                continue
            self._reported[name] = est.sightings
            p = est.pose
            zone = zone_of(p.x, p.y)
            if zone is None:
                continue
            conf = zone_confidence(p.x, p.y, zone)
            self.to_teamserver.append(self.reports.machine_seen(name, zone, conf, p, gt, wall))

    def _log_events(self) -> None:
        for e in self.executive.drain_events():
            if e.kind in ("skill_started", "skill_succeeded", "skill_failed"):
                self._last_skill[e.intention] = (e.what, e.kind == "skill_failed")
            if e.kind in ("skill_failed", "plan_failed", "interrupted"):
                self._note(e.kind.replace("_", " "), where=e.where, what=e.what, why=e.detail)
            elif e.kind in ("plan_started", "skill_started"):
                self._note(e.kind.replace("_", " "), where=e.where, what=e.what, level="debug")

    def _finished(self, intention: Intention) -> None:
        current = self.current
        if current is None or current.intention is not intention:
            return
        self.current = None
        self._idle_since = self.now
        task = current.task
        outcome = intention.outcome
        ok = intention.status is Status.SUCCESS
        text = "" if ok or outcome is None else outcome.reason
        skill, failed = self._last_skill.pop(intention.id, ("", False))
        reason = failure_reason_of(text, skill if failed else None)
        searched = task.kind is TaskKind.EXPLORE_MACHINE and task.zone is not None
        if not ok and reason is FailureReason.MACHINE_NOT_FOUND and searched:
            assert task.zone is not None
            msg = self.reports.zone_empty(task.zone, self._game_now(), self.wall_clock())
            self.to_teamserver.append(msg)
        result = result_message(
            self.identity.team, task.task_id, self.identity.number, ok,
            self.low.senses.holding is not None, reason, text,
        )  # fmt: skip
        self._send_result(result)
        fields: dict[str, Any] = {"task": task.task_id, "kind": task.kind.value}
        fields["seconds"] = round(self.now - current.started, 2)
        if ok:
            self._note("task succeeded", result=repr(outcome.result if outcome else None), **fields)
        else:
            self._note("task failed", reason=reason.name, why=text, level="warning", **fields)

    def _send_result(self, result: prs.PrsTask) -> None:
        self.finished[result.taskId] = result
        self.results.append(result)
        self.to_teamserver.append(self.reports.result(result))

    def _finish_rejected(self, msg: prs.PrsTask, why: str) -> None:
        result = result_message(
            self.identity.team, msg.taskId, self.identity.number, False,
            self.low.senses.holding is not None, FailureReason.REJECTED, why,
        )  # fmt: skip
        self._send_result(result)
        self._note("task rejected", task=msg.taskId, why=why, level="warning")

    def _answer_rejected(self, msg: prs.PrsTask, why: str) -> None:
        """FAIL REJECTED for a task that is not this robot's to take; kept nowhere (it is no
        result of ours: neither re-sent after a reconnect nor given for a later copy)."""
        result = result_message(
            self.identity.team, msg.taskId, self.identity.number, False,
            self.low.senses.holding is not None, FailureReason.REJECTED, why,
        )  # fmt: skip
        self.to_teamserver.append(result)
        self._note("task rejected", task=msg.taskId, why=why, level="warning")

    def _cancel(self, task_id: int) -> None:
        current = self.current
        if current is None or current.task.task_id != task_id:
            if task_id in self.finished:  # done already: what came of it
                self.to_teamserver.append(self.finished[task_id])
                self._note("cancel of a finished task: its result again", task=task_id)
                return
            why = f"no task {task_id} to cancel"
            result = result_message(
                self.identity.team, task_id, self.identity.number, False,
                self.low.senses.holding is not None, FailureReason.CANCELLED, why,
            )  # fmt: skip
            self.to_teamserver.append(result)
            self._note("cancel of a task not running", task=task_id)
            return
        self.executive.drop(current.intention)
        self._log_events()
        self.low.drive = self.low.drive.zero()
        self.current = None
        self._idle_since = self.now
        holding = self.low.senses.holding is not None
        why = "cancelled by the teamserver"
        result = result_message(
            self.identity.team, task_id, self.identity.number, False, holding,
            FailureReason.CANCELLED, why,
        )  # fmt: skip
        self._send_result(result)
        self._note("task cancelled", task=task_id)

    def _note(self, event: str, **fields: Any) -> None:
        self.notes.append((event, fields))


def _describe(task: RobotTask) -> str:
    parts = [task.kind.value]
    for name in ("machine", "side", "zone", "waypoint", "ring_station", "gate"):
        value = getattr(task, name)
        if value is not None:
            parts.append(f"{name}={value.name if hasattr(value, 'name') else value}")
    return " ".join(parts)
