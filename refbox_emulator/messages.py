"""Protobuf messages the refbox sends (rules-2016.md 3.4, wire-spec 6), built from the core's
state, and the conversions of received messages into domain values. Every required field of
a built message is filled: Python protobuf would not complain about a missing one."""

from __future__ import annotations

import math
import random
from collections.abc import Iterable

from google.protobuf.internal.containers import RepeatedCompositeFieldContainer

from field_model import MachineType, Pose2D, Side, Team
from refbox_emulator.exploration import ReportEntry, exploration_zones
from refbox_emulator.game_state import GameState, Phase
from refbox_emulator.lights import Lights, light_code_lights
from refbox_emulator.machines import (
    BsInstruction,
    CsInstruction,
    CsOperation,
    DsInstruction,
    Instruction,
    Machine,
    RsInstruction,
)
from refbox_emulator.orders import Order
from refbox_emulator.parameters import GameParameters
from refbox_emulator.products import BaseColor, CapColor, Product, RingColor
from refbox_emulator.robots import Beacon, Robot
from wireformat.msgs.llsf_msgs import (
    AttentionMessage_pb2,
    BeaconSignal_pb2,
    ExplorationInfo_pb2,
    GameInfo_pb2,
    GameState_pb2,
    MachineInfo_pb2,
    MachineInstructions_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    Pose2D_pb2,
    ProductColor_pb2,
    RingInfo_pb2,
    RobotInfo_pb2,
    Team_pb2,
    Time_pb2,
    VersionInfo_pb2,
    Zone_pb2,
)
from wireformat.timestamps import seconds

REFBOX_TEAM_NAME = "LLSF"
REFBOX_PEER_NAME = "RefBox"


def time_msg(seconds: float) -> Time_pb2.Time:
    """A Time from seconds (nanoseconds truncated, never negative)."""
    seconds = max(0.0, seconds)
    sec = math.floor(seconds)
    return Time_pb2.Time(sec=sec, nsec=min(999_999_999, int((seconds - sec) * 1e9)))


def _team(team: Team) -> Team_pb2.Team.ValueType:
    return Team_pb2.Team.ValueType(int(team))


def _zone(zone: int) -> Zone_pb2.Zone.ValueType:
    return Zone_pb2.Zone.ValueType(zone)


def _lights(
    target: RepeatedCompositeFieldContainer[MachineInfo_pb2.LightSpec], lights: Lights
) -> None:
    for color, state in lights.items():
        target.add(
            color=MachineInfo_pb2.LightColor.ValueType(int(color)),
            state=MachineInfo_pb2.LightState.ValueType(int(state)),
        )


def beacon_msg(seq: int, now: float) -> BeaconSignal_pb2.BeaconSignal:
    """The refbox's own beacon: number 0, team "LLSF", peer "RefBox", no colour, no pose."""
    return BeaconSignal_pb2.BeaconSignal(
        time=time_msg(now),
        seq=seq,
        team_name=REFBOX_TEAM_NAME,
        peer_name=REFBOX_PEER_NAME,
        number=0,
    )


def game_state_msg(
    state: GameState,
    phase: Phase,
    game_time: float,
    points: dict[Team, int],
    team_names: dict[Team, str],
) -> GameState_pb2.GameState:
    """GameState: game time, state, phase, points and team names (names only if set)."""
    msg = GameState_pb2.GameState(
        game_time=time_msg(game_time),
        state=GameState_pb2.GameState.State.ValueType(int(state)),
        phase=GameState_pb2.GameState.Phase.ValueType(int(phase)),
        points_cyan=points[Team.CYAN],
        points_magenta=points[Team.MAGENTA],
    )
    if team_names[Team.CYAN]:
        msg.team_cyan = team_names[Team.CYAN]
    if team_names[Team.MAGENTA]:
        msg.team_magenta = team_names[Team.MAGENTA]
    return msg


def version_msg(major: int, minor: int, micro: int, text: str) -> VersionInfo_pb2.VersionInfo:
    """VersionInfo."""
    return VersionInfo_pb2.VersionInfo(
        version_major=major, version_minor=minor, version_micro=micro, version_string=text
    )


def game_info_msg(known_teams: Iterable[str]) -> GameInfo_pb2.GameInfo:
    """GameInfo: the team names the refbox knows."""
    return GameInfo_pb2.GameInfo(known_teams=list(known_teams))


