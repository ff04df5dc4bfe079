"""A whole two-team exploration phase as ``rcll match`` plays it: wall time and where it goes.

    python benchmarks/bench_exploration_speed.py [--runs 1] [--seed 0] [--speed 0]

Each run starts ``python -m match_runner match --phases exploration`` in lockstep (or paced at
``--speed``) with two teams of three robots: ten processes (the referee-box emulator, the
simulator, two teamservers, six robot agents) in a fresh folder, and samples every descendant's
CPU (user + system, /proc) every 0.2 s, and the referee box's log for the start and the end of
the exploration (phase EXPLORATION to the next phase). Printed per run:

* wall seconds of the whole command and of the exploration, and the real-time factor;
* per process the CPU seconds spent during the exploration and per game second: where the time
  goes. The teamservers' share grows with wall time (their loop and the agents' keepalive
  beacons run on the wall clock), every other process's with game time;
* the CPU-bound floor: all CPU over 2 cores, the wall time an idle 2-core machine could not beat;
* the machine's load beside it (as the other benchmarks): ``python -c pass`` in the same run and
  the load average, and the outcome (points, last report time) to compare runs.

Target (issue 11 point 7): the 240 s exploration in at most 60 s of wall time on a 2-core
machine (>= 4x real time), in lockstep, the reproducible clock mode. Figures: README
"Performance".
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
TICKS = os.sysconf("SC_CLK_TCK")
SAMPLE = 0.2  # wall seconds between looks at /proc
CORES = 2


@dataclass
class Sampled:
    """CPU seconds by process name: the latest seen, and at the exploration's start."""

    cpu: dict[str, float] = field(default_factory=dict)
    at_start: dict[str, float] | None = None
    at_end: dict[str, float] | None = None
    names: dict[int, str] = field(default_factory=dict)


def _stat(pid: int) -> tuple[int, float] | None:
    """(parent pid, user + system CPU seconds) of a live process."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return int(fields[1]), (int(fields[11]) + int(fields[12])) / TICKS


def _name(pid: int) -> str:
    """A short name from a process's command line: module, colour and number."""
    try:
        words = [a.decode() for a in Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0") if a]
    except OSError:
        words = []
    if not words:
        return f"pid{pid}"
    parts = [words[words.index("-m") + 1] if "-m" in words else Path(words[0]).name]
    for flag in ("--color", "--number"):
        if flag in words:
            parts.append(words[words.index(flag) + 1])
    return "-".join(parts)


def _descendants(root: int) -> list[int]:
    parents: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit() and (stat := _stat(int(entry))) is not None:
            parents[int(entry)] = stat[0]
    found, frontier = [], [root]
    while frontier:
        pid = frontier.pop()
        children = [p for p, parent in parents.items() if parent == pid]
        found += children
        frontier += children
    return found


def _sample(root: int, into: Sampled) -> None:
    for pid in [root, *_descendants(root)]:
        if (stat := _stat(pid)) is not None:
            name = into.names.setdefault(pid, "match_runner" if pid == root else _name(pid))
            into.cpu[name] = stat[1]


def _phase_times(log: Path) -> dict[str, float]:
    """Wall time (epoch seconds) at which the referee box entered each phase."""
    out: dict[str, float] = {}
    if not log.exists():
        return out
    for line in log.read_text().splitlines():
        if '"event": "phase"' in line:
            entry = json.loads(line)
            stamp = datetime.fromisoformat(entry["timestamp"].replace("Z", "+00:00"))
            out.setdefault(entry["phase"], stamp.timestamp())
    return out


def _phase_end(phases: dict[str, float]) -> float:
    """When the exploration ended: the referee box moved on to production or ended the game."""
    return min(phases.get("PRODUCTION", math.inf), phases.get("POST_GAME", math.inf))


def interpreter_start() -> float:
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - started


def one_run(seed: int, speed: float | None, port_base: int, run_dir: Path) -> dict[str, Any]:
    args = [
        sys.executable, "-m", "match_runner", "match", "--phases", "exploration",
        "--seed", str(seed), "--run-dir", str(run_dir), "--port-base", str(port_base),
    ]  # fmt: skip
    args += ["--lockstep"] if speed is None else ["--speed", str(speed)]
    sampled = Sampled()
    log = run_dir / "refbox.log.jsonl"
    started = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.DEVNULL) as proc:
        while proc.poll() is None:
            _sample(proc.pid, sampled)
            if sampled.at_end is None:
                phases = _phase_times(log)
                if sampled.at_start is None and "EXPLORATION" in phases:
                    sampled.at_start = dict(sampled.cpu)
                if "PRODUCTION" in phases or "POST_GAME" in phases:
                    sampled.at_end = dict(sampled.cpu)
            time.sleep(SAMPLE)
    wall = time.perf_counter() - started
    summary = json.loads((run_dir / "summary.json").read_text())
    phases = _phase_times(log)
    start, end = sampled.at_start or {}, sampled.at_end or sampled.cpu
    cpu = {name: end.get(name, seconds) - start.get(name, 0.0) for name, seconds in end.items()}
    report = json.loads((run_dir / "refbox-report.json").read_text())
    return {
        "wall": wall,
        "phase_wall": _phase_end(phases) - phases.get("EXPLORATION", 0.0),
        "cpu": cpu,
        "summary": summary,
        "report": report,
    }


def show(n: int, result: dict[str, Any], python_start: float) -> None:
    cpu: dict[str, float] = result["cpu"]
    phase_wall: float = result["phase_wall"]
    report = result["report"]
    game = 240.0  # the exploration phase of rules-2016
    events = report["point_events"]
    last = max((e["game_time"] for e in events), default=0.0)
    print(
        f"run {n}: wall {result['wall']:.1f} s in all, exploration {phase_wall:.1f} s wall for "
        f"{game:.0f} game s = {game / phase_wall:.2f}x real time; python -c pass "
        f"{python_start * 1000:.0f} ms, load {os.getloadavg()[0]:.1f}"
    )
    print(f"  points {report['score']}, {len(events)} point events, the last at {last:.1f} s")
    total = sum(cpu.values())
    for name, seconds in sorted(cpu.items(), key=lambda kv: -kv[1]):
        print(f"  {name:26s} {seconds:7.2f} s CPU  {seconds / game * 1000:6.1f} ms/game s")
    print(
        f"  {'total':26s} {total:7.2f} s CPU  {total / game * 1000:6.1f} ms/game s; CPU-bound "
        f"floor {total / CORES:.1f} s wall on {CORES} idle cores "
        f"({game / (total / CORES):.2f}x); used {total / (CORES * phase_wall):.0%} of {CORES} "
        f"cores x wall"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--runs", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--speed", type=float, default=None, help="paced instead of lockstep")
    parser.add_argument("--port-base", type=int, default=7740)
    parser.add_argument("--run-dir", type=Path, default=None, help="keep the match folder here")
    ns = parser.parse_args()
    for n in range(1, ns.runs + 1):
        python_start = interpreter_start()
        run_dir = ns.run_dir / f"run{n}" if ns.run_dir else Path(tempfile.mkdtemp(prefix="bench-"))
        show(n, one_run(ns.seed, ns.speed, ns.port_base, run_dir), python_start)


if __name__ == "__main__":
    main()
