"""The summary a match leaves (``summary.json``) and its printed table: points per team and
phase, the criteria of section 7.1.2, when all machines were reported, per order what was built
and delivered, and how the match went (wall time, exit codes, why it stopped)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from match_runner.match.criteria import exploration_criteria
from match_runner.match.orders import delivered, order_outcomes
from match_runner.match.settings import MatchSettings


def build_summary(
    settings: MatchSettings,
    report: dict[str, Any] | None,
    stores: dict[str, Path],
    outcome: dict[str, Any],
) -> dict[str, Any]:
    """The summary from the referee box's report, the teamservers' stores and the run's
    ``outcome`` (played, stopped_because, wall_seconds, exit_codes, ...)."""
    report = report or {}
    teams: dict[str, Any] = {}
    for team in settings.teams:
        key = team.color.upper()
        totals = report.get("phase_totals", {}).get(key, {})
        teams[team.color] = {
            "name": team.name,
            "robots": team.robots,
            "scheduler": team.scheduler,
            "k": team.k,
            "o_min": team.o_min,
            "points": report.get("score", {}).get(key, 0),
            "points_by_phase": {p.lower(): v for p, v in totals.items()},
            "exploration": exploration_criteria(report, key).to_dict(),
        }
    orders = order_outcomes(report, stores)
    for color, entry in teams.items():
        entry["products_delivered"] = delivered(orders, color)
    return {
        **outcome,
        "run_dir": str(settings.run_dir),
        "clock": settings.clock(),
        "seed": settings.seed,
        "fixture": str(settings.fixture) if settings.fixture else None,
        "phases": list(settings.phases),
        "game": {
            "phase": report.get("phase"),
            "game_time": report.get("game_time"),
            "overtime": report.get("overtime"),
        },
        "teams": teams,
        "orders": orders,
    }


def _num(value: Any) -> str:
    if value is None:
        return "-"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def summary_table(summary: dict[str, Any]) -> str:
    """The summary as a few readable lines."""
    lines = [
        f"match: {str(summary.get('stopped_because', '?')).splitlines()[0]}; {summary['clock']}, "
        f"wall {summary.get('wall_seconds', 0):.1f} s, game {summary['game'].get('phase')} "
        f"t={_num(summary['game'].get('game_time'))} s"
        + (" (overtime)" if summary["game"].get("overtime") else ""),
    ]
    criteria = ["Zr", "Zw", "Lr", "Lw", "Pz", "Pl", "P", "Rz", "Rl", "acc_Z", "acc_L"]
    lines.append(
        f"{'team':<22}{'total':>6}{'expl':>6}{'prod':>6}  "
        + " ".join(f"{c:>5}" for c in criteria)
        + "  all reported at  delivered"
    )
    for color, t in summary["teams"].items():
        phase = t["points_by_phase"]
        ex = t["exploration"]
        lines.append(
            f"{color + ' ' + t['name']:<22}{t['points']:>6}{phase.get('exploration', 0):>6}"
            f"{phase.get('production', 0):>6}  "
            + " ".join(f"{_num(ex[c]):>5}" for c in criteria)
            + f"  {_num(ex['all_reported_at']):>15}  {t['products_delivered']:>9}"
        )
    for order in summary["orders"]:
        product = order["product"] or {}
        parts_of = [product.get("complexity"), product.get("base"), *product.get("rings", [])]
        what = " ".join(str(x) for x in [*parts_of, product.get("cap")] if x)
        window = product.get("window")
        head = f"order {order['order']:>2} {what or '?':<30} window {window or '?'}"
        parts = []
        for color, t in order["teams"].items():
            deliveries = ", ".join(
                f"{d['outcome']}"
                + (f" {d['points']:+d}" if d["points"] is not None else "")
                + f" at {_num(d['game_time'])}"
                for d in t["deliveries"]
            )
            parts.append(
                f"{color}: steps {'/'.join(t['steps_done']) or '-'}"
                + (f" (failed {len(t['steps_failed'])})" if t["steps_failed"] else "")
                + (f"; {deliveries}" if deliveries else "")
            )
        lines.append(head + ("  " + "; ".join(parts) if parts else ""))
    if summary.get("not_available"):
        lines.append(
            f"(from the {summary.get('source')} messages, no game report: each delivery's "
            "points and judgement are not available; summary.json lists what is not)"
        )
    for name, code in summary.get("exit_codes", {}).items():
        if code not in (0, None):
            lines.append(f"{name} exited with code {code}")
    return "\n".join(lines)
