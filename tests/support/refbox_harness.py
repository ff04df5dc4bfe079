"""Test harness: builds the messages of the scenario stimuli of rules-2016.md section 8 and
drives a RefereeBox with a 40 ms clock by direct calls (:class:`Game`, no sockets); the same
scenarios run over real sockets with ``netgame.NetworkGame`` (both are :class:`GameBase`)."""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Iterable
from functools import cache
from pathlib import Path
from typing import Protocol, TypeVar

from google.protobuf.message import Message

from field_model import MachineState, RulesProfile, Team
from refbox_emulator import (
    ALL_TCP,
    Channel,
    Destination,
    Effect,
    EmulatorConfig,
    FromUdp,
    MachineDriver,
    Origin,
    Outgoing,
    Phase,
    RefereeBox,
    TcpClient,
    load_fixture,
)
from refbox_emulator.products import BaseColor, CapColor, RingColor
from wireformat.msgs.llsf_msgs import (
    AttentionMessage_pb2,
    BeaconSignal_pb2,
    GameInfo_pb2,
    GameState_pb2,
    MachineCommands_pb2,
    MachineInstructions_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    RobotCommands_pb2,
    Time_pb2,
)

F16_PATH = Path(__file__).resolve().parents[2] / "refbox_emulator" / "fixtures" / "f16.yaml"
TICK = 0.04
MAX_CLOCK = 10_000.0
"""Clock time after which ``run_until`` gives up."""
SHELL = TcpClient(1)
M = TypeVar("M", bound=Message)


@cache
def f16_fixture():
    return load_fixture(F16_PATH)


def f16_config(**overrides: object) -> EmulatorConfig:
    """F16 with every MPS event sent by hand (what the scenario stimuli do)."""
    fields: dict[str, object] = {"fixture": f16_fixture(), "machine_driver": MachineDriver.MANUAL}
    fields.update(overrides)
    return EmulatorConfig(**fields)