def attention_msg(
    text: str, team: Team | None, time_to_show: float = 5.0
) -> AttentionMessage_pb2.AttentionMessage:
    """AttentionMessage, for a team if ``team`` is given."""
    msg = AttentionMessage_pb2.AttentionMessage(message=text, time_to_show=time_to_show)
    if team is not None:
        msg.team_color = _team(team)
    return msg


def _pose(target: Pose2D_pb2.Pose2D, pose: Pose2D, stamp: float) -> None:
    target.timestamp.CopyFrom(time_msg(stamp))
    target.x, target.y, target.ori = pose.x, pose.y, pose.yaw


def robot_info_msg(
    robots: Iterable[Robot], continuous_time: float, with_poses: bool
) -> RobotInfo_pb2.RobotInfo:
    """RobotInfo: without poses for the public channel, with poses for TCP clients."""
    msg = RobotInfo_pb2.RobotInfo()
    for r in robots:
        assert r.team is not None
        entry = msg.robots.add(
            name=r.name,
            team=r.team_name,
            team_color=int(r.team),
            number=r.number,
            host=r.host,
            state=int(r.state),
            maintenance_cycles=r.maintenance_cycles,
        )
        entry.last_seen.CopyFrom(time_msg(r.last_seen))
        remaining = r.maintenance_remaining(continuous_time)
        if remaining:
            entry.maintenance_time_remaining = remaining
        if with_poses and r.pose is not None:
            _pose(entry.pose, r.pose, r.last_seen)
    return msg


def exploration_info_msg(
    params: GameParameters, rng: random.Random
) -> ExplorationInfo_pb2.ExplorationInfo:
    """The 6 signals in a fresh random order, then the 12 cyan and 12 magenta zones."""
    msg = ExplorationInfo_pb2.ExplorationInfo()
    pairs = list(params.type_strings)
    rng.shuffle(pairs)
    for pair in pairs:
        signal = msg.signals.add(type=params.type_strings[pair])
        _lights(signal.lights, light_code_lights(params.light_codes[pair]))
    for team in Team:
        for zone in exploration_zones(params.zones, team):
            msg.zones.add(zone=zone, team_color=int(team))
    return msg


def machine_report_info_msg(
    team: Team, names: Iterable[str]
) -> MachineReport_pb2.MachineReportInfo:
    """MachineReportInfo: the names a team has reported."""
    return MachineReport_pb2.MachineReportInfo(
        team_color=_team(team),
        reported_machines=list(names),
    )


def order_info_msg(orders: Iterable[Order]) -> OrderInfo_pb2.OrderInfo:
    """OrderInfo with per-team delivered quantities."""
    msg = OrderInfo_pb2.OrderInfo()
    for o in orders:
        s = o.spec
        msg.orders.add(
            id=s.id,
            complexity=int(s.complexity),
            base_color=int(s.product.base),
            ring_colors=[int(r) for r in s.product.rings],
            cap_color=int(s.product.cap),
            quantity_requested=s.quantity,
            quantity_delivered_cyan=o.delivered[Team.CYAN],
            quantity_delivered_magenta=o.delivered[Team.MAGENTA],
            delivery_period_begin=s.start,
            delivery_period_end=s.end,
            delivery_gate=s.gate,
        )
    return msg


def ring_info_msg(params: GameParameters) -> RingInfo_pb2.RingInfo:
    """RingInfo: the additional bases each ring colour needs."""
    msg = RingInfo_pb2.RingInfo()
    for color in RingColor:
        msg.rings.add(ring_color=int(color), raw_material=params.ring_costs[color])
    return msg


def _instruction(target: MachineInfo_pb2.Machine, instruction: Instruction | None) -> None:
    match instruction:
        case BsInstruction(side=side, color=color):
            target.instruction_bs.side = MachineInstructions_pb2.MachineSide.ValueType(int(side))
            target.instruction_bs.color = ProductColor_pb2.BaseColor.ValueType(int(color))
        case DsInstruction(gate=gate):
            target.instruction_ds.gate = gate
        case RsInstruction(color=color):
            target.instruction_rs.ring_color = ProductColor_pb2.RingColor.ValueType(int(color))
        case CsInstruction(operation=op):
            target.instruction_cs.operation = MachineInstructions_pb2.CsOp.ValueType(int(op))


def _verdict(value: bool | None) -> MachineInfo_pb2.ExplorationState.ValueType:
    if value is None:
        return MachineInfo_pb2.NO_REPORT
    return MachineInfo_pb2.CORRECT_REPORT if value else MachineInfo_pb2.WRONG_REPORT


