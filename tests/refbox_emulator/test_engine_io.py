"""What the engine accepts from where, and what it sends where and how often (rules-2016.md
3.1, 3.4; wire-spec 5.1, 6)."""

from __future__ import annotations

import itertools

import pytest

from field_model import Team
from refbox_emulator import (
    ALL_TCP,
    Channel,
    EmulatorConfig,
    FromUdp,
    GameState,
    LogEntry,
    Outgoing,
    Phase,
    RefereeBox,
    RekeyTeamChannel,
    TcpClient,
)
from refbox_emulator.products import BaseColor
from tests.support.refbox_harness import (
    SHELL,
    TICK,
    Game,
    exploration_game,
    f16_config,
    production_game,
)
from wireformat.msgs.llsf_msgs import (
    AttentionMessage_pb2,
    BeaconSignal_pb2,
    ExplorationInfo_pb2,
    GameInfo_pb2,
    GameState_pb2,
    MachineCommands_pb2,
    MachineInfo_pb2,
    MachineReport_pb2,
    OrderInfo_pb2,
    RingInfo_pb2,
    RobotInfo_pb2,
    SimTimeSync_pb2,
    VersionInfo_pb2,
)

CYAN, MAGENTA = Team.CYAN, Team.MAGENTA


class Recorder(Game):
    """A Game that remembers the clock time of every effect."""

    def __init__(self, config: EmulatorConfig | None = None) -> None:
        super().__init__(config)
        self.stamped: list[tuple[float, object]] = []

    def tick(self):  # type: ignore[no-untyped-def]
        out = super().tick()
        self.stamped.extend((self.now, e) for e in out)
        return out

    def times(self, kind: type, destination: object) -> list[float]:
        return [
            t
            for t, e in self.stamped
            if isinstance(e, Outgoing)
            and isinstance(e.message, kind)
            and e.destination == destination
        ]


def gaps(times: list[float]) -> set[float]:
    return {round(b - a, 2) for a, b in itertools.pairwise(times)}


def test_control_messages_by_udp_are_ignored() -> None:
    g = Game()
    for channel in Channel:
        out = g.send(
            GameState_pb2.SetGameState(state=GameState_pb2.GameState.RUNNING), FromUdp(channel)
        )
        assert any(isinstance(e, LogEntry) and e.level == "warning" for e in out)
        g.send(GameInfo_pb2.SetTeamName(team_name="X", team_color=0), FromUdp(channel))
        g.send(
            GameState_pb2.SetGamePhase(phase=GameState_pb2.GameState.PRODUCTION), FromUdp(channel)
        )
    assert (g.box.flow.state, g.phase) == (GameState.WAIT_START, Phase.PRE_GAME)
    assert g.box.team_names == {CYAN: "", MAGENTA: ""}


def test_set_team_name_rekeys_the_team_channel() -> None:
    g = Game()
    out = g.send(GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=1))
    assert RekeyTeamChannel(MAGENTA, "randomkey", "aes-128-cbc") in out
    out = g.send(GameInfo_pb2.SetTeamName(team_name="NoKeyTeam", team_color=0))
    assert RekeyTeamChannel(CYAN, None, "aes-128-cbc") in out
    g.tick()
    state = g.sent(GameState_pb2.GameState, Channel.PUBLIC)[-1]
    assert (state.team_cyan, state.team_magenta) == ("NoKeyTeam", "Carologistics")


def test_tcp_client_gets_version_and_game_info_on_connect() -> None:
    box = RefereeBox()
    out = box.client_connected(7)
    assert [type(e.message) for e in out if isinstance(e, Outgoing)] == [
        VersionInfo_pb2.VersionInfo,
        GameInfo_pb2.GameInfo,
    ]
    assert all(isinstance(e, Outgoing) and e.destination == TcpClient(7) for e in out)
    info = out[1]
    assert isinstance(info, Outgoing)
    assert list(info.message.known_teams) == ["Carologistics"]  # type: ignore[attr-defined]