class GameBase(ABC):
    """What a scenario drives and looks at, independent of how the stimuli reach the refbox.

    The stimuli build the messages of rules-2016.md section 8 and hand them to :meth:`send`
    with the origin the scenario names; the clock is advanced by :meth:`tick`,
    :meth:`run_for` and :meth:`run_until` (40 ms ticks). State observations read the engine
    (``box``); what the refbox *sends* is seen through :meth:`sent`.
    """

    now: float

    @property
    @abstractmethod
    def box(self) -> RefereeBox: ...

    @abstractmethod
    def send(self, msg: Message, origin: Origin = SHELL) -> list[Effect] | None: ...

    @abstractmethod
    def tick(self) -> list[Effect] | None: ...

    @abstractmethod
    def run_for(self, seconds: float) -> None:
        """Tick for ``seconds`` of clock time."""

    @abstractmethod
    def run_until(self, game_time: float, phase: Phase | None = None) -> None:
        """Tick until the first tick with game time >= ``game_time`` (in ``phase``)."""

    @abstractmethod
    def sent(self, kind: type[M], destination: Destination | None = None) -> list[M]:
        """Messages of ``kind`` the refbox sent (to ``destination``) since the last clear."""

    @abstractmethod
    def clear(self) -> None:
        """Forget what was sent so far."""

    @property
    def phase(self) -> Phase:
        return self.box.flow.phase

    @property
    def t(self) -> float:
        return self.box.flow.game_time

    # -- messages --------------------------------------------------------------------------

    def set_state(self, state: int) -> None:
        self.send(GameState_pb2.SetGameState(state=state))

    def set_phase(self, phase: Phase) -> None:
        self.send(GameState_pb2.SetGamePhase(phase=int(phase)))

    def name_teams(self, cyan: str = "Carologistics", magenta: str = "Solidus") -> None:
        self.send(GameInfo_pb2.SetTeamName(team_name=cyan, team_color=0))
        self.send(GameInfo_pb2.SetTeamName(team_name=magenta, team_color=1))

    def start(self, names: bool = True) -> None:
        if names:
            self.name_teams()
        self.set_state(GameState_pb2.GameState.RUNNING)
        self.tick()

    def pause(self) -> None:
        self.set_state(GameState_pb2.GameState.PAUSED)

    def resume(self) -> None:
        self.set_state(GameState_pb2.GameState.RUNNING)

    def report(
        self, team: Team, *entries: tuple[str, str | None, int | None], origin: Origin | None = None
    ) -> None:
        msg = MachineReport_pb2.MachineReport(team_color=int(team))
        for name, type_, zone in entries:
            entry = msg.machines.add(name=name)
            if type_ is not None:
                entry.type = type_
            if zone is not None:
                entry.zone = zone
        self.send(msg, origin or FromUdp(Channel.of(team)))

    def prepare(
        self,
        team: Team,
        machine: str,
        *,
        bs: tuple[int, BaseColor] | None = None,
        ds: int | None = None,
        rs: RingColor | None = None,
        cs: int | None = None,
        channel: Channel | None = None,
    ) -> None:
        msg = MachineInstructions_pb2.PrepareMachine(team_color=int(team), machine=machine)
        if bs is not None:
            msg.instruction_bs.side, msg.instruction_bs.color = bs[0], int(bs[1])
        if ds is not None:
            msg.instruction_ds.gate = ds
        if rs is not None:
            msg.instruction_rs.ring_color = int(rs)
        if cs is not None:
            msg.instruction_cs.operation = cs
        self.send(msg, FromUdp(channel or Channel.of(team)))

    def mps(self, machine: str, *events: int) -> None:
        for event in events:
            self.send(MachineCommands_pb2.SetMachineState(machine_name=machine, state=event))

    def add_base(self, machine: str, count: int = 1) -> None:
        """Put ``count`` bases on a slide, one per tick (identical point events of one tick
        would collapse, as in the refbox)."""
        for i in range(count):
            if i:
                self.tick()
            self.send(MachineCommands_pb2.MachineAddBase(machine_name=machine))

    def ds(self, team: Team, gate: int) -> None:
        """Prepare the team's DS with a gate, then AVAILABLE and PROCESSED (DS back to IDLE)."""
        ds = f"{team.prefix}-DS"
        self.prepare(team, ds, ds=gate)
        self.mps(ds, MachineCommands_pb2.AVAILABLE, MachineCommands_pb2.PROCESSED)
        assert self.state(ds) is MachineState.IDLE

    def deliver(
        self, team: Team, base: BaseColor, rings: Iterable[RingColor], cap: CapColor
    ) -> None:
        self.send(
            OrderInfo_pb2.SetOrderDeliveredByColor(
                team_color=int(team),
                base_color=int(base),
                ring_colors=[int(r) for r in rings],
                cap_color=int(cap),
            )
        )

    def deliver_order(self, team: Team, order_id: int) -> None:
        self.send(OrderInfo_pb2.SetOrderDelivered(team_color=int(team), order_id=order_id))

    def beacon(self, team: Team | None, number: int, name: str = "", seq: int = 1) -> None:
        msg = BeaconSignal_pb2.BeaconSignal(
            time=Time_pb2.Time(sec=int(self.now), nsec=0),
            seq=seq,
            number=number,
            team_name="Carologistics" if team is not Team.MAGENTA else "Solidus",
            peer_name=name or f"R{number}",
        )
        if team is not None:
            msg.team_color = int(team)
        # On the network the sender's host is the loopback address the datagram comes from.
        self.send(msg, FromUdp(Channel.of(team or Team.CYAN), host="10.0.0.1"))

    def maintenance(self, team: Team, number: int, on: bool) -> None:
        self.send(
            RobotCommands_pb2.SetRobotMaintenance(
                robot_number=number, maintenance=on, team_color=int(team)
            )
        )

    # -- observation -----------------------------------------------------------------------

    def state(self, machine: str) -> MachineState:
        return self.box.machines[machine].state

    def points(self, team: Team, phase: Phase | None = None) -> int:
        """Floored score (overall, or of one phase) from the point events so far."""
        if phase is None:
            return self.box.scoreboard.score(team)
        return max(0, self.box.scoreboard.phase_totals(team).get(phase, 0))

    def events(self, team: Team | None = None) -> list[tuple[int, str]]:
        return [
            (e.points, e.reason)
            for e in self.box.scoreboard.events
            if team is None or e.team is team
        ]

    def mark(self) -> int:
        """Index into the point events; :meth:`points_since` sums what came after it."""
        return len(self.box.scoreboard.events)

    def points_since(self, mark: int, team: Team | None = None) -> list[int]:
        return [
            e.points for e in self.box.scoreboard.events[mark:] if team is None or e.team is team
        ]

    def attentions(self) -> list[str]:
        return [m.message for m in self.sent(AttentionMessage_pb2.AttentionMessage, ALL_TCP)]


