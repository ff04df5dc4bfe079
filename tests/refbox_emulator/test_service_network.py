"""The referee-box process shell on real loopback sockets: the network face of spec sections 3.4
and 6, team-channel encryption, UDP control rejection, and simulator time."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator

import pytest
from google.protobuf.message import Message

from refbox_emulator import Channel, EmulatorConfig
from refbox_emulator.config import Behaviour
from tests.support.netgame import NetGame, sim_time_sync, start_net_game, wait_for
from tests.support.netutil import eventually
from wireformat.msgs.llsf_msgs import (
    BeaconSignal_pb2,
    GameInfo_pb2,
    GameState_pb2,
    MachineCommands_pb2,
    MachineInfo_pb2,
    MachineInstructions_pb2,
    MachineReport_pb2,
    ProductColor_pb2,
    SimTimeSync_pb2,
    Team_pb2,
    VersionInfo_pb2,
)

pytestmark = [pytest.mark.timeout(60), pytest.mark.asyncio(loop_factories=["asyncio"])]
RUNNING = GameState_pb2.GameState.RUNNING


@pytest.fixture
async def game() -> AsyncIterator[NetGame]:
    g = await start_net_game()
    try:
        yield g
    finally:
        await g.close()


async def test_tcp_client_gets_version_and_game_info_first(game: NetGame) -> None:
    await eventually(lambda: len(game.tcp_inbox) >= 2)
    first, second = game.tcp_inbox[:2]
    assert isinstance(first, VersionInfo_pb2.VersionInfo)
    assert isinstance(second, GameInfo_pb2.GameInfo)
    assert list(second.known_teams) == ["Carologistics"]


async def test_public_channel_carries_refbox_beacon_and_game_state(game: NetGame) -> None:
    await game.advance(1.2)
    beacon = await wait_for(game.udp_inbox[Channel.PUBLIC], BeaconSignal_pb2.BeaconSignal)
    assert (beacon.team_name, beacon.peer_name, beacon.number) == ("LLSF", "RefBox", 0)
    assert not beacon.HasField("team_color")
    state = await wait_for(game.udp_inbox[Channel.PUBLIC], GameState_pb2.GameState)
    assert state.phase == GameState_pb2.GameState.PRE_GAME
    await wait_for(game.udp_inbox[Channel.PUBLIC], VersionInfo_pb2.VersionInfo)


async def test_control_messages_over_udp_are_rejected(game: NetGame) -> None:
    await game.send_udp(Channel.PUBLIC, GameState_pb2.SetGameState(state=RUNNING))
    await game.send_udp(
        Channel.CYAN, GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=Team_pb2.CYAN)
    )
    await game.advance(0.2)
    assert game.box.flow.state.name == "WAIT_START"
    assert game.box.team_names[0] == ""


async def test_set_team_name_switches_the_team_channel_to_aes(game: NetGame) -> None:
    await game.send_tcp(
        GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=Team_pb2.CYAN)
    )
    await game.send_tcp(
        GameInfo_pb2.SetTeamName(team_name="NoKeyTeam", team_color=Team_pb2.MAGENTA)
    )
    assert game.service.peers[Channel.CYAN].crypto.enabled
    assert not game.service.peers[Channel.MAGENTA].crypto.enabled
    # training start skips nothing here: names are set, so the game goes to SETUP
    await game.send_tcp(GameState_pb2.SetGameState(state=RUNNING))
    await game.send_tcp(GameState_pb2.SetGamePhase(phase=GameState_pb2.GameState.EXPLORATION))
    await game.advance(1.2)
    # a plaintext robot cannot read the keyed cyan channel; after switching crypto on it can
    await eventually(lambda: "CryptoModeMismatch" in game.udp_errors[Channel.CYAN])
    game.robot_crypto(Channel.CYAN, "randomkey")
    game.udp_inbox[Channel.CYAN].clear()
    await game.advance(1.2)
    info = await wait_for(game.udp_inbox[Channel.CYAN], MachineReport_pb2.MachineReportInfo)
    assert info.team_color == Team_pb2.CYAN
    # magenta has no key: plaintext
    await wait_for(game.udp_inbox[Channel.MAGENTA], MachineReport_pb2.MachineReportInfo)


async def test_game_time_follows_the_simulator_exactly(game: NetGame) -> None:
    await game.sync([0.0])  # the simulator's clock starts: the refbox's first tick
    await game.send_tcp(
        GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=Team_pb2.CYAN)
    )
    await game.send_tcp(GameState_pb2.SetGameState(state=RUNNING))
    assert game.box.flow.phase.name == "SETUP"
    await game.advance(10.0, step=0.5)
    assert game.box.flow.game_time == pytest.approx(10.0, abs=1e-6)
    await game.send_tcp(GameState_pb2.SetGameState(state=GameState_pb2.GameState.PAUSED))
    await game.advance(5.0, step=0.5)
    assert game.box.flow.game_time == pytest.approx(10.0, abs=1e-6)
    await game.send_tcp(GameState_pb2.SetGameState(state=RUNNING))
    await game.advance(290.0 + 0.04, step=1.0)
    assert game.box.flow.phase.name == "EXPLORATION"


async def test_machine_report_on_encrypted_team_channel_scores(game: NetGame) -> None:
    await game.send_tcp(
        GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=Team_pb2.CYAN)
    )
    await game.send_tcp(GameState_pb2.SetGameState(state=RUNNING))
    await game.send_tcp(GameState_pb2.SetGamePhase(phase=GameState_pb2.GameState.EXPLORATION))
    game.robot_crypto(Channel.CYAN, "randomkey")
    zone = game.box.params.zones["C-BS"]
    type_string = game.box.params.type_strings["BS"]
    report = MachineReport_pb2.MachineReport(team_color=Team_pb2.CYAN)
    report.machines.add(name="C-BS", type=type_string, zone=zone)
    await game.send_udp(Channel.CYAN, report)
    await game.advance(1.2)
    state = [m for m in game.tcp_inbox if isinstance(m, GameState_pb2.GameState)][-1]
    assert state.points_cyan == 8


async def test_first_sync_starts_the_clock_without_counting_the_jump_to_it(game: NetGame) -> None:
    # The referee starts the game before the simulator connects; the simulator has run a
    # while. Standing time (0 before the first sync) must not jump to 100 s of setup.
    await game.send_tcp(
        GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=Team_pb2.CYAN)
    )
    await game.send_tcp(GameState_pb2.SetGameState(state=RUNNING))
    await game.sync([100.0])
    assert game.service.clock.now() == 100.0
    assert (game.box.flow.phase.name, game.box.flow.game_time) == ("SETUP", 0.0)
    await game.sync([100.5])
    assert game.box.flow.game_time == 0.5


async def test_sim_time_is_taken_to_the_nanosecond(game: NetGame) -> None:
    # sec + nsec * 1e-9 would give 0.12000000000000001 and 7.5600000000000005
    game.service.clock.max_time_jump = 1e6  # these times jump far (the default bound is 60 s)
    for sim_time in (0.12, 0.24, 7.56, 540.04, 1234.56):
        await game.sync([sim_time])
        assert game.service.clock.now() == sim_time


async def _bs_prepared_in_production(game: NetGame) -> int:
    """Production, C-BS prepared by a robot on the keyed team channel between two syncs; returns
    the index in the TCP inbox from which the next sync's answer arrives."""
    await game.sync([0.0])
    await game.send_tcp(
        GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=Team_pb2.CYAN)
    )
    await game.send_tcp(GameState_pb2.SetGameState(state=RUNNING))
    await game.send_tcp(GameState_pb2.SetGamePhase(phase=GameState_pb2.GameState.PRODUCTION))
    await game.advance(2.0)
    game.robot_crypto(Channel.CYAN, "randomkey")
    for _ in range(10):  # right after a periodic MachineInfo: the next is 0.25 s away
        seen = len(game.tcp_inbox)
        await game.advance(0.04)
        if any(isinstance(m, MachineInfo_pb2.MachineInfo) for m in game.tcp_inbox[seen:]):
            break
    prepare = MachineInstructions_pb2.PrepareMachine(team_color=Team_pb2.CYAN, machine="C-BS")
    prepare.instruction_bs.side = MachineInstructions_pb2.OUTPUT
    prepare.instruction_bs.color = ProductColor_pb2.BASE_BLACK
    await game.send_udp(Channel.CYAN, prepare)
    assert game.box.machines["C-BS"].state.value == "PROCESSING"
    return len(game.tcp_inbox)