def test_messages_missing_required_fields_are_dropped() -> None:
    g = Game()
    out = g.send(GameState_pb2.SetGameState())
    assert isinstance(out[0], LogEntry)
    assert g.box.flow.state is GameState.WAIT_START


def test_set_game_state_init_resets_to_boot() -> None:
    g = production_game(at=10)
    g.report(CYAN, ("C-BS", "BStype01", 9))
    out = g.send(GameState_pb2.SetGameState(state=GameState_pb2.GameState.INIT))
    assert (g.box.flow.state, g.phase, g.t) == (GameState.WAIT_START, Phase.PRE_GAME, 0.0)
    assert g.box.team_names == {CYAN: "", MAGENTA: ""}
    assert RekeyTeamChannel(CYAN, None) in out


def test_set_game_phase_jumps_and_resets_time() -> None:
    g = exploration_game()
    g.run_until(30)
    g.set_phase(Phase.PRODUCTION)
    assert (g.phase, g.t) == (Phase.PRODUCTION, 0.0)
    g.tick()
    assert g.box.orders.orders[1].active


def test_periods_of_always_sent_messages() -> None:
    g = Recorder(f16_config())
    g.start()
    g.beacon(CYAN, 1)
    g.run_for(12)
    assert gaps(g.times(BeaconSignal_pb2.BeaconSignal, Channel.PUBLIC)) == {1.0}
    assert gaps(g.times(GameState_pb2.GameState, Channel.PUBLIC)) == {1.0}
    assert gaps(g.times(GameState_pb2.GameState, ALL_TCP)) == {1.0}
    assert gaps(g.times(RobotInfo_pb2.RobotInfo, Channel.PUBLIC)) == {2.52}
    assert gaps(g.times(RobotInfo_pb2.RobotInfo, ALL_TCP)) == {0.28}  # 0.25 s on a 40 ms tick
    assert gaps(g.times(MachineInfo_pb2.MachineInfo, ALL_TCP)) == {0.28}
    beacons = g.sent(BeaconSignal_pb2.BeaconSignal, Channel.PUBLIC)
    assert [b.seq for b in beacons[:3]] == [1, 2, 3]
    assert (beacons[0].team_name, beacons[0].peer_name, beacons[0].number) == ("LLSF", "RefBox", 0)
    assert not beacons[0].HasField("team_color")


def test_version_info_bursts_after_boot_and_after_a_new_robot() -> None:
    g = Recorder(f16_config())
    g.run_for(10)
    boot = g.times(VersionInfo_pb2.VersionInfo, Channel.PUBLIC)
    assert len(boot) == 9 and gaps(boot) == {0.52}
    g.beacon(CYAN, 1)
    g.beacon(CYAN, 1)  # known robot now: no new burst
    g.run_for(10)
    assert len(g.times(VersionInfo_pb2.VersionInfo, Channel.PUBLIC)) == 19


def test_exploration_messages_only_in_exploration() -> None:
    g = Recorder(f16_config())
    g.start()
    g.run_until(0, Phase.EXPLORATION)
    assert g.times(ExplorationInfo_pb2.ExplorationInfo, Channel.PUBLIC) == [g.now]  # none in SETUP
    g.pause()
    g.run_for(3)
    assert len(g.times(ExplorationInfo_pb2.ExplorationInfo, Channel.PUBLIC)) >= 3  # also paused
    g.resume()
    g.run_until(0, Phase.PRODUCTION)
    n = len(g.times(ExplorationInfo_pb2.ExplorationInfo, Channel.PUBLIC))
    for team in Team:
        assert gaps(g.times(MachineReport_pb2.MachineReportInfo, Channel.of(team))) == {1.0}
        assert g.times(MachineReport_pb2.MachineReportInfo, Channel.PUBLIC) == []
    g.run_for(5)
    assert len(g.times(ExplorationInfo_pb2.ExplorationInfo, Channel.PUBLIC)) == n


