"""The simulator as a clock master, still I/O-free: sessions, pacing, lockstep, time sync.

The asyncio shell owns the sockets and one timer; it feeds this hub and writes out what the hub
returns (the aioquic pattern: the core gets the current wall time and reports its next deadline).

* ``connect()`` / ``receive(sid, msg)`` / ``disconnect(sid)`` for robot links;
  ``refbox_connected(now)``, ``on_game_state(msg, now)``, ``on_machine_info(msg)``,
  ``on_refbox_time(ns)`` and ``refbox_lost()`` for the referee box link.
* ``poll(now)`` advances the world as the clock mode allows and returns the wall time at which
  to call it again (None: only when a message arrives, in lockstep).
* ``drain_robot_messages()`` -> (session id, message) pairs; ``drain_refbox_messages(now)``
  -> llsf_msgs for the referee box (SetMachineState, MachineAddBase, SetOrderDeliveredByColor,
  SimTimeSync); to a referee box that does not acknowledge syncs, syncs go spaced and machine
  events with time around them (:mod:`physics_sim.refire_guard`), and ``refbox_release_at``
  says when the next held message may go.

Modes: real time (speed 1), N times faster (speed N), as fast as possible (speed inf), and
lockstep: a tick is ``steps_per_tick`` physics steps; after each tick every robot gets its
outputs and a SimTick, and the next tick runs only when every connected robot answered with
SimTickAck. Messages are applied at tick boundaries in a fixed order (robot by robot), so with
the same seed and the same commands per tick the run is bit-identical.

Sending the clock: a referee box link starts through a :class:`RefboxClockGate` (the world
waits until the first GameState shows that our clock cannot set a running game back, and until
the first sync's echo or its timeout), and then the :class:`TimeSyncSchedule` decides which step
boundaries get a SimTimeSync (at most ``time_sync_hz`` per simulated second; without
acknowledgements also at most ``time_sync_wall_hz`` per wall second).

Referee box time: the emulator echoes each SimTimeSync after the tick it drove, and everything
it sent in that tick (MachineInfo) comes before the echo on the same TCP stream. So a
MachineInfo is stamped with the time of the next echo, and the stations act on it as of that
time even when the world has run a step or two further (paced mode). Without echoes (a real
refbox) MachineInfo applies when it arrives.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass, field

from google.protobuf.message import Message

from physics_sim.clock import NS_PER_S
from physics_sim.link import LinkProtocolError, RobotSession, SessionState, output_message
from physics_sim.refbox_gate import GateConfig, GateState, RefboxClockGate
from physics_sim.refbox_messages import sim_time_sync, to_refbox_message
from physics_sim.refire_guard import DEFAULT_GAP, RefireGuard
from physics_sim.robot import RobotId
from physics_sim.time_sync import TimeSyncPolicy, TimeSyncSchedule
from physics_sim.world import World
from wireformat.msgs.llsf_msgs import GameState_pb2, MachineInfo_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2
from wireformat.timestamps import set_time_ns


class ClockMode(enum.Enum):
    PACED = "paced"  # real time or N x, by ``speed``
    LOCKSTEP = "lockstep"


@dataclass(frozen=True, slots=True)
class HubConfig:
    mode: ClockMode = ClockMode.PACED
    speed: float = 1.0  # paced: simulated seconds per wall second (math.inf: flat out)
    steps_per_tick: int = 3  # lockstep: physics steps per tick (3 = 20 Hz at 60 Hz physics)
    expected_robots: int = 0  # the clock starts only when this many robots said hello
    time_sync_hz: float = 25.0  # SimTimeSync to the referee box, per simulated second
    # ... and per wall second while the referee box does not acknowledge them (a real 2016
    # refbox): its 40 ms tick; 0: no wall limit (see time_sync)
    time_sync_wall_hz: float = 25.0
    gate: GateConfig = field(default_factory=GateConfig)
    max_lag: float = 1.0  # paced: give up catching up beyond this many wall seconds
    burst_steps: int = 60  # flat out: steps per poll before yielding to the event loop
    # lockstep: once the referee box acknowledges SimTimeSync (the emulator echoes it; a real
    # 2016 refbox does not), the next tick waits until it has handled the last sync, so its
    # MachineInfo reaches the world at the same tick in every run.
    refbox_barrier: bool = True
    # paced: how far (simulated seconds) the world may run ahead of what the referee box has
    # acknowledged; keeps an accelerated run in step with a referee box that lags in wall time
    refbox_max_lead: float = 0.02
    # paced: 0, or how many physics steps the world may run ahead of the slowest robot's
    # SimTickAck. Robots then get a SimTick per step (the welcome says ``lockstep``: answer each
    # one) and a machine too slow for ``speed`` runs slower instead of leaving its robots
    # behind, so a robot's reaction costs at most this many steps of game time at any load.
    robot_max_lead: int = 0
    # for a referee box that does not acknowledge syncs: wall s at least between two syncs and
    # on each side of a machine event (a real 2016-1 refbox handles an event once per sync in
    # its cycle; physics_sim.refire_guard)
    refire_gap: float = DEFAULT_GAP


@dataclass(slots=True)
class _Pacer:
    speed: float
    anchor_wall: float | None = None
    anchor_steps: int = 0
    slips: int = 0


@dataclass(slots=True)
class HubStats:
    ticks: int = 0
    protocol_errors: int = 0
    slips: int = 0  # paced mode fell behind and dropped time
    robot_messages: int = 0
    refbox_messages: int = 0
    errors: deque[str] = field(default_factory=lambda: deque(maxlen=100))  # the latest ones


class SimulationHub:
    """World + robot sessions + clock policy. See the module docstring for the calls."""

    def __init__(self, world: World, config: HubConfig | None = None) -> None:
        self.world = world
        self.config = config or HubConfig()
        self.stats = HubStats()
        self._sessions: dict[int, RobotSession] = {}
        self._by_robot: dict[RobotId, int] = {}
        self._next_sid = 1
        self._out: list[tuple[int, Message]] = []
        self._refbox_out: list[Message] = []
        self._inbox: list[tuple[int, Message]] = []
        # MachineInfo to apply, with the referee box time it was sent at (None: unknown), and
        # MachineInfo that waits for the echo that stamps it
        self._machine_info: list[tuple[MachineInfo_pb2.MachineInfo, int | None]] = []
        self._unstamped: list[MachineInfo_pb2.MachineInfo] = []
        self._pacer = _Pacer(self.config.speed)
        self.tick = 0
        self._tick_open = False  # lockstep: SimTick sent, waiting for acks
        self._tick_held = False  # lockstep: tick stepped, its SimTick waits for the refbox
        self._sync_schedule = TimeSyncSchedule(
            TimeSyncPolicy(self.config.time_sync_hz, self.config.time_sync_wall_hz),
            world.clock.rate_hz,
        )
        self.gate = RefboxClockGate(self.config.gate)
        self._last_sync_ns = -1
        self._refbox_acked_ns: int | None = None  # None: the referee box never acknowledged
        self.refire_guard = RefireGuard(self.config.refire_gap)
        self.paused = False

    @property
    def lockstep(self) -> bool:
        return self.config.mode is ClockMode.LOCKSTEP

    @property
    def paced_acks(self) -> bool:
        """Paced with a robot lead bound: robots answer a SimTick after every step."""
        return not self.lockstep and self.config.robot_max_lead > 0

    # -- links ---------------------------------------------------------------------------------
    def connect(self) -> int:
        """A robot connected; returns the session id the shell uses from now on."""
        sid = self._next_sid
        self._next_sid += 1
        self._sessions[sid] = RobotSession(
            self.world, lockstep=self.lockstep, paced_acks=self.paced_acks
        )
        return sid

    def receive(self, sid: int, msg: Message) -> None:
        """A message from a robot link. In lockstep it waits for the tick boundary, except acks
        (which decide the boundary) and hellos (answered at once)."""
        session = self._sessions.get(sid)
        if session is None:
            return
        if self.lockstep and not isinstance(
            msg, SimRobotLink_pb2.SimTickAck | SimRobotLink_pb2.SimRobotHello
        ):
            self._inbox.append((sid, msg))
            return
        self._deliver(sid, session, msg)

    def _deliver(self, sid: int, session: RobotSession, msg: Message) -> None:
        try:
            replies = session.receive(msg)
        except LinkProtocolError as exc:
            self.stats.protocol_errors += 1
            self.stats.errors.append(f"session {sid}: {exc}")
            return
        joined = session.robot is not None and session.robot not in self._by_robot
        if session.robot is not None:
            if joined:
                session.welcomed_tick = self.tick  # a paced lead bound counts from here
            self._by_robot[session.robot] = sid
        self._out += [(sid, r) for r in replies]
        if joined and self.lockstep and self._tick_open:
            # A robot that joins a running game (a restarted agent) gets the open tick, whose
            # ack the barrier now waits for, as every other robot did.
            self._out.append((sid, self._tick_message()))

    def disconnect(self, sid: int) -> None:
        session = self._sessions.pop(sid, None)
        if session is None:
            return
        if session.robot is not None:
            self._by_robot.pop(session.robot, None)
        session.close()
        self._inbox = [(s, m) for s, m in self._inbox if s != sid]

    def refbox_connected(self, now: float) -> None:
        """The referee box link is up: no sync before the gate opens (module docstring)."""
        self.gate.connected(now)

    def on_game_state(self, msg: GameState_pb2.GameState, now: float) -> None:
        self.gate.on_game_state(msg, self.world.time_ns, now)

    @property
    def refusal(self) -> str | None:
        """Why the simulator must not send its clock to this referee box (it then stops)."""
        return self.gate.refusal

    def on_machine_info(self, msg: MachineInfo_pb2.MachineInfo) -> None:
        """MachineInfo from the referee box; applied before the next step (tick in lockstep),
        once the next acknowledgement stamped it if the referee box acknowledges."""
        if self._refbox_acked_ns is None:
            self._machine_info.append((msg, None))
        else:
            self._unstamped.append(msg)

    def on_refbox_time(self, time_ns: int) -> None:
        """The referee box acknowledged our SimTimeSync up to ``time_ns`` (emulator extension):
        what it sent before this was sent in its tick at ``time_ns``."""
        if self._refbox_acked_ns is None or time_ns > self._refbox_acked_ns:
            self._refbox_acked_ns = time_ns
        self.gate.on_echo()
        self._machine_info += [(msg, time_ns) for msg in self._unstamped]
        self._unstamped = []

    def refbox_lost(self) -> None:
        """The referee box link went down: the next one may not acknowledge at all."""
        self._machine_info += [(msg, None) for msg in self._unstamped]
        self._unstamped = []
        self._refbox_acked_ns = None
        self.refire_guard.flush()  # lost with the link, as everything sent to a link that is down
        self.gate.lost()

    @property
    def waiting_for_refbox(self) -> bool:
        """Lockstep barrier: the last sync sent has not been acknowledged yet."""
        acked = self._refbox_acked_ns
        return (
            self.config.refbox_barrier
            and acked is not None
            and self._last_sync_ns >= 0
            and acked < self._last_sync_ns
        )

    def set_paused(self, paused: bool) -> None:
        """Hold the clock (paced mode); SimTimeSync then says paused."""
        self.paused = paused
        self._pacer.anchor_wall = None

    # -- time ----------------------------------------------------------------------------------
    def poll(self, now: float) -> float | None:
        """Advance as far as the mode allows at wall time ``now``; returns the next deadline."""
        gate = self.gate
        gate.poll(now)
        if gate.wants_first_sync:
            self._sync(now)
            gate.first_sync_sent(now)
        if gate.holds_world:
            self._pacer.anchor_wall = None  # no catching up on the time the gate held
            self._flush()
            if gate.deadline is not None:
                return gate.deadline
            return None if self.lockstep else now + 1.0
        if self.lockstep:
            self._poll_lockstep(now)
            return None
        if self.paused:
            return now + 1.0 / self.config.time_sync_hz
        return self._poll_paced(now)

    def _refbox_allowance(self, wanted: int) -> int:
        """How many of ``wanted`` steps may run before the world leads the referee box's
        acknowledged time by more than ``refbox_max_lead`` (all of them without acks)."""
        acked = self._refbox_acked_ns
        if not self.config.refbox_barrier or acked is None or acked >= self._last_sync_ns:
            return wanted  # no acknowledgements, or every sync sent is acknowledged
        clock = self.world.clock
        lead_ns = acked + round(self.config.refbox_max_lead * NS_PER_S) - clock.time_ns
        return max(0, min(wanted, lead_ns * clock.rate_hz // NS_PER_S))

    @property
    def blocked_on_refbox(self) -> bool:
        """Paced: the world may not step before the referee box acknowledges more time."""
        return self._refbox_allowance(1) == 0

    def _waiting_for_robots(self) -> bool:
        """The clock has not started yet and fewer robots than expected said hello."""
        if self.world.clock.steps > 0 or self.config.expected_robots <= 0:
            return False
        active = sum(s.state is SessionState.ACTIVE for s in self._sessions.values())
        return active < self.config.expected_robots

    def _poll_paced(self, now: float) -> float:
        p = self._pacer
        clock = self.world.clock
        if self._waiting_for_robots():
            p.anchor_wall = None  # start the pacing when the robots are there
            self._flush()
            return now + 0.01
        if math.isinf(p.speed):
            steps = self._refbox_allowance(self.config.burst_steps)
            self._apply_inputs()
            for i in range(steps):
                self._step(now, last=i == steps - 1)
            self._flush(now)
            return now
        if p.anchor_wall is None:
            p.anchor_wall, p.anchor_steps = now, clock.steps
        rate = clock.rate_hz * p.speed
        due = math.floor((now - p.anchor_wall) * rate) + p.anchor_steps - clock.steps
        if due > self.config.max_lag * rate:
            # Too far behind (a slow machine): drop the time instead of bursting.
            self.stats.slips += 1
            p.anchor_wall, p.anchor_steps = now, clock.steps
            due = 1
        due = self._robot_allowance(self._refbox_allowance(due))
        if due > 0:
            self._apply_inputs()
            for i in range(due):
                self._step(now, last=i == due - 1)
                if self.paced_acks:  # each step's data, then its tick
                    self._flush(now)
                    self._paced_tick()
            self._flush(now)
        return p.anchor_wall + (clock.steps - p.anchor_steps + 1) / rate

    def _robot_allowance(self, wanted: int) -> int:
        """How many of ``wanted`` steps may run before the world leads the slowest robot's
        acknowledged tick by more than ``robot_max_lead`` steps (paced; all without a bound).
        A robot that has not acknowledged a tick yet counts from the tick it was welcomed at."""
        lead = self.config.robot_max_lead
        if lead <= 0:
            return wanted
        acked = [
            s.acked_tick if s.acked_tick is not None else s.welcomed_tick
            for s in self._sessions.values()
            if s.state is SessionState.ACTIVE
        ]
        if not acked:
            return wanted
        return max(0, min(wanted, min(acked) + lead - self.tick))

    @property
    def blocked_on_robots(self) -> bool:
        """Paced with a robot lead bound: the world waits for a robot's SimTickAck."""
        return self._robot_allowance(1) == 0

    def _paced_tick(self) -> None:
        """Paced with a robot lead bound: a tick per step, after the step's data, for the
        robots to answer."""
        self.tick += 1
        tick_msg = SimRobotLink_pb2.SimTick(tick=self.tick)
        t = self.world.time_ns
        set_time_ns(tick_msg.sim_time, t)
        for sid, s in sorted(self._sessions.items()):
            if s.state is SessionState.ACTIVE:
                self._out.append((sid, tick_msg))

    def _poll_lockstep(self, now: float) -> None:
        active = [s for s in self._sessions.values() if s.state is SessionState.ACTIVE]
        needed = self.config.expected_robots if self.tick == 0 else 1
        if not active or len(active) < needed:
            return  # the start waits for the expected robots; later, for anyone at all
        if self._tick_held:
            # The robots hear of a tick only once the referee box has taken its sync: what they
            # send it in reply then always lands after that sync and before the next one.
            if self.waiting_for_refbox:
                return
            self._send_tick()
            return
        if self._tick_open:
            if any(s.acked_tick != self.tick for s in active) or self.waiting_for_refbox:
                return
            self._tick_open = False
        self._apply_inputs()
        n = self.config.steps_per_tick
        for i in range(n):
            self._step(now, last=i == n - 1)
        self.tick += 1
        self.stats.ticks += 1
        self._flush(now)
        if self.waiting_for_refbox:
            self._tick_held = True
            return
        self._send_tick()

    def _send_tick(self) -> None:
        """Lockstep: the SimTick of the tick just stepped; the robots' acks open the next."""
        tick_msg = self._tick_message()
        for sid, s in sorted(self._sessions.items()):
            if s.state is SessionState.ACTIVE:
                self._out.append((sid, tick_msg))
        self._tick_held = False
        self._tick_open = True

    def _tick_message(self) -> SimRobotLink_pb2.SimTick:
        tick_msg = SimRobotLink_pb2.SimTick(tick=self.tick)
        t = self.world.time_ns
        set_time_ns(tick_msg.sim_time, t)
        return tick_msg

    def _apply_inputs(self) -> None:
        clock = self.world.clock
        for info, sent_ns in self._machine_info:
            late = 0 if sent_ns is None else max(0, clock.steps - clock.step_at(sent_ns))
            self.world.on_machine_info(info, late)
        self._machine_info = []
        if self._inbox:
            # Deterministic order: by robot, then arrival order within one link.
            def key(item: tuple[int, Message]) -> tuple[int, int, int]:
                robot = self._sessions[item[0]].robot
                return (int(robot.team), robot.number, 0) if robot else (9, item[0], 0)

            inbox, self._inbox = sorted(self._inbox, key=key), []
            for sid, msg in inbox:
                session = self._sessions.get(sid)
                if session is not None:
                    self._deliver(sid, session, msg)

    def _step(self, now: float, last: bool) -> None:
        """One physics step; ``last``: the last one of this poll (the world's newest time)."""
        self.world.step()
        reports = self.world.drain_refbox_reports()
        acked = self._refbox_acked_ns is not None
        # Unacknowledged, only the newest step of a poll may get a regular sync (one per wall
        # limit); an event's own step always gets one, so that the refbox stamps it right.
        regular = (acked or last) and self._sync_schedule.due(self.world.clock.steps, now, acked)
        if reports or regular:
            self._sync_if_allowed(now)
        # after this step's sync, so that the referee box stamps them with this step's time
        self._refbox_out += [to_refbox_message(r) for r in reports]

    def _sync_if_allowed(self, now: float) -> None:
        if self.gate.state in (GateState.NO_REFBOX, GateState.OPEN):
            self._sync(now)

    def _sync(self, now: float) -> None:
        t = self.world.time_ns
        self._sync_schedule.record(self.world.clock.steps, now)
        self._last_sync_ns = t
        speed = 0.0 if self.lockstep or math.isinf(self.config.speed) else self.config.speed
        self._refbox_out.append(sim_time_sync(t, speed, self.paused))

    @property
    def syncs_sent(self) -> int:
        return self._sync_schedule.sent

    def _flush(self, now: float | None = None) -> None:
        for out in self.world.drain_outputs():
            sid = self._by_robot.get(out.robot)
            if sid is not None:
                self._out.append((sid, output_message(out)))
        reports = self.world.drain_refbox_reports()  # from inputs applied between steps
        if reports and now is not None and self._last_sync_ns != self.world.time_ns:
            self._sync_if_allowed(now)
        self._refbox_out += [to_refbox_message(r) for r in reports]

    # -- draining ------------------------------------------------------------------------------
    def drain_robot_messages(self) -> list[tuple[int, Message]]:
        """What to send to the robots, in order. In lockstep, while a stepped tick waits for
        the referee box, its outputs wait too and go out with its SimTick: the robots get the
        same messages in the same order, and each link one write per tick."""
        if self._tick_held:
            return []
        out, self._out = self._out, []
        self.stats.robot_messages += len(out)
        return out

    def drain_refbox_messages(self, now: float | None = None) -> list[Message]:
        """What to send to the referee box at wall time ``now``, in order. A referee box that
        does not acknowledge syncs gets them through the :class:`RefireGuard` (machine events
        spaced from the syncs; :attr:`refbox_release_at` says when the next one may go);
        without ``now`` (tests of the message stream itself) everything goes at once."""
        out, self._refbox_out = self._refbox_out, []
        if now is not None and self._refbox_acked_ns is None:
            self.refire_guard.push(out, now)
            out = self.refire_guard.release(now)
        elif self.refire_guard.release_at is not None:  # acknowledged since: no cycles to share
            out = self.refire_guard.flush() + out
        self.stats.refbox_messages += len(out)
        return out

    def refbox_heard(self, now: float) -> None:
        """The referee box's stream delivered a message at wall time ``now`` (its silences
        tell the re-fire guard how late the refbox runs)."""
        self.refire_guard.heard(now)

    @property
    def refbox_release_at(self) -> float | None:
        """Wall time at which messages held for the referee box may go (None: none held)."""
        return self.refire_guard.release_at