def _bs_state(info: Message) -> str:
    assert isinstance(info, MachineInfo_pb2.MachineInfo)
    return next(m.state for m in info.machines if m.name == "C-BS")


async def test_simulator_gets_machine_info_of_a_change_before_the_echo_of_its_tick(
    game: NetGame,
) -> None:
    """Emulator extensions on the simulator link: the change a prepare made goes out in the next
    tick, before that tick's SimTimeSync echo, whatever the 0.25 s period says."""
    mark = await _bs_prepared_in_production(game)
    sync = game.sim_time + 0.04
    await game.sync([sync])
    answer = [m for m in game.tcp_inbox[mark:] if not isinstance(m, GameState_pb2.GameState)]
    kinds = [type(m).__name__ for m in answer]
    assert kinds[-1] == "SimTimeSync" and "MachineInfo" in kinds, kinds
    pushed = [m for m in answer if isinstance(m, MachineInfo_pb2.MachineInfo)]
    assert _bs_state(pushed[-1]) == "PROCESSING"
    echo = answer[-1]
    assert isinstance(echo, SimTimeSync_pb2.SimTimeSync)
    assert echo.sim_time.sec + echo.sim_time.nsec / 1e9 == pytest.approx(sync)


async def test_without_extensions_the_simulator_link_is_a_real_refboxs() -> None:
    game = await start_net_game(EmulatorConfig(simulator_link_extensions=False))
    try:
        mark = await _bs_prepared_in_production(game)
        await game.sync([game.sim_time + 0.04])
        assert not any(isinstance(m, SimTimeSync_pb2.SimTimeSync) for m in game.tcp_inbox)
        infos = [m for m in game.tcp_inbox[mark:] if isinstance(m, MachineInfo_pb2.MachineInfo)]
        assert all(_bs_state(m) != "PROCESSING" for m in infos)  # not before its period
        await game.advance(0.28)
        infos = [m for m in game.tcp_inbox[mark:] if isinstance(m, MachineInfo_pb2.MachineInfo)]
        assert infos and _bs_state(infos[-1]) == "PROCESSING"
    finally:
        await game.close()


