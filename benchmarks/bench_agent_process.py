"""The robot agent as a process: start-up time and CPU per simulated second.

    python benchmarks/bench_agent_process.py [--runs 3] [--seed 1]

Each run starts a lockstep simulator (in this process, one machine, no referee box), spawns
``python -m robot_agent`` and plays the teamserver with the task sender for one exploration of
the machine's zone and one move. Printed per run and as the median:

* start-up: wall seconds from spawning the process to its first beacon on the team link, and
  the CPU it used until then (imports and connecting; OpenCV loads later, off the event loop);
  the interpreter's own start-up (``python -c pass``) measured in the same run shows the load;
* the agent's CPU (user + system, from /proc) per simulated second over the tasks: all of it,
  and per phase (driving/looking vs. reading the light, which classifies 5 images a second).

Target: start-up well under a second; CPU <= 30 ms per simulated second while driving and
scanning (issue 10, point 4).
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from field_model import Team
from physics_sim import ClockMode, HubConfig, SimulationHub
from physics_sim.service import SimService, SimServiceSettings
from robot_agent.task_sender import TaskOptions, TaskSender, build_task
from tests.support.netutil import free_tcp_port, free_udp_port
from tests.support.shell_harness import ZONE, hall

TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    """User + system CPU of a process so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def interpreter_start() -> float:
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - started


async def one_run(seed: int) -> dict[str, float]:
    hub = SimulationHub(hall(seed), HubConfig(mode=ClockMode.LOCKSTEP, expected_robots=1))
    sim = SimService(hub, SimServiceSettings("127.0.0.1", 0, None))
    await sim.start()
    port = free_tcp_port()
    first_beacon = asyncio.get_running_loop().create_future()
    explore = build_task(Team.CYAN, 1, 1, TaskOptions("explore", zone=ZONE))
    sender = TaskSender("127.0.0.1", port, Team.CYAN, 1, explore, show=lambda line: None)
    args = [
        sys.executable, "-m", "robot_agent", "--sim", f"127.0.0.1:{sim.server.port}",
        "--teamserver", f"127.0.0.1:{port}", "--public", f"{free_udp_port()}/{free_udp_port()}",
        "--team", f"{free_udp_port()}/{free_udp_port()}", "--log-level", "warning",
    ]  # fmt: skip
    original = sender._on

    def on(conn, received):  # type: ignore[no-untyped-def]
        if not first_beacon.done():
            first_beacon.set_result(time.perf_counter())
        original(conn, received)

    sender.server._on_message = on
    result_task = asyncio.get_running_loop().create_task(sender.run(120))
    await asyncio.sleep(0.05)
    spawned = time.perf_counter()
    agent = await asyncio.create_subprocess_exec(*args, stderr=asyncio.subprocess.DEVNULL)
    try:
        startup = await asyncio.wait_for(first_beacon, 30) - spawned
        startup_cpu = cpu_seconds(agent.pid)
        cpu0, sim0 = startup_cpu, hub.world.time
        result = await result_task
        assert result.executionResult == result.SUCCESS, result.failureText
        cpu1, sim1 = cpu_seconds(agent.pid), hub.world.time
        move = build_task(Team.CYAN, 2, 1, TaskOptions("move", zone=6))
        mover = TaskSender("127.0.0.1", port, Team.CYAN, 1, move, show=lambda line: None)
        moved = await mover.run(120)
        assert moved.executionResult == moved.SUCCESS, moved.failureText
        cpu2, sim2 = cpu_seconds(agent.pid), hub.world.time
    finally:
        agent.terminate()
        await agent.wait()
        await sim.close()
    return {
        "startup_s": startup,
        "startup_cpu_s": startup_cpu,
        "explore_ms_per_sim_s": 1000 * (cpu1 - cpu0) / (sim1 - sim0),
        "move_ms_per_sim_s": 1000 * (cpu2 - cpu1) / (sim2 - sim1),
        "explore_sim_s": sim1 - sim0,
        "move_sim_s": sim2 - sim1,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rows = []
    for i in range(args.runs):
        bare = interpreter_start()
        row = asyncio.run(one_run(args.seed + i))
        row["python_pass_s"] = bare
        rows.append(row)
        print("  ".join(f"{k} {v:.3f}" for k, v in row.items()), flush=True)
    print(
        "median: " + "  ".join(f"{k} {statistics.median(r[k] for r in rows):.3f}" for k in rows[0])
    )
    print(f"load average: {os.getloadavg()[0]:.1f} (2 cores)")


if __name__ == "__main__":
    main()
