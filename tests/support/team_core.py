"""A team core on an injected time, and the referee box messages its tests feed it."""

from __future__ import annotations

from typing import Any

from field_model import Team
from teamserver.core import CoreSettings, TeamCore
from teamserver.store.memory import MemoryRecord
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, ExplorationInfo_pb2, GameState_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs

GS = GameState_pb2.GameState
CYAN_ZONES = [1, 2, 3, 4, 5, 6, 7, 8, 9, 22, 11, 24]


def game_state(phase: int, t: float, state: int = GS.RUNNING) -> GameState_pb2.GameState:
    gs = GS(state=state, phase=phase, team_cyan="Carologistics")  # type: ignore[arg-type]
    gs.game_time.sec, gs.game_time.nsec = int(t), round((t % 1) * 1e9)
    return gs


def exploration_info() -> ExplorationInfo_pb2.ExplorationInfo:
    info = ExplorationInfo_pb2.ExplorationInfo()
    for z in CYAN_ZONES:
        info.zones.add(zone=z, team_color=0)  # type: ignore[arg-type]
    signal = info.signals.add(type="BStype01")
    for color, state in ((0, 0), (1, 1), (2, 0)):  # yellow only
        signal.lights.add(color=color, state=state)  # type: ignore[arg-type]
    return info


def beacon(number: int) -> BeaconSignal_pb2.BeaconSignal:
    b = BeaconSignal_pb2.BeaconSignal(
        seq=1,
        team_name="Carologistics",
        peer_name=f"R-{number}",
        number=number,
        team_color=0,  # type: ignore[arg-type]
    )
    b.time.sec, b.time.nsec = 0, 0
    return b


def core(store: MemoryRecord | None = None, **kw: Any) -> TeamCore:
    settings = CoreSettings(Team.CYAN, "Carologistics", o_min=3, **kw)
    c = TeamCore(settings, store)
    c.on_refbox(game_state(GS.EXPLORATION, 0.0), 0.0)
    c.on_refbox(exploration_info(), 0.0)
    return c


def tasks(out: Any) -> dict[int, prs.PrsTask]:
    return {r: m for r, m in out.to_robots if isinstance(m, prs.PrsTask) and not m.cancel}
