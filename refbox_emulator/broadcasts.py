"""What the refbox sends periodically, in which phase, to whom and how often (rules-2016.md
3.4, wire-spec 6), built from the engine's state when due.

One emulator extension, on the simulator's link only: a simulator (a TCP client that sends
SimTimeSync) also gets the full-detail MachineInfo in every tick in which it changed, not only
every 0.25 s. It then starts a base station's dispense, or takes a workpiece into a prepared
station, at the tick the referee box made the change, in every run, instead of up to one period
later depending on where the change fell against the period. A real refbox does not push; the
simulator then follows the periodic MachineInfo.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Protocol

from google.protobuf.message import Message

from field_model import Pose2D, Team
from refbox_emulator import messages as m
from refbox_emulator.config import EmulatorConfig
from refbox_emulator.exploration import ExplorationRecords
from refbox_emulator.game_flow import GameFlow
from refbox_emulator.game_state import Phase
from refbox_emulator.machines import Machine
from refbox_emulator.orders import GameOrders
from refbox_emulator.outgoing import ALL_TCP, Channel, Destination, Effect, Outgoing, TcpClient
from refbox_emulator.parameters import GameParameters
from refbox_emulator.periods import Periodic
from refbox_emulator.robots import RobotRegistry

VERSION_BURST_AT_BOOT = 9
VERSION_BURST_NEW_ROBOT = 10
ORDER_INFO_BURST = 10
MACHINE_INFO_BURST = 30


class BroadcastSource(Protocol):
    """What the broadcasts read of the referee box (``RefereeBox``): its state, read-only."""

    @property
    def config(self) -> EmulatorConfig: ...
    @property
    def flow(self) -> GameFlow: ...
    @property
    def points(self) -> dict[Team, int]: ...
    @property
    def team_names(self) -> dict[Team, str]: ...
    @property
    def robots(self) -> RobotRegistry: ...
    @property
    def params(self) -> GameParameters: ...
    @property
    def exploration(self) -> ExplorationRecords: ...
    @property
    def orders(self) -> GameOrders: ...
    @property
    def machines(self) -> dict[str, Machine]: ...
    @property
    def poses(self) -> dict[str, Pose2D]: ...
    @property
    def simulator_clients(self) -> set[int]: ...


@dataclass(frozen=True, slots=True)
class _Sender:
    key: str
    phases: frozenset[Phase] | None
    """Phases in which it is sent; None: always."""
    destinations: tuple[Destination, ...]
    period: float | None
    """Seconds between sends; None: sent only in bursts."""
    burst_period: float
    build: Callable[[float], Message]


class Broadcasts:
    """The periodic messages of one referee box. Messages handed out are shared between
    destinations (and MachineInfo between sends): treat them as read-only."""

    def __init__(self, box: BroadcastSource) -> None:
        self._box = box
        self._shuffle_rng = random.Random(f"{box.config.seed}/shuffle")
        pub, cyan, magenta = Channel.PUBLIC, Channel.CYAN, Channel.MAGENTA
        expl, prod = frozenset({Phase.EXPLORATION}), frozenset({Phase.PRODUCTION})
        cyan_only, magenta_only = (cyan,), (magenta,)
        self._senders = [
            # key, phases (None: always), destinations, period, burst period, builder
            _Sender("beacon", None, (pub,), 1.0, 0.0, self._beacon),
            _Sender("game_state", None, (pub, ALL_TCP), 1.0, 0.0, self._game_state),
            _Sender("version", None, (pub,), None, 0.5, self._version),
            _Sender("robots_public", None, (pub,), 2.5, 0.0, partial(self._robots, False)),
            _Sender("robots_tcp", None, (ALL_TCP,), 0.25, 0.0, partial(self._robots, True)),
            _Sender("machines_tcp", None, (ALL_TCP,), 0.25, 0.0, self._full_machine_info),
            _Sender("exploration", expl, (pub,), 1.0, 0.0, self._exploration_info),
            _Sender("reports_cyan", expl, cyan_only, 1.0, 0.0, partial(self._reports, Team.CYAN)),
            _Sender(
                "reports_magenta",
                expl,
                magenta_only,
                1.0,
                0.0,
                partial(self._reports, Team.MAGENTA),
            ),
            _Sender("orders", prod, (pub, ALL_TCP), 2.0, 0.5, self._order_info),
            _Sender("machines_cyan", prod, cyan_only, 2.0, 0.5, partial(self._machines, Team.CYAN)),
            _Sender(
                "machines_magenta",
                prod,
                magenta_only,
                2.0,
                0.5,
                partial(self._machines, Team.MAGENTA),
            ),
            _Sender("rings", prod, (cyan, magenta), 2.0, 0.0, self._ring_info),
        ]
        self.reset(0.0)

    def reset(self, params_time: float) -> None:
        """Boot state: nothing sent yet, the VersionInfo burst of a start; ``params_time`` is
        the clock time of the parameterisation (the machine poses' timestamp)."""
        self._periodic = {s.key: Periodic(s.period, s.burst_period) for s in self._senders}
        self._periodic["version"].burst(VERSION_BURST_AT_BOOT)
        self._beacon_seq = 0
        self._params_time = params_time
        self._machine_info_cache: tuple[object, Message] | None = None
        self._simulator_key: object = None  # the full MachineInfo the simulators saw last

    # -- triggers ----------------------------------------------------------------------------

    def exploration_started(self) -> None:
        """ExplorationInfo and MachineReportInfo start at once."""
        for key in ("exploration", "reports_cyan", "reports_magenta"):
            self._periodic[key].restart()

    def production_started(self) -> None:
        """Production messages start, with the OrderInfo and team MachineInfo bursts."""
        self._periodic["orders"].restart(ORDER_INFO_BURST)
        self._periodic["machines_cyan"].restart(MACHINE_INFO_BURST)
        self._periodic["machines_magenta"].restart(MACHINE_INFO_BURST)
        self._periodic["rings"].restart()

    def orders_changed(self) -> None:
        """An order activated or a delivery was scored: OrderInfo goes out faster a while."""
        self._periodic["orders"].burst(ORDER_INFO_BURST)

    def robot_appeared(self) -> None:
        """A robot not seen before: a VersionInfo burst."""
        self._periodic["version"].burst(VERSION_BURST_NEW_ROBOT)

    # -- sending -----------------------------------------------------------------------------

    def send_due(self, now: float, out: list[Effect]) -> None:
        """Append every message due at clock time ``now``."""
        phase = self._box.flow.phase
        for sender in self._senders:
            if sender.phases is not None and phase not in sender.phases:
                continue
            if self._periodic[sender.key].due(now):
                message = sender.build(now)
                out.extend(Outgoing(d, message) for d in sender.destinations)
                if sender.key == "machines_tcp" and self._machine_info_cache is not None:
                    self._simulator_key = self._machine_info_cache[0]  # what was just built
        self._push_machine_changes(now, out)

    def _push_machine_changes(self, now: float, out: list[Effect]) -> None:
        """Emulator extension (module docstring): the full MachineInfo to the simulators in a
        tick in which it changed."""
        clients = self._box.simulator_clients
        if not clients:
            return
        key = self._machine_info_key()
        if key == self._simulator_key:
            return
        message = self._machine_info_for(key)
        self._simulator_key = key
        out.extend(Outgoing(TcpClient(c), message) for c in sorted(clients))

    def _beacon(self, now: float) -> Message:
        self._beacon_seq += 1
        return m.beacon_msg(self._beacon_seq, now)

    def _game_state(self, now: float) -> Message:
        box = self._box
        f = box.flow
        return m.game_state_msg(f.state, f.phase, f.game_time, box.points, box.team_names)

    def _version(self, now: float) -> Message:
        v = self._box.config.version
        return m.version_msg(v.major, v.minor, v.micro, v.string)

    def _robots(self, with_poses: bool, now: float) -> Message:
        box = self._box
        return m.robot_info_msg(box.robots.listed(), box.flow.continuous_time, with_poses)

    def _exploration_info(self, now: float) -> Message:
        return m.exploration_info_msg(self._box.params, self._shuffle_rng)

    def _reports(self, team: Team, now: float) -> Message:
        return m.machine_report_info_msg(team, self._box.exploration.reported_by(team))

    def _order_info(self, now: float) -> Message:
        return m.order_info_msg(self._box.orders.active())

    def _machines(self, team: Team, now: float) -> Message:
        return m.machine_info_team(team, self._box.machines.values())

    def _ring_info(self, now: float) -> Message:
        return m.ring_info_msg(self._box.params)

    def _machine_info_key(self) -> object:
        """Everything the full-detail MachineInfo shows, as one comparable value."""
        box = self._box
        return (
            box.flow.phase,
            tuple(box.exploration.verdicts(name) for name in box.machines),
            tuple((x.state, x.lights, x.instruction, x.loaded) for x in box.machines.values()),
        )

    def _full_machine_info(self, now: float) -> Message:
        return self._machine_info_for(self._machine_info_key())

    def _machine_info_for(self, key: object) -> Message:
        """The full-detail MachineInfo for the state ``key`` describes (the current one);
        rebuilt only when something shown changed: it goes out every 0.25 s."""
        box = self._box
        phase = box.flow.phase
        shown = phase is not Phase.PRE_GAME
        if self._machine_info_cache is None or self._machine_info_cache[0] != key:
            verdicts = {name: box.exploration.verdicts(name) for name in box.machines}
            poses = box.poses if box.config.publish_machine_poses and shown else None
            msg = m.machine_info_full(
                box.machines.values(),
                phase is Phase.PRODUCTION,
                poses,
                verdicts,
                self._params_time,
                with_zones=shown,
                with_verdicts=not box.config.real or phase is Phase.EXPLORATION,
            )
            self._machine_info_cache = (key, msg)
        return self._machine_info_cache[1]
