"""Play strength over seeded two-team matches (issue 11 point 7). Run by hand, not in CI.

    python benchmarks/bench_play_strength.py [--seeds 0-9 | --matches 10] [--workers 1]
        [--phases exploration,production] [--random-team alternate] [--out /tmp/play-bench]
        [--summaries DIR ...]

Each match is ``rcll match --lockstep --seed N`` (two teams of three robots, the real agents,
teamservers, simulator and emulator) played as its own process tree in ``OUT/seed-N`` on its
own port base (``--workers`` matches at once on ``--port-base`` 6000, 6100, ...). One match
takes about 7 minutes of wall time on 2 idle cores; parallel matches on 2 shared cores take
longer each (25-40 min with 3-5 at once on the loaded machine of 2026-12-16).

The random baseline (decision, the issue leaves it open): in every match one team plays the
tuned exploration scheduler (Algorithm 4, k 0.5, O_min 25) and the other the random baseline
of section 7.1.1; with ``--random-team alternate`` the random team is magenta for even seeds
and cyan for odd ones, so that neither colour's start spots favour one scheduler. Both teams
play the same production scheduler (the baseline is an exploration baseline). ``none`` plays
both teams tuned.

Printed per match: per team its scheduler, exploration points, whether it reached 48,
production points, products delivered and steps failed. Aggregate against the targets:

* exploration reaches 48 points for a (tuned) team in at least 9 of 10 matches;
* the tuned scheduler's median exploration points (and total points) beat the random
  baseline's;
* in production every team delivers at least one product in every match, and the median team
  scores at least 60 production points.

``--summaries DIR ...`` only reads the ``summary.json`` of match folders already played.
"""

from __future__ import annotations

import argparse
import json
import os
import queue
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
EXPLORATION_TARGET = 48
PRODUCTION_MEDIAN_TARGET = 60
PORT_STRIDE = 100


@dataclass(frozen=True)
class TeamResult:
    seed: int
    color: str
    scheduler: str
    exploration: int
    production: int
    total: int
    delivered: int
    steps_failed: int
    all_reported_at: float | None  # exploration game time when all six machines were scored


def seeds_of(text: str) -> list[int]:
    """``0-9`` or ``0,3,5``."""
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def random_color(seed: int, mode: str) -> str | None:
    if mode == "none":
        return None
    if mode == "alternate":
        return "magenta" if seed % 2 == 0 else "cyan"
    return mode


def play(seed: int, slot: int, args: argparse.Namespace) -> Path:
    """One match as a child process; its folder."""
    run_dir = Path(args.out) / f"seed-{seed}"
    cmd = [
        sys.executable, "-m", "match_runner", "match", "--lockstep", "--seed", str(seed),
        "--run-dir", str(run_dir), "--port-base", str(args.port_base + PORT_STRIDE * slot),
        "--phases", args.phases, "--log-level", "info",
    ]  # fmt: skip
    rnd = random_color(seed, args.random_team)
    if rnd is not None:
        cmd += ["--scheduler", f"{rnd}=random"]
    if args.production_time is not None:
        cmd += ["--production-time", str(args.production_time)]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    with open(run_dir.parent / f"seed-{seed}.out", "w") as console:
        code = subprocess.run(
            cmd, cwd=ROOT, env=env, stdout=console, stderr=subprocess.STDOUT,
            timeout=args.match_timeout, check=False,
        ).returncode  # fmt: skip
    print(f"seed {seed}: exit {code} after {time.monotonic() - started:.0f} s wall", flush=True)
    return run_dir


def results_of(run_dir: Path) -> list[TeamResult]:
    summary: dict[str, Any] = json.loads((run_dir / "summary.json").read_text())
    seed = int(summary.get("seed", -1))
    out = []
    for color, team in summary["teams"].items():
        phases = team.get("points_by_phase", {})
        failed = sum(
            len(order["teams"].get(color, {}).get("steps_failed", []))
            for order in summary.get("orders", [])
        )
        out.append(
            TeamResult(
                seed, color, team["scheduler"], int(phases.get("exploration", 0)),
                int(phases.get("production", 0)), int(team["points"]),
                int(team.get("products_delivered", 0)), failed,
                team.get("exploration", {}).get("all_reported_at"),
            )
        )  # fmt: skip
    return out


def print_match(results: list[TeamResult], summary: dict[str, Any]) -> None:
    game = summary.get("game", {})
    print(
        f"seed {results[0].seed}: {'played' if summary.get('played') else 'NOT played'}, "
        f"wall {summary.get('wall_seconds', 0):.0f} s, game {game.get('phase')} "
        f"t={game.get('game_time')}{' (overtime)' if game.get('overtime') else ''}"
    )
    for r in results:
        reached = "48" if r.exploration >= EXPLORATION_TARGET else "  "
        print(
            f"  {r.color:8s} {r.scheduler:12s} exploration {r.exploration:3d} {reached}  "
            f"production {r.production:3d}  total {r.total:3d}  delivered {r.delivered}  "
            f"steps failed {r.steps_failed}  all reported at {_secs(r.all_reported_at)}"
        )


