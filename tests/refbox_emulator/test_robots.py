"""Robot registry (rules-2016.md section 6) without an engine."""

from __future__ import annotations

from field_model import RCLL2016, Team
from refbox_emulator.robots import Beacon, RobotNotices, RobotRegistry, RobotState

CYAN = Team.CYAN


def beacon(number: int = 1, team: Team | None = CYAN, time: float = 0.0) -> Beacon:
    return Beacon(number, "Carologistics", f"R{number}", team, time, host="10.0.0.7")


def test_new_robot_is_announced_once_and_warnings_are_given() -> None:
    reg, out = RobotRegistry(RCLL2016), RobotNotices()
    reg.beacon(beacon(0, None, time=10.0), 0.0, out)
    assert out.new_robot
    texts = " | ".join(t for _, t in out.attentions)
    assert "number 0" in texts and "no team colour" in texts and "clock offset" in texts
    assert reg.listed() == []  # no team colour: not in RobotInfo
    again = RobotNotices()
    reg.beacon(beacon(0, None), 1.0, again)
    assert not again.new_robot


def test_same_number_in_another_team_is_another_robot() -> None:
    reg, out = RobotRegistry(RCLL2016), RobotNotices()
    reg.beacon(beacon(1), 0.0, out)
    reg.beacon(Beacon(1, "Solidus", "S1", Team.MAGENTA, 0.0), 0.0, out)
    assert len(reg.listed()) == 2


def test_lost_after_5_s_removed_after_1080_s() -> None:
    reg, out = RobotRegistry(RCLL2016), RobotNotices()
    reg.beacon(beacon(), 0.0, out)
    reg.tick(5.0, 0.0, out)
    assert not reg.robots[(1, "Carologistics")].lost
    reg.tick(5.04, 0.0, out)
    assert reg.robots[(1, "Carologistics")].lost
    reg.tick(1080.0, 0.0, out)
    assert reg.listed()
    reg.tick(1080.04, 0.0, out)
    assert reg.listed() == []


def test_maintenance_warning_and_revival_of_a_disqualified_robot() -> None:
    reg, out = RobotRegistry(RCLL2016), RobotNotices()
    reg.beacon(beacon(), 0.0, out)
    reg.set_maintenance(CYAN, 1, True, 0.0, out)
    reg.tick(1.0, 105.0, out)
    assert any("ends soon" in t for _, t in out.attentions)
    assert reg.robots[(1, "Carologistics")].maintenance_remaining(105.0) == 15.0
    reg.set_maintenance(CYAN, 1, False, 110.0, out)
    reg.set_maintenance(CYAN, 1, True, 200.0, out)
    robot = reg.robots[(1, "Carologistics")]
    assert (robot.state, robot.maintenance_cycles) == (RobotState.DISQUALIFIED, 2)
    reg.set_maintenance(CYAN, 1, False, 300.0, out)  # ended within 135 s: the referee revives it
    assert robot.state is RobotState.ACTIVE


def test_maintenance_of_an_unknown_robot_is_only_announced() -> None:
    reg, out = RobotRegistry(RCLL2016), RobotNotices()
    reg.set_maintenance(CYAN, 4, True, 0.0, out)
    assert out.attentions == [(CYAN, "Maintenance for unknown robot 4")]