def test_production_messages_bursts_and_content() -> None:
    g = Recorder(f16_config())
    g.start()
    g.run_until(0, Phase.PRODUCTION)
    start = g.now
    g.run_for(100)
    for team in Team:
        times = [t - start for t in g.times(MachineInfo_pb2.MachineInfo, Channel.of(team))]
        assert gaps(times[:30]) == {0.52}
        assert gaps(times[29:]) == {2.0}
    assert gaps(g.times(RingInfo_pb2.RingInfo, Channel.CYAN)) == {2.0}
    assert gaps(g.times(RingInfo_pb2.RingInfo, Channel.MAGENTA)) == {2.0}
    orders = g.times(OrderInfo_pb2.OrderInfo, Channel.PUBLIC)
    assert gaps(orders[:10]) == {0.52}
    assert 2.0 in gaps(orders[10:])
    info = g.sent(OrderInfo_pb2.OrderInfo, ALL_TCP)[-1]
    assert sorted(o.id for o in info.orders) == [1, 6, 7]  # active at t = 100
    assert len(g.sent(OrderInfo_pb2.OrderInfo, ALL_TCP)) == len(orders)

    team = g.sent(MachineInfo_pb2.MachineInfo, Channel.CYAN)[-1]
    assert team.team_color == CYAN
    rs2 = next(m for m in team.machines if m.name == "C-RS2")
    assert (rs2.type, rs2.state, rs2.zone, list(rs2.ring_colors)) == ("RS", "IDLE", 22, [2, 4])
    assert {m.name for m in team.machines} == {"C-BS", "C-DS", "C-RS1", "C-RS2", "C-CS1", "C-CS2"}
    assert all(not m.lights and not m.HasField("pose") for m in team.machines)

    full = g.sent(MachineInfo_pb2.MachineInfo, ALL_TCP)[-1]
    assert len(full.machines) == 12
    bs = next(m for m in full.machines if m.name == "M-BS")
    assert [(light.color, light.state) for light in bs.lights] == [(0, 0), (1, 0), (2, 1)]
    # Z21's centre moved 8.5 cm off the side wall (yaw 0: room for a robot at the face)
    assert (bs.pose.x, bs.pose.y) == (pytest.approx(-4.915, abs=1e-6), 0.75)
    rings = g.sent(RingInfo_pb2.RingInfo, Channel.CYAN)[-1]
    assert {(r.ring_color, r.raw_material) for r in rings.rings} == {(1, 2), (2, 1), (3, 0), (4, 0)}


def test_order_info_bursts_after_activation_and_scored_delivery() -> None:
    g = Recorder(f16_config())
    g.start()
    g.set_phase(Phase.PRODUCTION)  # the referee skips ahead
    g.run_until(120)
    before = len(g.times(OrderInfo_pb2.OrderInfo, Channel.PUBLIC))
    g.run_until(132)  # order 5 activates at 127
    assert len(g.times(OrderInfo_pb2.OrderInfo, Channel.PUBLIC)) - before >= 9
    g.run_until(150)
    g.deliver(CYAN, 2, (), 2)
    mark = len(g.times(OrderInfo_pb2.OrderInfo, Channel.PUBLIC))
    g.run_for(5.1)
    assert len(g.times(OrderInfo_pb2.OrderInfo, Channel.PUBLIC)) - mark >= 9
    latest = g.sent(OrderInfo_pb2.OrderInfo, Channel.PUBLIC)[-1]
    assert next(o for o in latest.orders if o.id == 1).quantity_delivered_cyan == 1


def test_game_state_points_lag_one_tick() -> None:
    g = production_game(at=10)
    g.deliver(MAGENTA, 2, (), 2)
    assert g.box.scoreboard.score(MAGENTA) == 30
    assert g.box.points[MAGENTA] == 0
    g.tick()
    assert g.box.points[MAGENTA] == 30


