"""Whole matches against the real 2016-1 referee box, checked against its own console.

    python benchmarks/bench_real_refbox.py --refbox-dir DIR [--modes lockstep,paced]
        [--seeds 1,2,3] [--speed 2] [--exploration-time 240] [--production-time 900]

DIR is a real refbox built by the project's build script (it holds ``bin/llsf-refbox`` and
``run/cfg-match``: time sync on with estimation off, UDP peers on 127.255.255.255, teams
Carologistics and GRIPS). Not part of CI: CI has no copy of the refbox's sources.

For every mode and seed it starts that refbox (its ``match`` config, a fresh process per match),
plays ``rcll match --refbox 127.0.0.1:4444`` with two teams of three robots, stops the refbox
and reads its console (:mod:`match_runner.referee.refbox_stdout`). Printed per match and as a table:
points per team (exploration + production) and deliveries as the refbox scored them; machines
broken (all, and those right after a repeated message), deliveries "too many" and machine
messages handled twice in one rule cycle (the re-fire of issue 22); robots the teamserver lost
while they still beaconed; and whether the runner's summary equals the refbox's console (points,
deliveries, Zr/Zw/Lr/Lw). The target (issue 22, point 1): every team delivers at least 3
products in every match, no machine broken by a repeated message, nothing counted twice, no live
robot lost, summary equal. Machines the team broke itself (a fourth base on a ring station, a
workpiece to a station not prepared) are listed, not counted as a miss. The exit status is 1 if
a match misses the target.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from match_runner.referee.refbox_stdout import TeamTally, tally

ROOT = Path(__file__).resolve().parent.parent
TEAMS = {"cyan": "CYAN", "magenta": "MAGENTA"}
REFBOX_TCP = 4444
MIN_DELIVERIES = 3


def start_refbox(refbox_dir: Path, console: Path) -> subprocess.Popen[bytes]:
    run = refbox_dir / "run"
    refbox = subprocess.Popen(
        [str(refbox_dir / "bin" / "llsf-refbox"), "--cfg-dir", "cfg-match"],
        cwd=run,
        stdin=subprocess.DEVNULL,  # it turns terminal echo off on fd 0
        stdout=console.open("wb"),
        stderr=subprocess.STDOUT,
    )
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        if refbox.poll() is not None:
            raise RuntimeError(f"the refbox exited with {refbox.returncode}; see {console}")
        try:
            socket.create_connection(("127.0.0.1", REFBOX_TCP), timeout=0.5).close()
            return refbox
        except OSError:
            time.sleep(0.3)
    refbox.kill()
    raise RuntimeError(f"the refbox did not listen on TCP {REFBOX_TCP} within 30 s")


def stop_refbox(refbox: subprocess.Popen[bytes]) -> None:
    refbox.send_signal(signal.SIGTERM)
    try:
        refbox.wait(10)
    except subprocess.TimeoutExpired:
        refbox.kill()
        refbox.wait()


def play(args: argparse.Namespace, mode: str, seed: int) -> dict[str, Any]:
    name = f"{mode}-seed{seed}"
    run_dir = args.out / name
    console = args.out / f"{name}.refbox.out"
    clock = ["--lockstep"] if mode == "lockstep" else ["--speed", str(args.speed)]
    command = [
        sys.executable, "-m", "match_runner", "match", "--refbox", f"127.0.0.1:{REFBOX_TCP}",
        "--teams", "2", "--robots", "3", "--seed", str(seed), *clock,
        "--exploration-time", str(args.exploration_time),
        "--production-time", str(args.production_time), "--run-dir", str(run_dir),
    ]  # fmt: skip
    print(f"[{name}] {' '.join(command[2:])}", flush=True)
    refbox = start_refbox(args.refbox_dir, console)
    started = time.monotonic()
    try:
        with (args.out / f"{name}.out").open("wb") as out:
            done = subprocess.run(command, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT)
    finally:
        stop_refbox(refbox)
    wall = time.monotonic() - started
    refbox_said = tally(console.read_text(errors="replace").splitlines())
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    row: dict[str, Any] = {"match": name, "exit": done.returncode, "wall": round(wall, 1)}
    problems: list[str] = [] if done.returncode == 0 else [f"rcll match exited {done.returncode}"]
    lost = summary.get("robots_lost_while_playing", {})
    for colour, team in TEAMS.items():
        said = refbox_said.teams.get(team, TeamTally())
        seen = summary.get("teams", {}).get(colour, {})
        seen_verdicts = {k: seen.get("exploration", {}).get(k) for k in said.verdicts}
        row[colour] = {
            **{k: v for k, v in asdict(said).items() if k != "verdicts"},
            "verdicts": said.verdicts,
            "summary_points": seen.get("points"),
            "summary_delivered": seen.get("products_delivered"),
            "summary_verdicts": seen_verdicts,
            "lost_while_playing": lost.get(colour),
        }
        if said.deliveries < MIN_DELIVERIES:
            problems.append(f"{colour} delivered {said.deliveries} < {MIN_DELIVERIES}")
        if said.broken_by_repeat or said.too_many or said.repeated:
            problems.append(
                f"{colour}: broken by a repeat {said.broken_by_repeat}, too many "
                f"{said.too_many}, handled twice {said.repeated}"
            )
        if lost.get(colour) != 0:
            problems.append(f"{colour}: {lost.get(colour)} live robots lost")
        if seen.get("products_delivered") != said.deliveries:
            problems.append(
                f"{colour}: summary delivered {seen.get('products_delivered')} != refbox "
                f"{said.deliveries}"
            )
        if seen.get("points") != said.points or seen_verdicts != said.verdicts:
            problems.append(
                f"{colour}: summary {seen.get('points')} {seen_verdicts} != refbox "
                f"{said.points} {said.verdicts}"
            )
    row["problems"] = problems
    print(f"[{name}] {line(row)}", flush=True)
    for problem in problems:
        print(f"[{name}]   MISSED: {problem}", flush=True)
    return row


def line(row: dict[str, Any]) -> str:
    cells = [f"{row['wall']:6.0f} s"]
    for colour in TEAMS:
        t = row[colour]
        expl, prod = t["by_phase"].get("EXPLORATION", 0), t["by_phase"].get("PRODUCTION", 0)
        cells.append(
            f"{colour} {expl} + {prod} = {t['points']}, {t['deliveries']} deliveries, "
            f"lost {t['lost_while_playing']}"
        )
    broken = sum(len(row[c]["broken"]) for c in TEAMS)
    by_repeat = sum(row[c]["broken_by_repeat"] for c in TEAMS)
    twice = sum(row[c]["too_many"] + row[c]["repeated"] for c in TEAMS)
    cells.append(f"broken {broken} ({by_repeat} by a repeat), counted twice {twice}")
    return " | ".join(cells)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--refbox-dir", type=Path, default=os.environ.get("REFBOX_DIR"))
    parser.add_argument("--modes", default="lockstep,paced")
    parser.add_argument("--seeds", default="1,2,3")
    parser.add_argument("--speed", type=float, default=2.0, help="game s per wall s, paced mode")
    parser.add_argument("--exploration-time", type=float, default=240.0)
    parser.add_argument("--production-time", type=float, default=900.0)
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "bench-real-refbox")
    args = parser.parse_args()
    if args.refbox_dir is None or not (args.refbox_dir / "bin" / "llsf-refbox").exists():
        parser.error("--refbox-dir (or REFBOX_DIR): a folder with bin/llsf-refbox and run/")
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    if not set(modes) <= {"lockstep", "paced"}:
        parser.error(f"modes are lockstep and paced: {args.modes!r}")
    args.out.mkdir(parents=True, exist_ok=True)
    rows = [play(args, m, int(s)) for m in modes for s in args.seeds.split(",")]
    (args.out / "results.json").write_text(json.dumps(rows, indent=2))
    print("\nmatch            | wall     | " + " | ".join(TEAMS) + " | repeats")
    for row in rows:
        print(f"{row['match']:16} | {line(row)}")
    missed = [r["match"] for r in rows if r["problems"]]
    print(
        f"\n{len(rows) - len(missed)} of {len(rows)} matches meet the target; results in {args.out}"
    )
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