class Game(GameBase):
    """A RefereeBox with its clock, driven by direct calls; collects every effect it returns."""

    def __init__(
        self, config: EmulatorConfig | None = None, rules: RulesProfile | None = None
    ) -> None:
        self._box = RefereeBox(config or f16_config(), rules)
        self.now = 0.0
        self.effects: list[Effect] = []

    @property
    def box(self) -> RefereeBox:
        return self._box

    # -- clock -----------------------------------------------------------------------------

    def tick(self) -> list[Effect]:
        self.now = next_tick(self.now)
        out = self.box.tick(self.now)
        self.effects.extend(out)
        return out

    def run_for(self, seconds: float) -> None:
        end = self.now + seconds - 1e-9
        while self.now < end:
            self.tick()

    def run_until(self, game_time: float, phase: Phase | None = None) -> None:
        while (
            phase is not None and self.phase is not phase
        ) or self.box.flow.game_time < game_time:
            if self.now > MAX_CLOCK:
                raise AssertionError("game does not get there")
            self.tick()

    # -- messages --------------------------------------------------------------------------

    def send(self, msg: Message, origin: Origin = SHELL) -> list[Effect]:
        out = self.box.handle(msg, origin, self.now)
        self.effects.extend(out)
        return out

    # -- observation -----------------------------------------------------------------------

    def sent(self, kind: type[M], destination: Destination | None = None) -> list[M]:
        return [
            e.message
            for e in self.effects
            if isinstance(e, Outgoing)
            and isinstance(e.message, kind)
            and (destination is None or e.destination == destination)
        ]

    def clear(self) -> None:
        self.effects.clear()

    def clone(self) -> Game:
        return copy.deepcopy(self)


def next_tick(now: float) -> float:
    """The clock time of the tick after ``now`` (rounded so that both modes agree exactly)."""
    return round(now + TICK, 6)


def ticks_for(now: float, seconds: float) -> list[float]:
    """The clock times of the ticks :meth:`Game.run_for` makes from ``now``."""
    end, times = now + seconds - 1e-9, []
    while now < end:
        now = next_tick(now)
        times.append(now)
    return times


@cache
def _production_at(game_time: float) -> Game:
    if game_time > 0:
        game = _production_at(0.0).clone()
        game.run_until(game_time)
    else:
        game = Game()
        game.start()
        game.run_until(0.0, Phase.PRODUCTION)
    game.clear()
    return game


def production_game(at: float = 0.0) -> Game:
    """F16 with team names, run from PRE_GAME through SETUP and EXPLORATION (40 ms ticks)
    to the first PRODUCTION tick with game time >= ``at``; a fresh copy each call (the runs
    are cached per ``at``)."""
    return _production_at(at).clone()


@cache
def _exploration_start() -> Game:
    game = Game()
    game.start()
    game.run_until(0.0, Phase.EXPLORATION)
    game.clear()
    return game


def exploration_game() -> Game:
    """F16 at the first EXPLORATION tick after a full SETUP; a fresh copy each call."""
    game = _exploration_start().clone()
    return game


class Games(Protocol):
    """Makes the games a scenario starts from, in one mode (``direct`` or ``network``)."""

    mode: str

    def new(
        self, config: EmulatorConfig | None = None, rules: RulesProfile | None = None
    ) -> GameBase:
        """A fresh game in PRE_GAME."""

    def exploration(self) -> GameBase:
        """The game at the first EXPLORATION tick after a full SETUP."""

    def production(self, at: float = 0.0) -> GameBase:
        """The game at the first PRODUCTION tick with game time >= ``at``."""

    def close(self) -> None: ...


class DirectGames:
    """The direct mode: games driven by calls, start states deep-copied from cached runs."""

    mode = "direct"

    def new(self, config: EmulatorConfig | None = None, rules: RulesProfile | None = None) -> Game:
        return Game(config, rules)

    def exploration(self) -> Game:
        return exploration_game()

    def production(self, at: float = 0.0) -> Game:
        return production_game(at)

    def close(self) -> None:
        pass