def test_attention_messages_go_to_tcp_only() -> None:
    g = production_game()
    g.prepare(CYAN, "C-DS")  # breaks
    attentions = [
        e
        for e in g.effects
        if isinstance(e, Outgoing) and isinstance(e.message, AttentionMessage_pb2.AttentionMessage)
    ]
    assert attentions and all(e.destination == ALL_TCP for e in attentions)


def test_prepare_over_tcp_or_public_is_dropped() -> None:
    g = production_game()
    from wireformat.msgs.llsf_msgs import MachineInstructions_pb2

    msg = MachineInstructions_pb2.PrepareMachine(team_color=0, machine="C-DS")
    msg.instruction_ds.gate = 1
    for origin in (SHELL, FromUdp(Channel.PUBLIC)):
        g.send(msg, origin)
        assert g.state("C-DS").value == "IDLE"


def test_every_message_sent_in_a_game_is_initialized() -> None:
    g = Game(f16_config())
    g.start()
    g.beacon(CYAN, 1, "A")
    g.run_until(1, Phase.EXPLORATION)
    g.report(CYAN, ("C-BS", "BStype01", 9))
    g.run_until(5, Phase.PRODUCTION)
    g.prepare(CYAN, "C-RS1", rs=None)
    g.maintenance(CYAN, 1, True)
    g.run_for(3)
    kinds = set()
    for e in g.effects:
        if isinstance(e, Outgoing):
            assert e.message.IsInitialized(), e.message.DESCRIPTOR.full_name
            kinds.add(e.message.DESCRIPTOR.name)
    assert kinds >= {
        "BeaconSignal", "GameState", "VersionInfo", "RobotInfo", "ExplorationInfo",
        "MachineReportInfo", "OrderInfo", "MachineInfo", "RingInfo", "AttentionMessage",
    }  # fmt: skip


def test_clock_jumping_back_resynchronises_without_moving_game_time() -> None:
    g = production_game(at=10)
    t = g.t
    g.box.tick(g.now - 5)
    assert g.t == t
    g.box.tick(g.now - 5 + TICK)
    assert abs(g.t - (t + TICK)) < 1e-9


def test_simulators_get_machine_info_in_the_tick_it_changed() -> None:
    """Emulator extension on the simulator link: a TCP client that sent SimTimeSync gets the
    full MachineInfo in every tick in which it changed; other TCP clients only periodically."""
    g = production_game(at=10)
    sim = TcpClient(7)
    sync = SimTimeSync_pb2.SimTimeSync(real_time_factor=0.0, paused=False)
    sync.sim_time.sec, sync.sim_time.nsec = 1, 0
    assert not [e for e in g.send(sync, sim) if isinstance(e, LogEntry) and e.level == "warning"]
    g.run_for(1.0)  # the periodic one reached it; nothing changed since
    g.clear()
    g.run_for(1.0)
    assert g.sent(MachineInfo_pb2.MachineInfo, sim) == []
    for _ in range(3):  # move the next periodic send away from the prepare's tick
        g.tick()
        if g.sent(MachineInfo_pb2.MachineInfo, ALL_TCP):
            break
    g.clear()
    g.prepare(CYAN, "C-BS", bs=(2, BaseColor.BLACK))
    g.tick()
    (pushed,) = g.sent(MachineInfo_pb2.MachineInfo, sim)
    assert next(m.state for m in pushed.machines if m.name == "C-BS") == "PROCESSING"
    assert g.sent(MachineInfo_pb2.MachineInfo, ALL_TCP) == []
    assert g.sent(MachineInfo_pb2.MachineInfo, SHELL) == []
    g.tick()
    assert len(g.sent(MachineInfo_pb2.MachineInfo, sim)) == 1  # once per change
    g.box.client_disconnected(7)
    g.clear()
    g.mps("C-BS", MachineCommands_pb2.DELIVERED)
    g.run_for(0.2)
    assert g.sent(MachineInfo_pb2.MachineInfo, sim) == []
