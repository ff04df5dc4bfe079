"""The simulator process shell against a stand-in for a real 2016 referee box's time handling
(tests/support/refbox_standin.py) on loopback: the message rate stays at the wall limit at
any speed, and a restarted simulator never sets a running game's clock back."""

from __future__ import annotations

import asyncio
import math
import sys

import pytest

from physics_sim import ClockMode, HubConfig, SimConfig, SimulationHub, World
from physics_sim.service import SimService, SimServiceSettings
from tests.conftest import UNIT
from tests.support.netutil import eventually
from tests.support.refbox_standin import GS, RealRefboxTime, RefboxStandIn
from tests.support.sim_harness import FAST_STATIONS, f16_poses

pytestmark = [pytest.mark.timeout(60), pytest.mark.asyncio(loop_factories=["asyncio"])]


def _service(port: int, speed: float) -> SimService:
    world = World(SimConfig(seed=5, stations=FAST_STATIONS), placement=f16_poses())
    hub = SimulationHub(world, HubConfig(mode=ClockMode.PACED, speed=speed))
    settings = SimServiceSettings(
        robot_host="127.0.0.1", robot_port=0, refbox_host="127.0.0.1", refbox_port=port
    )
    return SimService(hub, settings)


@pytest.mark.parametrize("speed", [10.0, math.inf])
async def test_a_real_refbox_gets_at_most_25_syncs_per_wall_second(speed: float) -> None:
    core = RealRefboxTime()
    async with RefboxStandIn(core, game_state_period=0.25) as refbox:
        loop = asyncio.get_running_loop()
        service = _service(refbox.port, speed)
        started = loop.time()
        await service.start()
        try:
            await eventually(lambda: len(refbox.syncs) >= 30, 10 * UNIT)
        finally:
            await service.close()
        span = loop.time() - started
    # whatever the machine's load: the limit holds for any window of wall time (+2), plus the
    # syncs of machine events (none here: no robot touches a machine)
    assert 30 <= len(refbox.syncs) <= span * 25 + 2
    assert refbox.sync_times == sorted(refbox.sync_times)
    assert service.hub.world.time > refbox.sync_times[-1] - 1e-9
    assert not core.went_back


async def test_a_restarted_simulator_does_not_touch_a_running_game() -> None:
    # the game runs in PRODUCTION; its clock stands at the last simulator's 285.7 s
    core = RealRefboxTime(phase=GS.PRODUCTION, state=GS.RUNNING, game_time=5.2, now=285.7)
    async with RefboxStandIn(core, game_state_period=0.25) as refbox:
        service = _service(refbox.port, 1.0)
        await service.start()
        try:
            await asyncio.wait_for(service.refused.wait(), 10 * UNIT)
        finally:
            await service.close()
        assert refbox.syncs == [] and refbox.others == []  # not one message
        assert core.game_time == 5.2 and not core.went_back
    reason = service.hub.refusal
    assert reason is not None and "PRODUCTION at game time 5.2 s" in reason


async def test_paused_the_game_takes_the_new_clock_and_goes_on_from_where_it_stood() -> None:
    core = RealRefboxTime(phase=GS.PRODUCTION, state=GS.PAUSED, game_time=5.2, now=285.7)
    async with RefboxStandIn(core, game_state_period=0.25) as refbox:
        service = _service(refbox.port, 1.0)
        await service.start()
        try:
            await eventually(lambda: len(refbox.syncs) >= 2, 10 * UNIT)
            await asyncio.sleep(2 * refbox.tick_period)  # ticks on the new clock, paused
            assert core.game_time == 5.2
            core.state = GS.RUNNING  # the referee resumes
            await eventually(lambda: core.game_time > 5.3, 10 * UNIT)
        finally:
            await service.close()
    assert service.hub.refusal is None and not core.went_back
    assert min(core.game_times) >= 5.2


async def test_a_reconnect_into_the_running_game_goes_on() -> None:
    core = RealRefboxTime()
    async with RefboxStandIn(core, game_state_period=0.25) as refbox:
        service = _service(refbox.port, 4.0)
        await service.start()
        try:
            await eventually(lambda: len(refbox.syncs) >= 3, 10 * UNIT)
            core.phase, core.state = GS.PRODUCTION, GS.RUNNING
            await eventually(lambda: core.game_time > 0.5, 10 * UNIT)
            before = len(refbox.syncs)
            refbox.drop_clients()  # a network blip: the game stands at our last time
            await eventually(lambda: len(refbox.syncs) >= before + 3, 10 * UNIT)
        finally:
            await service.close()
    assert service.hub.refusal is None and not core.went_back
    assert refbox.sync_times == sorted(refbox.sync_times)


async def test_the_simulator_process_refuses_saying_why() -> None:
    core = RealRefboxTime(phase=GS.PRODUCTION, state=GS.RUNNING, game_time=5.2, now=285.7)
    async with RefboxStandIn(core, game_state_period=0.25) as refbox:
        child = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "physics_sim", "--refbox", f"127.0.0.1:{refbox.port}",
            "--robot-host", "127.0.0.1", "--robot-port", "0", "--log-level", "warning",
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
        )  # fmt: skip
        try:
            _, err = await asyncio.wait_for(child.communicate(), 30 * UNIT)
        finally:
            if child.returncode is None:
                child.kill()
                await child.wait()
        assert refbox.syncs == [] and core.game_time == 5.2
    assert child.returncode == 2
    last = err.decode().strip().splitlines()[-1]
    assert last.startswith("error: not starting: the referee box's game is RUNNING in PRODUCTION")
    assert "rcll referee pause" in last
