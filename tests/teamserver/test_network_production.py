"""Production against the referee-box emulator as a process: the team builds and delivers.

The emulator runs in simulator mode; the test's machine hall plays the simulator (it tells the
referee box what robots do at machines over TCP, as the 2016 Gazebo plugins did). The teamserver
chooses an order, prepares machines over the encrypted team channel, and hands the steps to three
scripted robots. The verdict is the referee box's score.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from tests.conftest import UNIT
from tests.support.netmatch import (
    MachineHall,
    Ports,
    ProductionRobot,
    Referee,
    refbox_process,
    teamserver_process,
    wait_for,
)
from wireformat.msgs.llsf_msgs import GameState_pb2

pytestmark = [pytest.mark.network, pytest.mark.timeout(240 * UNIT)]
SPEED = 8.0


async def test_the_team_builds_and_delivers_a_product_it_chose(tmp_path: Path) -> None:
    ports = Ports()
    refbox = refbox_process(ports, tmp_path, SPEED, machines="simulator")
    team = teamserver_process(ports, tmp_path, SPEED)
    referee = Referee(ports.tcp)
    hall = MachineHall(ports.tcp)
    robots = [ProductionRobot(n, ports.robots, hall) for n in (1, 2, 3)]
    try:
        await refbox.start()
        await team.start()
        await hall.start()
        for robot in robots:
            await robot.start()
        await referee.start(GameState_pb2.GameState.PRODUCTION)
        await wait_for(lambda: referee.points >= 30, 150 * UNIT, "a delivered product scored")
        assert referee.phase == GameState_pb2.GameState.PRODUCTION
    finally:
        for robot in robots:
            await robot.close()
        await hall.close()
        await referee.close()
        await team.stop()
        await refbox.stop()
    with sqlite3.connect(tmp_path / "cyan.sqlite") as db:
        kinds = [
            k
            for (k,) in db.execute(
                "select kind from tasks where status = 'succeeded' order by task_id"
            )
        ]
        prepared = {m for (m,) in db.execute("select machine from prepares")}
    for step in ("prepare_cap", "dispose", "get_workpiece", "mount_cap", "deliver"):
        assert step in kinds
    # (whether a team MachineInfo showed each prepare taking before the robot was done depends
    # on timing: the re-send rule itself is unit-tested in test_core.py)
    assert {"C-BS", "C-CS1", "C-DS"} <= prepared
