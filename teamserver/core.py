"""The teamserver's brain without I/O: messages in, messages out, all on the match clock.

:class:`TeamCore` is fed what the referee box and the robots send (already parsed) together with
the current time, and :meth:`TeamCore.tick` returns what to send: tasks, cancels and acks to
robots, MachineReport and PrepareMachine to the referee box. What happens is told to a
:class:`~teamserver.events.MatchRecord` as domain events (:mod:`teamserver.events`; the store
turns them into rows); acknowledgements to robots are produced only once the record reports
what they acknowledge durable (:meth:`~teamserver.events.MatchRecord.settled`).

Phases: in EXPLORATION the configured exploration scheduler (Algorithm 4 or the random baseline)
plays, in PRODUCTION the production scheduler; outside those, and while the game is not running,
no task goes out (reports still do while paused, as the referee box accepts them then).
"""

from __future__ import annotations

import random
import time
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import structlog
from google.protobuf.message import Message

from field_model import Team
from field_model.products import SHELF_CAP_COLORS
from teamserver import events as ev
from teamserver import team_link
from teamserver.dispatch import Dispatcher, DispatchEvents, TaskRecord, TaskStatus, Verdict
from teamserver.knowledge import KnowledgeBase
from teamserver.referee_view import Phase, RefereeView
from teamserver.reporting import PrepareBook, ReportBook
from teamserver.schedulers.base import Decision, ReportEntry, Scheduler
from teamserver.schedulers.exploration import ExplorationScheduler
from teamserver.schedulers.production import ProductionScheduler
from teamserver.schedulers.random_baseline import RandomBaselineScheduler
from teamserver.tasks import TaskKind
from teamserver.team_link_validation import Refused, check_message
from wireformat import timestamps
from wireformat.msgs.llsf_msgs import (
    BeaconSignal_pb2,
    ExplorationInfo_pb2,
    GameState_pb2,
    MachineInfo_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    RingInfo_pb2,
    RobotInfo_pb2,
)
from wireformat.msgs.rcll_team import PrsTask_pb2, TeamObservations_pb2

if TYPE_CHECKING:
    from teamserver.store.resume import Snapshot

log = structlog.get_logger("teamserver")

BELIEF_PERIOD = 1.0
"""Game seconds between TeamFieldBelief messages to the robots (sooner after a change, but not
more often than BELIEF_MIN_PERIOD)."""
BELIEF_MIN_PERIOD = 0.25
OBSERVATIONS = (
    TeamObservations_pb2.MachineObservation,
    TeamObservations_pb2.LightObservation,
    TeamObservations_pb2.ZoneObservation,
)


@dataclass(frozen=True)
class CoreSettings:
    team: Team
    team_name: str
    scheduler: str = "exploration"  # or "random"
    k: float = 0.5
    o_min: float = 25.0
    production: bool = True
    max_products: int = 2
    robot_timeout: float = 2.0
    robot_wall_silence: float = 0.0  # wall s a robot must also be silent to be lost (0: off)
    seed: int = 0
    report_period: float = 1.0
    report_repeats: int = 3
    prepare_period: float = 1.0
    cap_colors: dict[str, int] = field(default_factory=lambda: dict(SHELF_CAP_COLORS))


@dataclass
class _Answers:
    """What the next TeamLinkAck to one robot says."""

    observations: list[int] = field(default_factory=list)
    tasks: list[int] = field(default_factory=list)
    refused: list[TeamObservations_pb2.Refusal] = field(default_factory=list)


@dataclass
class CoreOutput:
    """What one tick sends: to single robots, to every robot, to the referee box."""

    to_robots: list[tuple[int, Message]] = field(default_factory=list)
    to_all_robots: list[Message] = field(default_factory=list)
    to_refbox: list[Message] = field(default_factory=list)


