"""The example robot client's lockstep answer: a tick is acknowledged once the scripts it woke
have reached their next wait, with what they decided sent before the acknowledgement."""

from __future__ import annotations

import asyncio
from typing import Any

from examples.robot_client import MAX_SCRIPT_ROUNDS, ExampleRobot, RobotSettings
from tests.conftest import UNIT
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as link
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as sensors


class _LinkRecorder:
    """Stands in for the robot link's StreamClient: records what would be sent."""

    connected = True

    def __init__(self) -> None:
        self.sent: list[Any] = []

    def send(self, message: Any) -> None:
        self.sent.append(message)


def _lockstep_robot() -> tuple[ExampleRobot, _LinkRecorder]:
    robot = ExampleRobot(RobotSettings())
    recorder = _LinkRecorder()
    robot._link = recorder  # type: ignore[assignment]
    robot.welcome = link.SimRobotWelcome(accepted=True, lockstep=True)
    return robot, recorder


def _at(robot: ExampleRobot, seconds: int) -> None:
    frame = sensors.SimSensorFrame(seq=seconds)
    frame.sim_time.sec, frame.sim_time.nsec = seconds, 0
    robot.frame = frame


async def test_tick_waits_for_a_script_that_takes_many_rounds() -> None:
    robot, recorder = _lockstep_robot()
    _at(robot, 0)

    async def script() -> None:
        await robot.wait_until(1.0)
        for _ in range(100):  # far more loop rounds than a fixed guess would allow
            await asyncio.sleep(0)
        robot._send(link.SimCameraRequest(seq=5))
        await robot.wait_until(2.0)

    task = asyncio.ensure_future(script())
    await asyncio.sleep(0)
    _at(robot, 1)
    await robot._lockstep_tick(7)
    assert [type(m).__name__ for m in recorder.sent] == ["SimCameraRequest", "SimTickAck"]
    assert recorder.sent[1].tick == 7
    task.cancel()


async def test_tick_is_answered_when_a_script_waits_for_something_else() -> None:
    robot, recorder = _lockstep_robot()
    _at(robot, 0)
    never = asyncio.Event()

    async def script() -> None:
        await robot.wait_until(1.0)
        await never.wait()  # not the robot: the tick must not hang on it

    task = asyncio.ensure_future(script())
    await asyncio.sleep(0)
    _at(robot, 1)
    await asyncio.wait_for(robot._lockstep_tick(8), 10 * UNIT)
    assert [type(m).__name__ for m in recorder.sent] == ["SimTickAck"]
    assert MAX_SCRIPT_ROUNDS >= 100
    task.cancel()


async def test_tick_after_the_link_closed_sends_nothing() -> None:
    robot, recorder = _lockstep_robot()
    recorder.connected = False
    _at(robot, 1)
    await robot._lockstep_tick(9)
    assert recorder.sent == []
