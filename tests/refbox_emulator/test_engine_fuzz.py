"""Any sequence of well-formed messages from any origin, interleaved with ticks, keeps the
engine alive and every message it sends complete (the h11 property for the referee box)."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from field_model import MACHINE_NAMES
from refbox_emulator import Channel, FromUdp, Outgoing, TcpClient
from tests.support.refbox_harness import exploration_game, production_game
from wireformat.msgs.llsf_msgs import (
    BeaconSignal_pb2,
    GameState_pb2,
    MachineCommands_pb2,
    MachineInstructions_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    RobotCommands_pb2,
    Time_pb2,
)

teams = st.sampled_from([0, 1])
names = st.sampled_from([*MACHINE_NAMES, "FOO", ""])
origins = st.one_of(
    st.builds(TcpClient, st.integers(0, 3)), st.builds(FromUdp, st.sampled_from(Channel))
)


@st.composite
def prepare(draw: st.DrawFn) -> MachineInstructions_pb2.PrepareMachine:
    msg = MachineInstructions_pb2.PrepareMachine(team_color=draw(teams), machine=draw(names))
    which = draw(st.sampled_from(["bs", "ds", "rs", "cs", "none"]))
    if which == "bs":
        msg.instruction_bs.side, msg.instruction_bs.color = (
            draw(st.sampled_from([1, 2])),
            draw(st.sampled_from([1, 2, 3])),
        )
    elif which == "ds":
        msg.instruction_ds.gate = draw(st.integers(0, 5))
    elif which == "rs":
        msg.instruction_rs.ring_color = draw(st.sampled_from([1, 2, 3, 4]))
    elif which == "cs":
        msg.instruction_cs.operation = draw(st.sampled_from([1, 2]))
    return msg


@st.composite
def report(draw: st.DrawFn) -> MachineReport_pb2.MachineReport:
    msg = MachineReport_pb2.MachineReport(team_color=draw(teams))
    for _ in range(draw(st.integers(0, 3))):
        entry = msg.machines.add(name=draw(names))
        if draw(st.booleans()):
            entry.type = draw(st.sampled_from(["BStype01", "R1type01", "x"]))
        if draw(st.booleans()):
            entry.zone = draw(st.integers(1, 24))
    return msg


messages = st.one_of(
    prepare(),
    report(),
    st.builds(
        MachineCommands_pb2.SetMachineState,
        machine_name=names,
        state=st.sampled_from([1, 2, 3, 4, 5, 15]),
    ),
    st.builds(MachineCommands_pb2.MachineAddBase, machine_name=names),
    st.builds(
        OrderInfo_pb2.SetOrderDeliveredByColor,
        team_color=teams,
        base_color=st.sampled_from([1, 2, 3]),
        ring_colors=st.lists(st.sampled_from([1, 2, 3, 4]), max_size=4),
        cap_color=st.sampled_from([1, 2]),
    ),
    st.builds(OrderInfo_pb2.SetOrderDelivered, team_color=teams, order_id=st.integers(0, 10)),
    st.builds(
        RobotCommands_pb2.SetRobotMaintenance,
        robot_number=st.integers(0, 3),
        maintenance=st.booleans(),
        team_color=teams,
    ),
    st.builds(
        BeaconSignal_pb2.BeaconSignal,
        time=st.just(Time_pb2.Time(sec=0, nsec=0)),
        seq=st.integers(0, 10),
        number=st.integers(0, 3),
        team_name=st.sampled_from(["A", "B", "LLSF"]),
        peer_name=st.sampled_from(["R1", "RefBox"]),
        team_color=teams,
    ),
    st.builds(GameState_pb2.SetGameState, state=st.sampled_from([1, 2, 3])),
    st.builds(GameState_pb2.SetGamePhase, phase=st.sampled_from([10, 20, 30, 40])),
    st.builds(MachineInstructions_pb2.PrepareMachine),  # missing required fields
)
steps = st.lists(st.tuples(messages, origins, st.integers(0, 30)), max_size=20)


# Each example plays a message sequence against a whole game (about 35 ms): a tenth of the
# profile's count (1,000 in CI, 50 locally) keeps CI near a minute for this test.
@settings(
    max_examples=max(1, settings().max_examples // 10),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(steps, st.booleans())
def test_engine_survives_any_message_sequence(seq: list, in_production: bool) -> None:  # type: ignore[type-arg]
    g = production_game() if in_production else exploration_game()
    for msg, origin, ticks in seq:
        g.send(msg, origin)
        for _ in range(ticks):
            g.tick()
    for e in g.effects:
        if isinstance(e, Outgoing):
            assert e.message.IsInitialized()
    for team_score in g.box.points.values():
        assert team_score >= 0
