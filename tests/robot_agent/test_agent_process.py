"""``python -m robot_agent`` as a process: it joins a lockstep simulator, takes one exploration
task from the task sender (``robot_agent task``'s core), ends it in SUCCESS with the right
observations, and stops cleanly on SIGINT."""

from __future__ import annotations

import asyncio
import os
import signal
import sys
from pathlib import Path

import pytest

from field_model import Team
from physics_sim import ClockMode, HubConfig, SimulationHub
from physics_sim.service import SimService, SimServiceSettings
from robot_agent.task_sender import TaskOptions, TaskSender, build_task
from tests.conftest import UNIT
from tests.support.netutil import free_tcp_port, free_udp_port
from tests.support.shell_harness import MACHINE, ZONE, hall
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs

pytestmark = [pytest.mark.timeout(400), pytest.mark.asyncio(loop_factories=["asyncio"])]


async def test_the_agent_process_explores_a_zone_for_the_task_sender(tmp_path: Path) -> None:
    hub = SimulationHub(hall(), HubConfig(mode=ClockMode.LOCKSTEP, expected_robots=1))
    sim = SimService(
        hub, SimServiceSettings(robot_host="127.0.0.1", robot_port=0, refbox_host=None)
    )
    await sim.start()
    port = free_tcp_port()
    lines: list[str] = []
    task = build_task(Team.CYAN, 1, 1, TaskOptions("explore", zone=ZONE))
    sender = TaskSender("127.0.0.1", port, Team.CYAN, 1, task, show=lines.append)
    log = tmp_path / "agent.jsonl"
    args = [
        sys.executable, "-m", "robot_agent", "--sim", f"127.0.0.1:{sim.server.port}",
        "--teamserver", f"127.0.0.1:{port}", "--public", f"{free_udp_port()}/{free_udp_port()}",
        "--team", f"{free_udp_port()}/{free_udp_port()}", "--log-file", str(log),
    ]  # fmt: skip
    agent = await asyncio.create_subprocess_exec(
        *args, env=dict(os.environ), stdout=asyncio.subprocess.DEVNULL,
        stderr=asyncio.subprocess.DEVNULL,
    )  # fmt: skip
    try:
        result = await sender.run(180 * UNIT)  # liveness only: lockstep
        assert result.executionResult == prs.PrsTask.SUCCESS, result.failureText
        machines = [o for o in sender.observations if isinstance(o, obs.MachineObservation)]
        assert machines and {(o.machineName, o.machineZone) for o in machines} == {(MACHINE, ZONE)}
        assert any(
            line.startswith("light    C-RS1 in Z3: red OFF yellow ON green BLINK") for line in lines
        )
        agent.send_signal(signal.SIGINT)
        code = await asyncio.wait_for(agent.wait(), 10 * UNIT)
        assert code == 0
        text = log.read_text()
        assert '"event": "task succeeded"' in text and '"robot": 1' in text
    finally:
        if agent.returncode is None:
            agent.kill()
            await agent.wait()
        await sim.close()