def machine_info_full(
    machines: Iterable[Machine],
    in_production: bool,
    poses: dict[str, Pose2D] | None,
    verdicts: dict[str, tuple[bool | None, bool | None]],
    stamp: float,
    with_zones: bool = True,
    with_verdicts: bool = True,
) -> MachineInfo_pb2.MachineInfo:
    """Full detail for TCP clients: zones, lights, loaded bases, prepare instructions, the
    exploration verdicts (unless ``with_verdicts`` is False: the real refbox sends them only
    during EXPLORATION), and (emulator extension) metric poses. Before the game starts no zone
    is shown."""
    msg = MachineInfo_pb2.MachineInfo()
    for m in machines:
        entry = msg.machines.add(
            name=m.name,
            type=m.type.value,
            state=m.state.value if in_production else "",
            team_color=int(m.team),
            ring_colors=[int(r) for r in m.ring_colors],
        )
        if m.type is MachineType.RS:  # the 2016 refbox: bases on the slide, RS and CS only
            entry.loaded_with = m.loaded
        elif m.type is MachineType.CS:  # ... and 1 while a CS holds a retrieved cap
            entry.loaded_with = 1 if m.holds_cap else 0
        if with_zones:
            entry.zone = _zone(m.zone)
        _lights(entry.lights, m.lights)
        _instruction(entry, m.instruction)
        if with_verdicts:
            type_ok, zone_ok = verdicts.get(m.name, (None, None))
            entry.exploration_type_state = _verdict(type_ok)
            entry.exploration_zone_state = _verdict(zone_ok)
            entry.correctly_reported = bool(type_ok and zone_ok)
        if poses is not None:
            _pose(entry.pose, poses[m.name], stamp)
    return msg


def machine_info_team(team: Team, machines: Iterable[Machine]) -> MachineInfo_pb2.MachineInfo:
    """A team's own machines in production: name, type, colour, state, zone, RS colours;
    no lights, loaded counter or pose (section 3.4)."""
    msg = MachineInfo_pb2.MachineInfo(team_color=_team(team))
    for m in machines:
        if m.team is team:
            msg.machines.add(
                name=m.name,
                type=m.type.value,
                state=m.state.value,
                team_color=int(m.team),
                zone=m.zone,
                ring_colors=[int(r) for r in m.ring_colors],
            )
    return msg


# -- received messages -> domain values -----------------------------------------------------


def report_entries(msg: MachineReport_pb2.MachineReport) -> list[ReportEntry]:
    """The entries of a MachineReport in message order."""
    return [
        ReportEntry(
            name=e.name,
            type=e.type if e.HasField("type") else None,
            zone=int(e.zone) if e.HasField("zone") else None,
        )
        for e in msg.machines
    ]


def instruction_for(
    mtype: MachineType, msg: MachineInstructions_pb2.PrepareMachine
) -> Instruction | None:
    """The instruction of a PrepareMachine that belongs to the machine's type, or None."""
    try:
        if mtype is MachineType.BS and msg.HasField("instruction_bs"):
            bs = msg.instruction_bs
            return BsInstruction(Side(bs.side), BaseColor(bs.color))
        if mtype is MachineType.DS and msg.HasField("instruction_ds"):
            return DsInstruction(msg.instruction_ds.gate)
        if mtype is MachineType.RS and msg.HasField("instruction_rs"):
            return RsInstruction(RingColor(msg.instruction_rs.ring_color))
        if mtype is MachineType.CS and msg.HasField("instruction_cs"):
            return CsInstruction(CsOperation(msg.instruction_cs.operation))
    except ValueError:
        return None  # an enum value outside 2016-1's: treated as no instruction
    return None


def product_of(base: int, rings: Iterable[int], cap: int) -> Product | None:
    """A product from protobuf enum values, or None if one is not a 2016 colour."""
    try:
        return Product(BaseColor(base), tuple(RingColor(r) for r in rings), CapColor(cap))
    except ValueError:
        return None


def beacon_of(msg: BeaconSignal_pb2.BeaconSignal, host: str) -> Beacon:
    """The fields of a robot's BeaconSignal the refbox uses; ``host`` is the sender."""
    pose = None
    if msg.HasField("pose"):
        pose = Pose2D(msg.pose.x, msg.pose.y, msg.pose.ori)
    return Beacon(
        number=msg.number,
        team_name=msg.team_name,
        peer_name=msg.peer_name,
        team=Team(msg.team_color) if msg.HasField("team_color") else None,
        time=seconds(msg.time),
        pose=pose,
        host=host,
    )
