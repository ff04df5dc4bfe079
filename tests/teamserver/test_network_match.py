"""The teamserver against the referee-box emulator as a process, robots on loopback.

Three scripted robots (perfect sensors: they read the fixture) explore what the teamserver asks;
the teamserver learns the field from their observations only and reports. The referee box's
score decides. Wall time only bounds liveness (multiples of UNIT); the verdict is the score.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from tests.conftest import UNIT
from tests.support.netmatch import (
    FieldTruth,
    Ports,
    Referee,
    ScriptedRobot,
    refbox_process,
    teamserver_process,
    wait_for,
)

pytestmark = [pytest.mark.network, pytest.mark.timeout(240 * UNIT)]
SPEED = 4.0  # 240 s of exploration take 60 s of wall time: a wide margin on a loaded machine


def reports(store: Path) -> list[tuple[str, int | None, str | None]]:
    with sqlite3.connect(store) as db:
        return list(db.execute("select machine, zone, type from machine_reports order by id"))


@pytest.mark.parametrize("scheduler", ["exploration", "random"])
async def test_three_robots_let_the_team_score_48_in_exploration(
    tmp_path: Path, scheduler: str
) -> None:
    ports = Ports()
    refbox = refbox_process(ports, tmp_path, SPEED)
    team = teamserver_process(ports, tmp_path, SPEED, "--scheduler", scheduler)
    referee = Referee(ports.tcp)
    truth = FieldTruth.load()
    robots = [ScriptedRobot(n, ports.robots, truth) for n in (1, 2, 3)]
    try:
        await refbox.start()
        await team.start()
        for robot in robots:
            await robot.start()
        await referee.start_exploration()
        await wait_for(lambda: referee.points >= 48, 120 * UNIT, "48 points")
        assert referee.points == 48 and referee.phase == 20
    finally:
        for robot in robots:
            await robot.close()
        await referee.close()
        await team.stop()
        await refbox.stop()
    sent = reports(tmp_path / "cyan.sqlite")
    zones = {m: z for m, z, _t in sent if z is not None}
    assert zones == {m: z for z, m in truth.zones.items() if m.startswith("C-")}
    assert len([1 for _m, z, _t in sent if z is not None]) == 6  # each zone reported once
    assert len([1 for _m, _z, t in sent if t is not None]) == 6


async def test_a_teamserver_killed_mid_match_resumes_from_its_store(tmp_path: Path) -> None:
    ports = Ports()
    refbox = refbox_process(ports, tmp_path, SPEED)
    team = teamserver_process(ports, tmp_path, SPEED)
    referee = Referee(ports.tcp)
    truth = FieldTruth.load()
    robots = [ScriptedRobot(n, ports.robots, truth, work=0.6) for n in (1, 2, 3)]
    again = teamserver_process(ports, tmp_path, SPEED)  # the same store
    try:
        await refbox.start()
        await team.start()
        for robot in robots:
            await robot.start()
        await referee.start_exploration()
        await wait_for(lambda: referee.points >= 8, 120 * UNIT, "a first report scored")
        team.kill()  # SIGKILL: no chance to flush anything
        assert team.proc is not None
        await team.proc.wait()
        acked_before = set().union(*(r.acked for r in robots))
        await again.start()
        await wait_for(lambda: referee.points >= 48, 120 * UNIT, "48 points after the restart")
        assert referee.points == 48
    finally:
        for robot in robots:
            await robot.close()
        await referee.close()
        await team.stop()
        await again.stop()
        await refbox.stop()
    store = tmp_path / "cyan.sqlite"
    with sqlite3.connect(store) as db:
        stored = {
            oid for (oid,) in db.execute("select robot_observation_id from robot_observations")
        }
        stored |= {
            oid for (oid,) in db.execute("select robot_observation_id from light_observations")
        }
        stored |= {
            oid for (oid,) in db.execute("select robot_observation_id from zone_observations")
        }
        matches = list(db.execute("select id from matches"))
    assert acked_before <= stored  # no acknowledged observation lost
    assert len(matches) == 1  # the restart resumed the match
    sent = reports(store)
    assert len([1 for _m, z, _t in sent if z is not None]) == 6  # no machine reported twice
    assert len([1 for _m, _z, t in sent if t is not None]) == 6