# -- behaving as the real 2016-1 refbox (--behave real-2016-1) ---------------------------------


async def _real_game() -> NetGame:
    return await start_net_game(EmulatorConfig(behaviour=Behaviour.REAL_2016_1))


async def _in_production(game: NetGame) -> None:
    """Named, RUNNING, PRODUCTION, with the clock base set by a first sync (each TCP message
    waits for the next 40 ms cycle)."""
    game.tcp.send(GameInfo_pb2.SetTeamName(team_name="Carologistics", team_color=Team_pb2.CYAN))
    game.tcp.send(GameState_pb2.SetGameState(state=RUNNING))
    game.tcp.send(GameState_pb2.SetGamePhase(phase=GameState_pb2.GameState.PRODUCTION))
    game.tcp.send(sim_time_sync(1.0))
    await eventually(lambda: game.box.flow.phase.name == "PRODUCTION", timeout=5.0)


async def test_real_behaviour_sends_game_state_once_per_wall_second_at_any_game_speed() -> None:
    """The simulator runs 10x here (0.4 game s per 40 ms); GameState still comes once a wall
    second, 10 game seconds apart, as from the real refbox (net.clp's period on wall time)."""
    game = await _real_game()
    try:
        await _in_production(game)
        start = len(game.udp_inbox[Channel.PUBLIC])
        t = 1.0
        for _ in range(55):  # 2.2 wall s
            t += 0.4
            game.tcp.send(sim_time_sync(t))
            await asyncio.sleep(0.04)
        states = [
            m for m in game.udp_inbox[Channel.PUBLIC][start:]
            if isinstance(m, GameState_pb2.GameState)
        ]  # fmt: skip
        assert 2 <= len(states) <= 3, len(states)  # not 22: one per wall second
        times = [s.game_time.sec for s in states]
        assert times[-1] - times[0] >= 8  # about 10 game s between two of them
        assert not any(isinstance(m, SimTimeSync_pb2.SimTimeSync) for m in game.tcp_inbox)
    finally:
        await game.close()


async def test_real_behaviour_re_fires_a_slide_base_once_per_sync_of_its_cycle() -> None:
    """One MachineAddBase with two clock-moving syncs in the same cycle adds two bases (and
    scores twice), as the real refbox does; alone, with one sync, it adds one."""
    game = await _real_game()
    try:
        await _in_production(game)
        await asyncio.sleep(0.2)
        rs = game.box.machines["C-RS1"]
        add = MachineCommands_pb2.MachineAddBase(machine_name="C-RS1")
        game.tcp.send_all([sim_time_sync(1.04), add])
        await eventually(lambda: rs.bases_added == 1, timeout=3.0)
        await asyncio.sleep(0.2)
        game.tcp.send_all([add, sim_time_sync(1.08), sim_time_sync(1.12)])
        await eventually(lambda: rs.bases_added >= 3, timeout=3.0)
        await asyncio.sleep(0.2)
        assert rs.bases_added == 3
        assert game.service.inbox.refired == 1
        assert game.service.report()["refired"] == 1
    finally:
        await game.close()


async def test_real_behaviour_sends_exploration_verdicts_only_during_exploration() -> None:
    game = await _real_game()
    try:
        await _in_production(game)
        mark = len(game.tcp_inbox)
        await asyncio.sleep(0.6)
        infos = [m for m in game.tcp_inbox[mark:] if isinstance(m, MachineInfo_pb2.MachineInfo)]
        assert infos
        for entry in infos[-1].machines:
            assert not entry.HasField("exploration_zone_state")
            assert not entry.HasField("exploration_type_state")
            assert not entry.HasField("correctly_reported")
    finally:
        await game.close()