class TeamCore:
    def __init__(
        self,
        settings: CoreSettings,
        recorder: ev.MatchRecord | None = None,
        wall: Callable[[], float] = time.monotonic,
    ) -> None:
        self.settings = settings
        self.team = settings.team
        self.recorder = recorder
        self.view = RefereeView(settings.team, settings.team_name)
        self.kb = KnowledgeBase(
            settings.team, decay=settings.k if settings.scheduler != "random" else 0.0
        )
        rng = random.Random(settings.seed)
        self.exploration: ExplorationScheduler | RandomBaselineScheduler
        if settings.scheduler == "random":
            self.exploration = RandomBaselineScheduler(self.kb, rng)
        elif settings.scheduler == "exploration":
            self.exploration = ExplorationScheduler(self.kb, settings.o_min, rng)
        else:
            raise ValueError(f"unknown scheduler {settings.scheduler!r}")
        self.production = ProductionScheduler(
            self.view, dict(settings.cap_colors), max_products=settings.max_products
        )
        self.dispatcher = Dispatcher(
            self.exploration,
            settings.robot_timeout,
            wall=wall,
            min_wall_silence=settings.robot_wall_silence,
        )
        self.dispatcher.paused = True
        self.reports = ReportBook(settings.team, settings.report_period, settings.report_repeats)
        self.prepares = PrepareBook(settings.team, settings.prepare_period)
        self.seen: set[tuple[int, int]] = set()  # (robot, observation id) taken in
        self.arrival = 0
        self._acks: dict[int, _Answers] = defaultdict(_Answers)
        self.refused: Counter[str] = Counter()  # refused messages by RefusalReason name
        self._phase: int | None = None
        self._acked_machines: set[str] = set()
        self._belief_sent: tuple[float, int] = (float("-inf"), -1)  # (time, kb version)
        # what was taken in but is not durable yet -> how many re-sends wait for its ack
        self._uncommitted: dict[tuple[str, int, int], int] = {}
        self._store_refusals: dict[tuple[str, int, int], TeamObservations_pb2.Refusal] = {}

    @property
    def scheduler(self) -> Scheduler:
        return self.dispatcher.scheduler

    # -- recording helpers -----------------------------------------------------------------
    def _record(self, event: ev.MatchEvent) -> None:
        if self.recorder is not None:
            self.recorder.record(event)

    def _decide(self, now: float, kind: str, reason: str, **kw: Any) -> None:
        self._record(ev.DecisionMade(now, self.scheduler.name, kind, reason, **kw))

    # -- referee box -----------------------------------------------------------------------
    def on_refbox(self, msg: Message, now: float) -> None:
        """A message from the public or the team channel."""
        if isinstance(msg, GameState_pb2.GameState):
            self.view.on_game_state(msg)
            self._record(ev.GameStateHeard(
                (msg.team_cyan, msg.team_magenta), (msg.points_cyan, msg.points_magenta),
                self.view.game_time, msg.phase, msg.state,
            ))  # fmt: skip
            self._on_phase(now)
        elif isinstance(msg, ExplorationInfo_pb2.ExplorationInfo):
            before = (self.view.exploration_zones, self.view.signals)
            self.view.on_exploration_info(msg)
            if (self.view.exploration_zones, self.view.signals) != before:
                zones = {t: zs for t, zs in self.view.exploration_zones.items()}
                self.kb.set_exploration_info(zones, self.view.signals)
                self._record(ev.SignalsLearned(dict(self.view.signals)))
        elif isinstance(msg, MachineReport_pb2.MachineReportInfo):
            self.view.on_machine_report_info(msg)
            for machine in sorted(self.view.reported - self._acked_machines):
                self._acked_machines.add(machine)
                self._record(ev.ReportListed(machine, now))
        elif isinstance(msg, MachineInfo_pb2.MachineInfo):
            changed = self.view.on_machine_info(msg, now)
            if self.view.phase == Phase.PRODUCTION:
                for view in self.view.machines.values():
                    if view.zone is not None and view.name not in self.kb.certain:
                        self.kb.set_certain(view.name, view.zone)
            if changed:
                copies = tuple(replace(view) for view in changed)
                self._record(ev.MachinesChanged(copies, int(self.team)))
        elif isinstance(msg, RingInfo_pb2.RingInfo):
            before_costs = dict(self.view.ring_costs)
            self.view.on_ring_info(msg)
            if self.view.ring_costs != before_costs:
                self._record(ev.RingCostsChanged(dict(self.view.ring_costs)))
        elif isinstance(msg, OrderInfo_pb2.OrderInfo):
            before_orders = dict(self.view.orders)
            self.view.on_order_info(msg)
            changed_orders = [o for i, o in self.view.orders.items() if before_orders.get(i) != o]
            if changed_orders:
                self._record(ev.OrdersChanged(tuple(changed_orders), int(self.team)))
        elif isinstance(msg, RobotInfo_pb2.RobotInfo):
            before_robots = set(self.view.robots)
            self.view.on_robot_info(msg)
            if set(self.view.robots) != before_robots:
                log.info("referee box sees robots", robots=sorted(self.view.robots))
        elif isinstance(msg, BeaconSignal_pb2.BeaconSignal) and msg.number == 0:
            # the referee box's own beacon (robots' beacons on the team channel are not ours to
            # keep: the robots beacon to us over the team link)
            time_ns = timestamps.time_ns(msg.time)
            self._record(ev.RefboxBeaconHeard(msg.seq, time_ns, msg.peer_name, msg.team_name))

    def _on_phase(self, now: float) -> None:
        phase = self.view.phase
        if phase != self._phase:
            if phase in (Phase.PRE_GAME, Phase.SETUP) and self._phase in (
                Phase.EXPLORATION, Phase.PRODUCTION, Phase.POST_GAME,
            ):  # fmt: skip
                # one teamserver process (and store match) per game: the runner starts a new one.
                # A referee box restarted mid-game is the same game to us: we carry on, and what
                # it no longer lists is reported again (ReportBook)
                log.warning(
                    "the referee box started a new game: carrying on (restart the teamserver "
                    "for a new match)"
                )
            self._phase = phase
            self._record(ev.PhaseEntered(phase, finished=phase == Phase.POST_GAME))
            if phase == Phase.PRODUCTION and self.settings.production:
                # order windows are production game time: the referee box's clock restarts
                self.production.epoch = now - self.view.game_time
                self.dispatcher.replace_scheduler(self.production, now, "production phase")
                self._decide(now, "phase", "production: production scheduler")
            elif phase == Phase.EXPLORATION and self.scheduler is not self.exploration:
                self.dispatcher.replace_scheduler(self.exploration, now, "exploration phase")
            log.info("phase", phase=Phase.Name(phase), game_time=now)  # type: ignore[arg-type]
        playing = phase == Phase.EXPLORATION or (
            phase == Phase.PRODUCTION and self.settings.production
        )
        self.dispatcher.paused = not (playing and self.view.running)

    # -- robots ----------------------------------------------------------------------------
    def clock_set(self, since: float, shown: float, now: float) -> None:
        """A GameState set the match clock to ``now`` (it showed ``shown``; ``since``: right
        after the GameState before); see Dispatcher.game_state."""
        self.dispatcher.game_state(since, shown, now)

    def robot_connected(self, robot: int, now: float) -> None:
        self.dispatcher.link_up(robot, now)

    def robot_disconnected(self, robot: int, now: float) -> None:
        self.dispatcher.link_down(robot, now)
        log.info("robot link down", robot=robot, game_time=now)

    def on_robot(self, robot: int, msg: Message, now: float) -> None:
        """A message on robot ``robot``'s link (the link was attached by its beacon). A message
        that :func:`~teamserver.team_link_validation.check_message` refuses is counted, answered
        (an observation or a result, in the next TeamLinkAck) and raised for the link to log."""
        self._settle()
        try:
            check_message(msg, self.team, robot)
        except Refused as refused:
            self.refused[refused.reason_name] += 1
            if refused.answerable:
                self._acks[robot].refused.append(refused.refusal())
            raise
        if isinstance(msg, BeaconSignal_pb2.BeaconSignal):
            pose = (msg.pose.x, msg.pose.y, msg.pose.ori) if msg.HasField("pose") else None
            self.dispatcher.beacon(robot, now, msg.peer_name, pose)
            time_ns = timestamps.time_ns(msg.time)
            color = msg.team_color if msg.HasField("team_color") else None
            self._record(ev.RobotBeaconHeard(
                robot, msg.seq, time_ns, color, msg.peer_name, msg.team_name, pose
            ))  # fmt: skip
        elif isinstance(msg, PrsTask_pb2.PrsTask):
            self._on_result(robot, msg, now)
        elif isinstance(msg, OBSERVATIONS):
            self._on_observation(robot, msg, now)
        elif isinstance(msg, PrsTask_pb2.RobotCapabilities):
            kinds = team_link.kinds_of(msg)
            self.dispatcher.capabilities(robot, kinds)
            log.info("robot capabilities", robot=robot, kinds=sorted(k.value for k in kinds))

    def _on_result(self, robot: int, msg: PrsTask_pb2.PrsTask, now: float) -> None:
        result = team_link.result_of(msg)
        if result.robot != robot:
            raise team_link.TeamLinkError(f"robot {robot} sent a result as robot {result.robot}")
        verdict = self.dispatcher.result(result, now)
        key = ("result", robot, result.task_id)
        if verdict is not Verdict.ACCEPTED:
            if key in self._uncommitted:
                self._uncommitted[key] += 1  # a re-send of a result on its way to the record
                return
            self._decide(
                now, "stale", f"{verdict.value} result ignored", robot=robot, task_id=result.task_id
            )
            self._ack(robot, task=result.task_id)
            return
        task = self.dispatcher.tasks[result.task_id]
        log.info(
            "task result", robot=robot, task=task.task_id, success=result.success,
            reason=result.reason.name, game_time=now,
        )  # fmt: skip
        if self.recorder is None:
            self._ack(robot, task=result.task_id)
            return
        self._uncommitted[key] = 0
        self.recorder.record(ev.ResultAccepted(robot, task.task_id, task.status, task.result, now))

    def _on_observation(self, robot: int, msg: Message, now: float) -> None:
        sender, oid, sighting = team_link.sighting_of(msg)
        if sender != robot:
            raise team_link.TeamLinkError(f"robot {robot} sent an observation as robot {sender}")
        key = ("observation", robot, oid)
        refusal = self._store_refusals.get(key)
        if refusal is not None:  # a re-send of one the store refused
            self._acks[robot].refused.append(refusal)
            return
        if (robot, oid) in self.seen:  # a re-send of something taken in already
            if key in self._uncommitted:
                self._uncommitted[key] += 1  # acknowledged when the first copy is durable
            else:
                self._ack(robot, observation=oid)
            return
        self.seen.add((robot, oid))
        self.kb.add(sighting)
        self.arrival += 1
        if self.recorder is None:
            self._ack(robot, observation=oid)
            return
        pose = getattr(msg, "pose", None)
        light = isinstance(msg, TeamObservations_pb2.LightObservation)
        wall = msg.observationTimeAbsolut if msg.HasField("observationTimeAbsolut") else None  # type: ignore[attr-defined]
        self._uncommitted[key] = 0
        self.recorder.record(ev.ObservationAccepted(
            self.arrival, oid, sighting,
            pose=(pose.x, pose.y, pose.ori) if pose is not None and msg.HasField("pose") else None,
            machine_type=(msg.machineType or None) if light else None,  # type: ignore[attr-defined]
            intern_id=msg.internId if light and msg.HasField("internId") else None,  # type: ignore[attr-defined]
            robot_wall_time=None if wall is None else timestamps.seconds(wall),
        ))  # fmt: skip

    def _ack(self, robot: int, observation: int | None = None, task: int | None = None) -> None:
        """Queue an acknowledgement for the next tick."""
        if observation is not None:
            self._acks[robot].observations.append(observation)
        if task is not None:
            self._acks[robot].tasks.append(task)

    def _settle(self) -> None:
        """Acknowledge what the record made durable, each copy the robot sent; answer what it
        refused as refused, now and on every re-send (the robot stops sending it)."""
        if self.recorder is None:
            return
        for settled in self.recorder.settled():
            event = settled.event
            if isinstance(event, ev.ObservationAccepted):
                key = ("observation", event.robot, event.observation_id)
                observation, task = event.observation_id, None
            else:
                key, observation, task = ("result", event.robot, event.task_id), None, event.task_id
            copies = 1 + self._uncommitted.pop(key, 0)
            if settled.refused is None:
                for _ in range(copies):
                    self._ack(event.robot, observation, task)
                continue
            why = settled.refused
            refused = Refused(TeamObservations_pb2.STORE_REFUSED, why, observation, task)
            self.refused[refused.reason_name] += 1
            refusal = self._store_refusals[key] = refused.refusal()
            self._acks[event.robot].refused.extend([refusal] * copies)

    # -- the tick --------------------------------------------------------------------------
    def tick(self, now: float) -> CoreOutput:
        self._settle()
        out = CoreOutput()
        events = self.dispatcher.tick(now)
        self._dispatched(events, now, out)
        if self.view.phase == Phase.EXPLORATION:
            entries = self.scheduler.reports(now) if self.scheduler is self.exploration else []
            for entry in entries:
                log.info(
                    "report",
                    machine=entry.machine,
                    zone=entry.zone,
                    type=entry.type,
                    reason=entry.reason,
                )
                self._decide(
                    now,
                    "report",
                    entry.reason,
                    detail={"machine": entry.machine, "zone": entry.zone, "type": entry.type},
                )
                self._record(ev.ReportSent(entry, now))
            self.reports.add(entries)
            report = self.reports.due(now, self.view.reported)
            if self.reports.resent:
                log.warning(
                    "reports sent again: the referee box no longer lists them",
                    machines=self.reports.resent, game_time=now,
                )  # fmt: skip
                self.reports.resent = []
            if report is not None:
                out.to_refbox.append(report)
        live = {t.task_id for t in self.dispatcher.running()}
        prepares, outcomes = self.prepares.due(now, self.view, live)
        out.to_refbox.extend(prepares)
        for outcome in outcomes:
            p = outcome.pending
            state = None if outcome.state is None else outcome.state.value
            self._record(ev.PrepareSettled(p.prepare, p.first_sent, p.sends, state, now))
        sent_at, version = self._belief_sent
        changed = self.kb.version != version
        if (changed and now - sent_at >= BELIEF_MIN_PERIOD) or now - sent_at >= BELIEF_PERIOD:
            self._belief_sent = (now, self.kb.version)
            out.to_all_robots.append(team_link.field_belief_message(self.kb, now))
        for robot in sorted(self._acks):
            a = self._acks[robot]
            if a.observations or a.tasks or a.refused:
                ack = team_link.ack_message(robot, a.observations, a.tasks, a.refused)
                out.to_robots.append((robot, ack))
        self._acks.clear()
        return out

    def _dispatched(self, events: DispatchEvents, now: float, out: CoreOutput) -> None:
        rec = self.recorder
        for robot in events.lost:
            record = self.dispatcher.robot(robot)
            log.warning(
                "robot lost",
                robot=robot,
                game_time=now,
                last_beacon=record.last_beacon,
                confirmed=self.dispatcher.confirmed,
                link_up=record.connected,
            )
            self._decide(now, "lost", "robot silent or link down", robot=robot)
        for robot in events.attached:
            log.info("robot attached", robot=robot, game_time=now)
        assigned = {a.task.task_id for a in events.assignments}
        for task in events.changed:
            if rec is None:
                continue
            if task.task_id in assigned:
                rec.record(ev.TaskAssigned(
                    task.task_id, task.robot, self.scheduler.name, task.decision, task.sent_at,
                    task.status,
                ))  # fmt: skip
            else:
                rec.record(ev.TaskStatusChanged(task.task_id, task.status, task.result, now))
            if task.status is TaskStatus.REQUEUED and task not in events.expired:
                self._decide(now, "requeue", "robot lost", robot=task.robot, task_id=task.task_id)
        for task in events.expired:
            log.warning(
                "task deadline missed: re-queued", robot=task.robot, task=task.task_id,
                what=task.decision.spec.describe(), game_time=now,
            )  # fmt: skip
            self._decide(now, "deadline", "deadline missed", robot=task.robot, task_id=task.task_id)
        for task in events.resent:
            log.info("task sent again", robot=task.robot, task=task.task_id, game_time=now)
            self._decide(
                now, "resend", "robot attached again", robot=task.robot, task_id=task.task_id
            )
            message = team_link.task_message(
                self.team, task.task_id, task.robot, task.decision.spec
            )
            out.to_robots.append((task.robot, message))
        for cancel in events.cancels:
            out.to_robots.append(
                (cancel.robot, team_link.cancel_message(self.team, cancel.task_id, cancel.robot))
            )
            self._decide(now, "cancel", cancel.reason, robot=cancel.robot, task_id=cancel.task_id)
        for a in events.assignments:
            task = a.task
            d = task.decision
            log.info(
                "task", robot=task.robot, task=task.task_id, what=d.spec.describe(),
                reason=d.reason, game_time=now,
            )  # fmt: skip
            self._decide(
                now,
                "task",
                d.reason,
                robot=task.robot,
                task_id=task.task_id,
                detail={"task": d.spec.describe()},
            )
            out.to_robots.append(
                (task.robot, team_link.task_message(self.team, task.task_id, task.robot, d.spec))
            )
            for prepare in d.prepares:
                self.prepares.add(prepare, task.task_id, now)
                self._record(ev.PrepareSent(prepare, task.task_id, now))

    # -- restart ---------------------------------------------------------------------------
    def restore(self, snapshot: Snapshot, now: float) -> None:
        """Resume a match from the store (:class:`teamserver.store.store.Snapshot`): the
        knowledge base from the committed observations, the reports sent (never proposed again;
        those MachineReportInfo had not listed yet go out again unchanged),
        the task ids used, and the tasks in flight: exploration tasks wait ``robot_timeout``
        for their robot to come back with the result, production tasks are withdrawn (their
        plans are not persisted; the robot is told to cancel when it comes back)."""
        for robot, oid, sighting in snapshot.sightings:
            self.seen.add((robot, oid))
            self.kb.add(sighting)
        self.arrival = snapshot.max_arrival
        for machine, zone, type_string in snapshot.reports:
            self.exploration.proposed_reports.restore(machine, zone, type_string)
        # the same entries again until MachineReportInfo lists them (identical content: the
        # referee box scores each field once, so this cannot report a machine differently)
        self.reports.add(
            [ReportEntry(m, z, t, "re-sent after restart") for m, z, t in snapshot.unlisted_reports]
        )
        self.dispatcher.reserve_ids(snapshot.max_task_id)
        for stored in snapshot.tasks:
            if stored.status is not TaskStatus.RUNNING:
                continue
            spec = stored.spec
            decision = Decision(spec, stored.reason, stored.key, robot=stored.pinned_robot)
            record = TaskRecord(stored.task_id, stored.robot, decision, now)
            if stored.scheduler in ("exploration", "random") and spec.kind is TaskKind.EXPLORE:
                if spec.zone is not None:
                    self.kb.schedule(spec.zone)
                self.dispatcher.restore_task(record, now)
                self.dispatcher.robot(stored.robot).connected = True  # until it is seen again
            else:
                record.status = TaskStatus.REQUEUED
                self.dispatcher.restore_task(record, now)
        log.info(
            "resumed match", observations=len(snapshot.sightings), reports=len(snapshot.reports),
            tasks=len(snapshot.tasks),
        )  # fmt: skip
