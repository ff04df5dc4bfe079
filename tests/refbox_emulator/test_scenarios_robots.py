"""Scenarios R01-R03 of rules-2016.md section 8.5 (robots).
Each runs twice, direct and over the network (the ``games`` fixture, conftest.py)."""

from __future__ import annotations

import pytest

from field_model import Team
from refbox_emulator import ALL_TCP, Channel
from refbox_emulator.robots import RobotState
from tests.support.refbox_harness import GameBase, Games
from wireformat.msgs.llsf_msgs import RobotInfo_pb2

pytestmark = pytest.mark.timeout(60)
CYAN = Team.CYAN


def robot_state(g: GameBase, number: int) -> tuple[RobotState, int]:
    robot = g.box.robots.find(CYAN, number)
    return robot.state, robot.maintenance_cycles


def test_R01_second_maintenance_disqualifies(games: Games) -> None:
    g = games.production()
    g.beacon(CYAN, 1)
    assert robot_state(g, 1) == (RobotState.ACTIVE, 0)
    g.maintenance(CYAN, 1, True)
    assert robot_state(g, 1) == (RobotState.MAINTENANCE, 1)
    g.run_for(100)
    g.maintenance(CYAN, 1, False)
    assert robot_state(g, 1) == (RobotState.ACTIVE, 1)
    g.maintenance(CYAN, 1, True)
    assert robot_state(g, 1) == (RobotState.DISQUALIFIED, 2)


def test_R02_maintenance_longer_than_135_s_disqualifies(games: Games) -> None:
    g = games.production()
    g.beacon(CYAN, 2)
    g.maintenance(CYAN, 2, True)
    g.run_for(120)
    assert robot_state(g, 2)[0] is RobotState.MAINTENANCE
    g.run_for(15)
    assert robot_state(g, 2)[0] is RobotState.MAINTENANCE  # 135 s: still in the grace time
    g.run_for(0.1)
    assert robot_state(g, 2)[0] is RobotState.DISQUALIFIED
    g.run_for(1.9)
    g.maintenance(CYAN, 2, False)
    assert robot_state(g, 2)[0] is RobotState.DISQUALIFIED
    assert any("return refused" in a for a in g.attentions())


def test_R02_paused_time_does_not_count(games: Games) -> None:
    g = games.production()
    g.beacon(CYAN, 2)
    g.maintenance(CYAN, 2, True)
    g.run_for(100)
    g.pause()
    g.run_for(100)
    g.resume()
    g.run_for(30)
    g.maintenance(CYAN, 2, False)
    assert robot_state(g, 2)[0] is RobotState.ACTIVE


def test_R03_lost_robot_warned_once_and_still_listed(games: Games) -> None:
    g = games.production()
    g.beacon(CYAN, 3, "Alice")
    g.run_for(6)
    lost = [a for a in g.attentions() if "lost" in a]
    assert lost == ["Robot Alice lost"]
    g.run_for(3)
    assert [a for a in g.attentions() if "lost" in a] == lost
    tcp = g.sent(RobotInfo_pb2.RobotInfo, ALL_TCP)[-1]
    public = g.sent(RobotInfo_pb2.RobotInfo, Channel.PUBLIC)[-1]
    for info in (tcp, public):
        assert [r.name for r in info.robots] == ["Alice"]
    g.beacon(CYAN, 3, "Alice")
    g.run_for(6)
    assert len([a for a in g.attentions() if "lost" in a]) == 2  # warned again after being seen
