"""The referee box core: an I/O-free state machine in the style of h11/aioquic.

The network shell feeds it every received message with its origin and the clock's time, and
calls :meth:`RefereeBox.tick` every 40 ms of that clock (wall clock, or simulator time fed
from SimTimeSync; the core never reads a clock). Both return the effects to carry out:
messages to send, team-channel re-keying, log lines. Game time advances only by clock
differences between ticks while the game RUNS in SETUP, EXPLORATION or PRODUCTION, so the
same game plays at any speed-up.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from typing import Any

from google.protobuf.message import Message

from field_model import (
    MachineType,
    RulesProfile,
    Team,
    machine_team,
    machine_type,
    profile,
)
from refbox_emulator import constants as c
from refbox_emulator import messages as m
from refbox_emulator.broadcasts import Broadcasts
from refbox_emulator.config import EmulatorConfig, MachineDriver
from refbox_emulator.delivery import DeliveryDesk, DeliveryOutcome, DeliveryReport, DeliveryVerdict
from refbox_emulator.exploration import ExplorationRecords
from refbox_emulator.game_flow import GameFlow, PhaseChange
from refbox_emulator.game_state import GameState, Phase
from refbox_emulator.lights import ALL_OFF, ALL_ON, GREEN_BLINK, RED_BLINK, light_code_lights
from refbox_emulator.machine_model import DurationRange, MachineModel, MachineModelError
from refbox_emulator.machines import Machine, MachineEffects, MpsEvent
from refbox_emulator.orders import GameOrders
from refbox_emulator.outgoing import (
    ALL_TCP,
    Effect,
    FromUdp,
    LogEntry,
    Origin,
    Outgoing,
    RekeyTeamChannel,
    TcpClient,
)
from refbox_emulator.parameters import GameParameters, generate_parameters
from refbox_emulator.placement import machine_poses, pair_of
from refbox_emulator.products import Product, Workpiece
from refbox_emulator.report import GameHistory, GameReport
from refbox_emulator.robots import RobotNotices, RobotRegistry
from refbox_emulator.scoring import Award, PointEvent, Scoreboard
from wireformat.msgs.llsf_msgs import (
    BeaconSignal_pb2,
    GameInfo_pb2,
    GameState_pb2,
    MachineCommands_pb2,
    MachineInstructions_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    RobotCommands_pb2,
    SimTimeSync_pb2,
)

_TCP_ONLY = (
    GameState_pb2.SetGameState,
    GameState_pb2.SetGamePhase,
    GameInfo_pb2.SetTeamName,
    OrderInfo_pb2.SetOrderDelivered,
    OrderInfo_pb2.SetOrderDeliveredByColor,
    MachineCommands_pb2.SetMachineState,
    MachineCommands_pb2.MachineAddBase,
    RobotCommands_pb2.SetRobotMaintenance,
    SimTimeSync_pb2.SimTimeSync,
)
_SIMULATOR_MESSAGES = (
    MachineCommands_pb2.SetMachineState,
    MachineCommands_pb2.MachineAddBase,
    OrderInfo_pb2.SetOrderDeliveredByColor,
)


#: Longest team name accepted (names in the league are short; GameState carries them often).
MAX_TEAM_NAME = 64


def team_name_problem(name: str) -> str | None:
    """Why a team name cannot be set, or None: printable characters only, at most 64."""
    if len(name) > MAX_TEAM_NAME:
        return f"team name of {len(name)} characters (at most {MAX_TEAM_NAME})"
    if not name.isprintable():
        return "team name with control or unassigned characters"
    return None


class RefereeBox:
    """The 2016 referee box: game flow, exploration, production, robots and what it sends.

    Read-only views for the shell and tests: ``flow`` (state, phase, game time), ``params``,
    ``machines``, ``orders``, ``scoreboard``, ``exploration``, ``robots``, ``team_names``,
    ``driver``.
    """

    def __init__(
        self, config: EmulatorConfig | None = None, rules: RulesProfile | None = None
    ) -> None:
        self.config = config or EmulatorConfig()
        self.rules = rules or profile(self.config.rules_profile)
        self._rng = random.Random(self.config.seed)
        # A stream of its own, so processing times never change the next game's field.
        self._model_rng = random.Random(f"{self.config.seed}/model")
        self._last_tick: float | None = None
        # TCP clients that sent SimTimeSync: simulators, which get MachineInfo on every change
        self.simulator_clients: set[int] = set()
        self._handlers: dict[type[Message], Callable[[Any, Origin, float, list[Effect]], None]] = {
            BeaconSignal_pb2.BeaconSignal: self._on_beacon,
            MachineReport_pb2.MachineReport: self._on_machine_report,
            MachineInstructions_pb2.PrepareMachine: self._on_prepare,
            GameState_pb2.SetGameState: self._on_set_game_state,
            GameState_pb2.SetGamePhase: self._on_set_game_phase,
            GameInfo_pb2.SetTeamName: self._on_set_team_name,
            MachineCommands_pb2.SetMachineState: self._on_set_machine_state,
            MachineCommands_pb2.MachineAddBase: self._on_add_base,
            OrderInfo_pb2.SetOrderDeliveredByColor: self._on_delivered_by_color,
            OrderInfo_pb2.SetOrderDelivered: self._on_delivered_by_id,
            RobotCommands_pb2.SetRobotMaintenance: self._on_robot_maintenance,
            SimTimeSync_pb2.SimTimeSync: self._on_sim_time,
        }
        self.broadcasts = Broadcasts(self)
        self._boot()

    # -- boot and parameterisation -----------------------------------------------------------

    def _boot(self) -> None:
        """INIT -> WAIT_START, PRE_GAME, all lights on; a fresh parameterisation (drawn now;
        nothing of it is visible before the game leaves PRE_GAME, so this equals drawing it
        at the start)."""
        strict = self.config.strict
        self.flow = GameFlow(self.rules, overtime_on_zero_tie=not strict.no_overtime_on_zero_tie)
        self.team_names: dict[Team, str] = {Team.CYAN: "", Team.MAGENTA: ""}
        self.scoreboard = Scoreboard(collapse_identical_events=not strict.distinct_point_events)
        self.history = GameHistory()
        self.robots = RobotRegistry(self.rules)
        self.params: GameParameters = (
            self.config.fixture.to_parameters()
            if self.config.fixture
            else generate_parameters(self._rng)
        )
        p = self.params
        self.poses = machine_poses(p.zones, p.cyan_yaw_deg)
        self.machines: dict[str, Machine] = {}
        for name, zone in p.zones.items():
            mtype = machine_type(name)
            pair = pair_of(name)
            machine = Machine(
                name,
                machine_team(name),
                mtype,
                zone,
                ring_colors=p.rs_colors.get(pair, ()),
                ring_costs=p.ring_costs,
                down=p.down_periods.get(pair),
            )
            machine.rerun_entry_after_down = not strict.down_resume_without_entry_actions
            machine.lights = ALL_ON
            self.machines[name] = machine
        self.orders = GameOrders(p.orders)
        self.desk = DeliveryDesk(self.orders, p.ring_costs)
        self.exploration = ExplorationRecords(p.zones, p.type_strings)
        self.driver = self.config.machine_driver
        self.model: MachineModel | None = None
        if self.driver in (MachineDriver.AUTO, MachineDriver.INTERNAL):
            self.model = self._new_model()
        self._set_instant_processing(self.driver is MachineDriver.SIMULATOR)
        self._points = {Team.CYAN: 0, Team.MAGENTA: 0}
        self.broadcasts.reset(self._last_tick or 0.0)

    def _new_model(self) -> MachineModel:
        t = self.config.processing_times
        return MachineModel(
            types={name: mach.type for name, mach in self.machines.items()},
            durations={
                MachineType.BS: DurationRange(*t.bs),
                MachineType.RS: DurationRange(*t.rs),
                MachineType.CS: DurationRange(*t.cs),
                MachineType.DS: DurationRange(*t.ds),
            },
            shelf_caps={
                f"{team.prefix}-{pair}": color
                for team in Team
                for pair, color in self.config.shelf_caps.items()
            },
            rng=self._model_rng,
        )

    def _set_instant_processing(self, instant: bool) -> None:
        for machine in self.machines.values():
            machine.instant_processing = instant

    # -- the API the shell calls -------------------------------------------------------------

    def handle(self, message: Message, origin: Origin, now: float) -> list[Effect]:
        """Process one received message. Never raises for bad peer input: what the refbox
        would drop is dropped, with a log entry."""
        out: list[Effect] = []
        handler = self._handlers.get(type(message))
        name = message.DESCRIPTOR.full_name
        if handler is None:
            out.append(LogEntry("debug", "message ignored", {"type": name}))
        elif not message.IsInitialized():
            out.append(
                LogEntry("warning", "message without required fields dropped", {"type": name})
            )
        elif isinstance(message, _TCP_ONLY) and not isinstance(origin, TcpClient):
            out.append(
                LogEntry("warning", "TCP-only message received by UDP ignored", {"type": name})
            )
        else:
            if isinstance(message, _SIMULATOR_MESSAGES):
                self._simulator_seen(out)
            handler(message, origin, now, out)
        return out

    def client_connected(self, client: int) -> list[Effect]:
        """A TCP client connected: it gets VersionInfo and GameInfo at once."""
        v = self.config.version
        dest = TcpClient(client)
        return [
            Outgoing(dest, m.version_msg(v.major, v.minor, v.micro, v.string)),
            Outgoing(dest, m.game_info_msg(self.config.known_teams)),
        ]

    def client_disconnected(self, client: int) -> None:
        """A TCP client went away."""
        self.simulator_clients.discard(client)

    def tick(self, now: float, wall: float | None = None) -> list[Effect]:
        """Advance the game to the clock time ``now``; call every 40 ms of the clock. Behaving
        as the real refbox, the periodic messages go by the wall time ``wall`` (as its timer's
        ``(time)`` fact), not by the game clock."""
        out: list[Effect] = []
        self._last_tick = now
        # Score first: GameState shows what was recomputed here, one tick late (quirk 9).
        self._points = {team: self.scoreboard.score(team) for team in Team}
        self.flow.advance(now)
        change = self.flow.due_change(self._points[Team.CYAN], self._points[Team.MAGENTA])
        if change is not None:
            self._apply_change(change, out)
        flow = self.flow
        if (
            flow.phase is Phase.SETUP
            and flow.running
            and flow.game_time >= c.SETUP_WARNING_TIME
            and not flow.setup_warning_sent
        ):
            flow.setup_warning_sent = True
            self._attention(out, None, "Setup phase ends in 30 seconds")
        if self.flow.phase is Phase.PRODUCTION and self.flow.running:
            self._production_tick(out)
        notices = RobotNotices()
        self.robots.tick(now, self.flow.continuous_time, notices)
        self._robot_notices(notices, out)
        self.broadcasts.send_due(wall if self.config.real and wall is not None else now, out)
        return out

    def game_report(self) -> GameReport:
        """The game so far (complete after POST_GAME)."""
        return GameReport.of(
            self.scoreboard,
            self.history,
            self.team_names,
            self.flow.phase,
            self.flow.game_time,
            self.flow.overtime,
            self.config.seed,
            self.config.fixture is not None,
        )

    @property
    def points(self) -> dict[Team, int]:
        """The score as GameState shows it (recomputed at the start of each tick)."""
        return dict(self._points)

    # -- the emulator's machine model (games without a simulator) ----------------------------

    def put_workpiece(self, machine: str, workpiece: Workpiece) -> list[Effect]:
        """A workpiece placed at a station's input (raises MachineModelError if impossible)."""
        report = self._require_model().put(machine, workpiece)
        out: list[Effect] = []
        self._machine_event(machine, report.event, out)
        return out

    def take_workpiece(self, machine: str) -> tuple[Workpiece, list[Effect]]:
        """The workpiece at a station's output, taken away."""
        workpiece, report = self._require_model().take(machine)
        out: list[Effect] = []
        self._machine_event(machine, report.event, out)
        return workpiece, out

    def take_from_shelf(self, machine: str) -> Workpiece:
        """A clear base with a cap from a cap station's shelf."""
        return self._require_model().take_from_shelf(machine)

    def feed_slide(self, machine: str, workpiece: Workpiece) -> list[Effect]:
        """A base put on a ring station's slide."""
        self._require_model().feed_slide(machine, workpiece)
        out: list[Effect] = []
        self._add_base(machine, out)
        return out

    def _require_model(self) -> MachineModel:
        if self.model is None:
            raise MachineModelError(f"no machine model: machines are driven by {self.driver.value}")
        return self.model

    def _simulator_seen(self, out: list[Effect]) -> None:
        if self.driver is MachineDriver.AUTO:
            self.driver, self.model = MachineDriver.SIMULATOR, None
            self._set_instant_processing(True)
            out.append(LogEntry("info", "simulator drives the machines"))

    # -- phases ------------------------------------------------------------------------------

    def _apply_change(self, change: PhaseChange, out: list[Effect]) -> None:
        if change.overtime_started:
            self.flow.overtime = True
            self._attention(out, None, "Entering over-time")
            return
        self._enter_phase(change.phase, out)
        if change.game_over:
            self.flow.state = GameState.PAUSED
            self._attention(out, None, "Game over")

    def _enter_phase(self, phase: Phase, out: list[Effect]) -> None:
        self.flow.enter(phase)
        if phase is Phase.SETUP:
            self._attention(out, None, "Starting setup phase")
        elif phase is Phase.EXPLORATION:
            for name in self.machines:
                self._show_exploration_lights(name)
            self.broadcasts.exploration_started()
        elif phase is Phase.PRODUCTION:
            for machine in self.machines.values():
                machine.lights = machine.state_lights()
            self.broadcasts.production_started()
        elif phase is Phase.POST_GAME:
            for machine in self.machines.values():
                machine.lights = RED_BLINK
        out.append(LogEntry("info", "phase", {"phase": phase.name}))

    def _show_exploration_lights(self, name: str) -> None:
        """A machine's exploration signal: blink verdict if its report is complete, else its
        pattern."""
        record = self.exploration.records.get(name)
        machine = self.machines[name]
        if record is not None and record.complete:
            machine.lights = GREEN_BLINK if record.correct else RED_BLINK
        else:
            machine.lights = light_code_lights(self.params.light_codes[pair_of(name)])

    def _on_set_game_state(
        self, msg: GameState_pb2.SetGameState, origin: Origin, now: float, out: list[Effect]
    ) -> None:
        state = GameState(msg.state)
        flow = self.flow
        if state is GameState.INIT:
            for team in Team:
                if self.team_names[team]:
                    out.append(RekeyTeamChannel(team, None, self.config.team_cipher))
            self._boot()
            out.append(LogEntry("info", "reset to boot state"))
            return
        previous, flow.state = flow.state, state
        if state is GameState.RUNNING and flow.phase is Phase.PRE_GAME:
            training = not any(self.team_names.values())
            self._enter_phase(Phase.EXPLORATION if training else Phase.SETUP, out)
        elif flow.phase is Phase.EXPLORATION and previous is not state:
            for name, machine in self.machines.items():
                if state is GameState.PAUSED:
                    machine.lights = ALL_OFF
                elif state is GameState.RUNNING:
                    self._show_exploration_lights(name)

    def _on_set_game_phase(
        self, msg: GameState_pb2.SetGamePhase, origin: Origin, now: float, out: list[Effect]
    ) -> None:
        self._enter_phase(Phase(msg.phase), out)

    def _on_set_team_name(
        self, msg: GameInfo_pb2.SetTeamName, origin: Origin, now: float, out: list[Effect]
    ) -> None:
        team = Team(msg.team_color)
        problem = team_name_problem(msg.team_name)
        if problem is not None:
            out.append(LogEntry("warning", "SetTeamName ignored", {"reason": problem}))
            return
        self.team_names[team] = msg.team_name
        out.append(
            RekeyTeamChannel(team, self.config.key_for(msg.team_name), self.config.team_cipher)
        )

    def _on_sim_time(
        self, msg: SimTimeSync_pb2.SimTimeSync, origin: Origin, now: float, out: list[Effect]
    ) -> None:
        # The shell turns SimTimeSync into the clock it passes as ``now``; the engine only
        # notes who the simulators are (see Broadcasts.push_machine_changes).
        if isinstance(origin, TcpClient) and self.config.sim_link_extensions:
            self.simulator_clients.add(origin.client)

    # -- exploration -------------------------------------------------------------------------

    def _on_machine_report(
        self, msg: MachineReport_pb2.MachineReport, origin: Origin, now: float, out: list[Effect]
    ) -> None:
        if self.flow.phase is not Phase.EXPLORATION:
            out.append(LogEntry("info", "machine report outside exploration dropped"))
            return
        team = Team(msg.team_color)
        if self.config.strict.exploration_reports_own_channel_only and (
            not isinstance(origin, FromUdp) or origin.channel.team is not team
        ):
            out.append(LogEntry("warning", "machine report not on the team's channel dropped"))
            return
        outcome = self.exploration.report(team, m.report_entries(msg))
        for award in outcome.awards:
            self._award(award, Phase.EXPLORATION, self.flow.game_time)
        for name, correct in outcome.completed.items():
            # At once, also while paused (the others stay dark then).
            self.machines[name].lights = GREEN_BLINK if correct else RED_BLINK

    # -- production --------------------------------------------------------------------------

    def _production_tick(self, out: list[Effect]) -> None:
        t = self.flow.game_time
        for order in self.orders.activate_due(t):
            self.history.order_activated(order.id, t)
            self.broadcasts.orders_changed()
        fx = MachineEffects()
        for machine in self.machines.values():
            machine.tick(t, fx)
        self._flush(fx, out)
        if self.model is not None:
            for report in self.model.due(t):
                self._machine_event(report.machine, report.event, out)
                if (
                    report.event is MpsEvent.PROCESSED
                    and self.machines[report.machine].type is MachineType.DS
                ):
                    self._deliver_workpiece(report.machine, report.workpiece, out)
        for verdict in self.desk.rejudge(t):
            self._judged(verdict, t, out)

    def _on_prepare(
        self,
        msg: MachineInstructions_pb2.PrepareMachine,
        origin: Origin,
        now: float,
        out: list[Effect],
    ) -> None:
        if self.flow.phase is not Phase.PRODUCTION or not self.flow.running:
            out.append(LogEntry("info", "prepare outside running production dropped"))
            return
        channel_team = origin.channel.team if isinstance(origin, FromUdp) else None
        if channel_team is None:
            out.append(LogEntry("warning", "prepare not on a team channel dropped"))
            return
        team = Team(msg.team_color)
        if team is not channel_team:
            self._attention(
                out, channel_team, f"Prepare for {msg.machine} with team {team.name} denied"
            )
            return
        machine = self.machines.get(msg.machine)
        if machine is None or machine.team is not team:
            self._attention(
                out, team, f"Prepare for {msg.machine}: not a machine of team {team.name}"
            )
            return
        fx = MachineEffects()
        t = self.flow.game_time
        accepted = machine.prepare(m.instruction_for(machine.type, msg), t, fx)
        if not accepted and self.config.strict.prepare_busy_machine_breaks:
            machine.break_down(f"{machine.name}: prepared while {machine.state.value}", t, fx)
        self._flush(fx, out)

    def _on_set_machine_state(
        self,
        msg: MachineCommands_pb2.SetMachineState,
        origin: Origin,
        now: float,
        out: list[Effect],
    ) -> None:
        if msg.machine_name not in self.machines:
            out.append(
                LogEntry(
                    "warning", "SetMachineState for unknown machine", {"machine": msg.machine_name}
                )
            )
            return
        try:
            event = MpsEvent(msg.state)
        except ValueError:
            return  # IDLE: a PLC state, not an event
        self._machine_event(msg.machine_name, event, out)

    def _machine_event(self, name: str, event: MpsEvent, out: list[Effect]) -> None:
        """An MPS event: applied in a running production, held back while paused (the
        refbox's rules fire when the game runs again), dropped outside production."""
        machine = self.machines[name]
        if self.flow.phase is not Phase.PRODUCTION:
            out.append(
                LogEntry("info", "machine event outside production dropped", {"machine": name})
            )
            return
        if not self.flow.running:
            machine.deferred.append(event)
            return
        fx = MachineEffects()
        machine.mps_event(event, self.flow.game_time, fx)
        self._flush(fx, out)

    def _on_add_base(
        self, msg: MachineCommands_pb2.MachineAddBase, origin: Origin, now: float, out: list[Effect]
    ) -> None:
        machine = self.machines.get(msg.machine_name)
        if machine is None or machine.type is not MachineType.RS:
            out.append(
                LogEntry(
                    "warning",
                    "MachineAddBase for a machine without slide",
                    {"machine": msg.machine_name},
                )
            )
            return
        self._add_base(machine.name, out)

    def _add_base(self, name: str, out: list[Effect]) -> None:
        if self.flow.phase is not Phase.PRODUCTION:
            out.append(LogEntry("info", "slide base outside production dropped", {"machine": name}))
            return
        fx = MachineEffects()
        self.machines[name].add_base(self.flow.game_time, fx)
        self._flush(fx, out)

    def _flush(self, fx: MachineEffects, out: list[Effect]) -> None:
        """Carry out what machine transitions asked for."""
        t = self.flow.game_time
        for award in fx.awards:
            self._award(award, Phase.PRODUCTION, t)
        for team, text in fx.attentions:
            self._attention(out, team, text)
        self.history.machine_changes.extend(fx.changes)
        if self.model is not None:
            for cmd in fx.commands:
                self.model.command(cmd, t, self.machines[cmd.machine].holds_cap)

    # -- deliveries --------------------------------------------------------------------------

    def _on_delivered_by_color(
        self,
        msg: OrderInfo_pb2.SetOrderDeliveredByColor,
        origin: Origin,
        now: float,
        out: list[Effect],
    ) -> None:
        team = Team(msg.team_color)
        product = m.product_of(msg.base_color, msg.ring_colors, msg.cap_color)
        self._deliver(team, product, out)

    def _deliver_workpiece(self, ds: str, workpiece: Workpiece | None, out: list[Effect]) -> None:
        product = workpiece.as_product() if workpiece is not None else None
        self._deliver(self.machines[ds].team, product, out)

    def _deliver(self, team: Team, product: Product | None, out: list[Effect]) -> None:
        if self.flow.phase is not Phase.PRODUCTION or not self.flow.running:
            out.append(LogEntry("info", "delivery outside running production dropped"))
            return
        if product is None:
            self._attention(out, team, "Invalid Order delivered")
            return
        t = self.flow.game_time
        gate = self.machines[f"{team.prefix}-DS"].consume_gate()
        verdict = self.desk.submit(DeliveryReport(team, t, gate, product=product), t)
        self._judged(verdict, t, out)

    def _on_delivered_by_id(
        self, msg: OrderInfo_pb2.SetOrderDelivered, origin: Origin, now: float, out: list[Effect]
    ) -> None:
        if self.flow.phase is not Phase.PRODUCTION or not self.flow.running:
            out.append(LogEntry("info", "delivery outside running production dropped"))
            return
        t = self.flow.game_time
        report = DeliveryReport(Team(msg.team_color), t, 0, order_id=msg.order_id)
        self._judged(self.desk.submit(report, t), t, out)

    def _judged(self, verdict: DeliveryVerdict, t: float, out: list[Effect]) -> None:
        self.history.delivery_judged(verdict, t)
        if verdict.outcome is DeliveryOutcome.INVALID:
            self._attention(out, verdict.report.team, "Invalid Order delivered")
        for award in verdict.awards:
            # Stamped with the delivery time, also when a pending report is decided later.
            self._award(award, Phase.PRODUCTION, verdict.report.game_time)
        if verdict.awards:
            self.broadcasts.orders_changed()

    # -- robots ------------------------------------------------------------------------------

    def _on_beacon(
        self, msg: BeaconSignal_pb2.BeaconSignal, origin: Origin, now: float, out: list[Effect]
    ) -> None:
        if msg.team_name == m.REFBOX_TEAM_NAME and msg.peer_name == m.REFBOX_PEER_NAME:
            self._attention(out, None, "Another refbox is sending beacons")
            return
        host = origin.host if isinstance(origin, FromUdp) else ""
        notices = RobotNotices()
        self.robots.beacon(m.beacon_of(msg, host), now, notices)
        self._robot_notices(notices, out)

    def _on_robot_maintenance(
        self,
        msg: RobotCommands_pb2.SetRobotMaintenance,
        origin: Origin,
        now: float,
        out: list[Effect],
    ) -> None:
        notices = RobotNotices()
        self.robots.set_maintenance(
            Team(msg.team_color),
            msg.robot_number,
            msg.maintenance,
            self.flow.continuous_time,
            notices,
        )
        self._robot_notices(notices, out)

    def _robot_notices(self, notices: RobotNotices, out: list[Effect]) -> None:
        for team, text in notices.attentions:
            self._attention(out, team, text)
        if notices.new_robot:
            self.broadcasts.robot_appeared()

    # -- output ------------------------------------------------------------------------------

    def _award(self, award: Award, phase: Phase, game_time: float) -> None:
        self.scoreboard.award(PointEvent(award.team, phase, game_time, award.points, award.reason))

    def _attention(self, out: list[Effect], team: Team | None, text: str) -> None:
        # Attention messages go to TCP clients only; robots never get them.
        out.append(Outgoing(ALL_TCP, m.attention_msg(text, team)))
