"""End to end: README's "Your team by hand on one host", command by command, as processes.

The README's block is read from README.md and run as it stands (``rcll`` as ``python -m
rcll_cli``), with the environment's ports moved (``--port-base``; the team commands are the
ones ``rcll sim`` prints for those ports, which must be the README's plus port options). The
team must score in exploration: a teamserver that hears no GameState, or agents that never get
a task, score 0.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import re
import signal
import sys
from pathlib import Path

import pytest

from match_runner.processes.ports import Ports
from tests.conftest import UNIT
from tests.support.free_ports import free_port_base
from wireformat.msgs.llsf_msgs import GameState_pb2
from wireformat.transport import Received, StreamClient

# one event loop: the team and the environment are processes, the test's own loop does not matter
pytestmark = [
    pytest.mark.e2e,
    pytest.mark.timeout(300 * UNIT),
    pytest.mark.asyncio(loop_factories=["asyncio"]),
]
ROOT = Path(__file__).resolve().parents[2]
SECTION = "### Your team by hand on one host"
#: liveness only (game seconds of exploration until the team scored); the verdict is points > 0
SCORE_WITHIN = 150.0
_PORT_OPTIONS = re.compile(r" --(robot-port|public|team|sim|teamserver) \S+")


def readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text[text.index(SECTION) :]
    block = section[section.index("```sh\n") + 6 :]
    return [line.strip() for line in block[: block.index("```")].splitlines() if line.strip()]


def python_rcll(command: str) -> list[str]:
    words = command.split()
    assert words[0] == "rcll", command
    return [sys.executable, "-m", "rcll_cli", *(w.strip("'") for w in words[1:])]


async def test_the_readmes_commands_by_hand_play_and_score_in_exploration(
    tmp_path: Path,
) -> None:
    commands = readme_commands()
    sim, team, referee = commands[0], commands[1:-2], commands[-2:]
    assert sim.startswith("rcll sim ") and all(c.startswith("rcll referee ") for c in referee)
    base = free_port_base()
    ports = Ports.offset(base)
    env = dict(os.environ)
    children: list[asyncio.subprocess.Process] = []

    async def spawn(
        args: list[str], name: str, pipe: bool = False, cwd: Path = tmp_path
    ) -> asyncio.subprocess.Process:
        out = asyncio.subprocess.PIPE if pipe else (tmp_path / f"{name}.out").open("wb")
        child = await asyncio.create_subprocess_exec(
            *args, cwd=cwd, env=env, stdout=out, stderr=asyncio.subprocess.STDOUT
        )
        children.append(child)
        return child

    views: list[GameState_pb2.GameState] = []

    def seen(received: Received) -> None:
        if isinstance(received.message, GameState_pb2.GameState):
            views.append(received.message)

    watch = StreamClient("127.0.0.1", ports.refbox_tcp, on_message=seen)
    try:
        env_args = [*python_rcll(sim), "--port-base", str(base), "--run-dir", str(tmp_path / "run")]
        # in the clone (the fixture's path is relative to it); the team in a folder of its own
        # (the teamserver's store file goes into its working folder)
        environment = await spawn(env_args, "sim", pipe=True, cwd=ROOT)
        assert environment.stdout is not None
        printed: list[str] = []
        while not printed or not printed[-1].startswith("Ctrl-C"):
            line = await asyncio.wait_for(environment.stdout.readline(), 60 * UNIT)
            assert line, "rcll sim ended before it printed its help"
            printed.append(line.decode().rstrip())
        drain = asyncio.get_running_loop().create_task(environment.stdout.read())
        at = printed.index("your team, each in its own terminal (one agent per robot):")
        told = [line.strip() for line in printed[at + 1 : -1]]
        assert [_PORT_OPTIONS.sub("", line) for line in told] == team  # the README's, moved
        for i, command in enumerate(told):
            await spawn(python_rcll(command), f"team-{i}")
        await watch.start()
        await watch.wait_connected(30 * UNIT)
        await asyncio.sleep(3.0)  # the agents connect while the game waits (no clock runs yet)
        for command in referee:
            words = python_rcll(command)
            done = await spawn([*words[:4], "--port", str(ports.refbox_tcp), *words[4:]], "ref")
            assert await asyncio.wait_for(done.wait(), 30 * UNIT) == 0

        def exploring() -> GameState_pb2.GameState | None:
            last = views[-1] if views else None
            ok = last is not None and last.phase == GameState_pb2.GameState.EXPLORATION
            return last if ok else None

        while True:
            state = exploring()
            if state is not None and (state.points_cyan > 0 or state.game_time.sec > SCORE_WITHIN):
                break
            assert all(c.returncode is None for c in children[: 1 + len(told)]), "a child died"
            await asyncio.sleep(0.5)
        assert state.points_cyan > 0, f"no points after {state.game_time.sec} s of exploration"
        print(f"cyan scored {state.points_cyan} at game time {state.game_time.sec} s")
    finally:
        await watch.close()
        for child in reversed(children):
            if child.returncode is None:
                child.send_signal(signal.SIGINT)
        for child in reversed(children):
            try:
                await asyncio.wait_for(child.wait(), 15 * UNIT)
            except TimeoutError:
                child.kill()
                await child.wait()
        with contextlib.suppress(NameError):
            drain.cancel()