def _secs(t: float | None) -> str:
    return "never" if t is None else f"{t:.0f} s"


def median_reported(results: list[TeamResult]) -> str:
    """Median time until all six machines were scored (never counts as the latest)."""
    times = sorted(r.all_reported_at if r.all_reported_at is not None else 1e9 for r in results)
    if not times:
        return "-"
    m = statistics.median(times)
    return "never" if m >= 1e9 else f"{m:.0f} s"


def median(values: list[int]) -> float:
    return statistics.median(values) if values else float("nan")


def aggregate(all_results: list[list[TeamResult]]) -> None:
    teams = [r for match in all_results for r in match]
    matches = len(all_results)
    tuned = [r for r in teams if r.scheduler == "exploration"]
    baseline = [r for r in teams if r.scheduler == "random"]
    reached = sum(
        any(r.exploration >= EXPLORATION_TARGET for r in m if r.scheduler == "exploration")
        for m in all_results
    )
    need = (9 * matches + 9) // 10
    print(f"\n{matches} matches, {len(teams)} team results")
    print(
        f"exploration: a tuned team reached {EXPLORATION_TARGET} in {reached} of {matches} "
        f"(target >= {need}): {'MET' if reached >= need else 'NOT met'}"
    )
    print(
        f"  tuned exploration points: median {median([r.exploration for r in tuned])}, "
        f"all {sorted(r.exploration for r in tuned)}"
    )
    if baseline:
        t_med, b_med = (
            median([r.exploration for r in tuned]),
            median([r.exploration for r in baseline]),
        )
        print(
            f"  random baseline exploration points: median {b_med}, "
            f"all {sorted(r.exploration for r in baseline)}"
        )
        tt, bt = median([r.total for r in tuned]), median([r.total for r in baseline])
        capped = t_med == b_med == EXPLORATION_TARGET
        print(
            f"tuned vs random: exploration median {t_med} vs {b_med} "
            f"({'beats' if t_med > b_med else 'does NOT beat'}"
            f"{': both at the phase maximum' if capped else ''}); "
            f"total median {tt} vs {bt} ({'beats' if tt > bt else 'does NOT beat'}; both teams "
            f"play the same production scheduler); all six reported at median "
            f"{median_reported(tuned)} vs {median_reported(baseline)}"
        )
    else:
        print("tuned vs random: no random team played (--random-team none)")
    delivered_all = all(r.delivered >= 1 for r in teams)
    p_med = median([r.production for r in teams])
    print(
        f"production: teams delivering at least one product {sum(r.delivered >= 1 for r in teams)}"
        f" of {len(teams)} ({'MET' if delivered_all else 'NOT met'}); production points median "
        f"{p_med} (target >= {PRODUCTION_MEDIAN_TARGET}: "
        f"{'MET' if p_med >= PRODUCTION_MEDIAN_TARGET else 'NOT met'}), "
        f"all {sorted(r.production for r in teams)}; deliveries "
        f"{sorted(r.delivered for r in teams)}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default=None, help="e.g. 0-9 or 0,2,5")
    parser.add_argument("--matches", type=int, default=10, help="seeds 0..N-1 (without --seeds)")
    parser.add_argument("--workers", type=int, default=1, help="matches played at once")
    parser.add_argument("--phases", default="exploration,production")
    parser.add_argument("--production-time", type=float, default=None)
    parser.add_argument(
        "--random-team", choices=("alternate", "cyan", "magenta", "none"), default="alternate"
    )
    parser.add_argument("--out", default="/tmp/play-bench")
    parser.add_argument(
        "--port-base", type=int, default=6000, help="of the first worker (+100 each)"
    )
    parser.add_argument("--match-timeout", type=float, default=3600.0, help="wall s per match")
    parser.add_argument("--summaries", nargs="*", default=None, help="match folders played")
    args = parser.parse_args()
    if args.summaries is not None:
        dirs = [Path(d) for d in args.summaries]
    else:
        seeds = seeds_of(args.seeds) if args.seeds else list(range(args.matches))
        workers = max(1, args.workers)
        slots: queue.Queue[int] = queue.Queue()
        for slot in range(workers):
            slots.put(slot)

        def in_a_slot(seed: int) -> Path:
            slot = slots.get()  # a port base no running match uses
            try:
                return play(seed, slot, args)
            finally:
                slots.put(slot)

        with ThreadPoolExecutor(max_workers=workers) as pool:
            dirs = list(pool.map(in_a_slot, seeds))
    all_results = []
    for run_dir in dirs:
        summary_file = run_dir / "summary.json"
        if not summary_file.exists():
            print(f"{run_dir}: no summary.json (the match was not played to its end)")
            continue
        summary = json.loads(summary_file.read_text())
        if not summary.get("played"):
            print(f"{run_dir}: not played ({summary.get('stopped_because')}), left out")
            continue
        results = results_of(run_dir)
        print_match(results, summary)
        all_results.append(results)
    if all_results:
        aggregate(all_results)


if __name__ == "__main__":
    main()
