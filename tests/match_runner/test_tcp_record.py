"""The record of a game as the referee box's TCP clients see it (no I/O: messages in, figures
out), the summary built from it, and the ports of ``rcll match --refbox``."""

from __future__ import annotations

from pathlib import Path

import click
import pytest

from match_runner.match.cli import match_ports
from match_runner.match.observed_summary import observed_summary
from match_runner.match.settings import MatchSettings, TeamEntry
from match_runner.match.summary import summary_table
from match_runner.referee.tcp_record import TcpRecord
from match_runner.referee.view import RefereeView
from wireformat.msgs.llsf_msgs import GameState_pb2, MachineInfo_pb2, OrderInfo_pb2, Team_pb2

GS = GameState_pb2.GameState


class Game:
    """A referee box's TCP messages, fed to a view and a record as the referee does."""

    def __init__(self) -> None:
        self.view, self.record = RefereeView(), TcpRecord()

    def feed(self, message: object) -> None:
        self.view.update(message)
        self.record.take(message, self.view)

    def state(self, phase: int, t: float, cyan: int, magenta: int = 0) -> None:
        msg = GS(phase=phase, state=GS.RUNNING, points_cyan=cyan, points_magenta=magenta)  # type: ignore[arg-type]
        msg.game_time.sec, msg.game_time.nsec = int(t), round(t % 1 * 1e9)
        self.feed(msg)

    def verdicts(self, cyan: list[tuple[int, int]]) -> None:
        info = MachineInfo_pb2.MachineInfo()
        names = ["C-BS", "C-DS", "C-RS1", "C-RS2", "C-CS1", "C-CS2"]
        for name, (zone, kind) in zip(names, cyan, strict=True):
            info.machines.add(
                name=name, team_color=Team_pb2.CYAN,
                exploration_zone_state=zone, exploration_type_state=kind,
            )  # fmt: skip
        info.machines.add(name="M-BS", team_color=Team_pb2.MAGENTA)
        self.feed(info)

    def orders(self, delivered_cyan: int) -> None:
        info = OrderInfo_pb2.OrderInfo()
        info.orders.add(
            id=1, complexity=OrderInfo_pb2.Order.C0, base_color=1, cap_color=2,
            quantity_requested=1, quantity_delivered_cyan=delivered_cyan,
            quantity_delivered_magenta=0, delivery_period_begin=100,
            delivery_period_end=300, delivery_gate=0,
        )  # fmt: skip
        self.feed(info)


def test_phase_points_count_the_awards_a_lagging_game_state_shows_after_the_change() -> None:
    g = Game()
    g.state(GS.PRE_GAME, 0.0, 0)
    g.state(GS.SETUP, 0.5, 0)
    g.state(GS.EXPLORATION, 10.0, 8)
    g.state(GS.EXPLORATION, 239.9, 20)
    g.state(GS.PRODUCTION, 0.04, 26)  # an award of exploration's last tick, shown a tick late
    g.state(GS.PRODUCTION, 4.9, 26)
    g.state(GS.PRODUCTION, 200.0, 60)
    g.state(GS.PRODUCTION, 400.0, 52)  # production's sum may fall (a late delivery's minus)
    g.state(GS.POST_GAME, 400.1, 55)  # ... and its last award is shown in POST_GAME
    assert g.record.points_by_phase("cyan") == {"exploration": 26, "production": 29}
    assert g.record.phases == ["PRE_GAME", "SETUP", "EXPLORATION", "PRODUCTION", "POST_GAME"]


def test_all_reported_at_is_when_the_verdicts_on_all_six_machines_were_seen() -> None:
    g = Game()
    g.state(GS.EXPLORATION, 30.0, 0)
    g.verdicts([(1, 1)] * 5 + [(2, 0)])
    assert "cyan" not in g.record.all_reported_at
    g.state(GS.EXPLORATION, 42.5, 0)
    g.verdicts([(1, 1)] * 5 + [(2, 1)])
    g.state(GS.EXPLORATION, 50.0, 0)
    g.verdicts([(1, 1)] * 5 + [(2, 1)])
    assert g.record.all_reported_at == {"cyan": 42.5}


def test_a_delivery_is_a_rise_of_the_delivered_count_and_each_counts_once() -> None:
    g = Game()
    g.state(GS.PRODUCTION, 150.0, 0)
    g.orders(0)
    g.state(GS.PRODUCTION, 180.0, 20)
    g.orders(1)
    g.orders(1)  # the same count again: no second delivery
    assert g.record.deliveries == [
        {"order": 1, "team": "cyan", "game_time": 180.0, "phase": "PRODUCTION"}
    ]
    assert g.record.first_seen == {1: 150.0} and g.record.products_delivered("cyan") == 1
    assert g.record.orders[1]["complexity"] == "C0" and g.record.orders[1]["window"] == [100, 300]


def test_the_observed_summary_has_the_report_summary_s_shape_and_says_what_is_missing(
    tmp_path: Path,
) -> None:
    g = Game()
    g.state(GS.EXPLORATION, 20.0, 3)
    g.verdicts([(1, 1), (1, 2), (2, 0), (0, 0), (0, 0), (0, 0)])
    g.state(GS.PRODUCTION, 0.1, 4)
    g.orders(1)
    g.state(GS.POST_GAME, 901.0, 24)
    settings = MatchSettings(
        run_dir=tmp_path, teams=(TeamEntry("Carologistics", "cyan"),), refbox=("127.0.0.1", 4444)
    )
    outcome = {"played": True, "stopped_because": "game over", "exit_codes": {}}
    summary = observed_summary(settings, g.view, g.record, {}, outcome)
    team = summary["teams"]["cyan"]
    assert team["points"] == 24 and team["points_by_phase"] == {"exploration": 4, "production": 20}
    ex = team["exploration"]
    assert (ex["Zr"], ex["Zw"], ex["Lr"], ex["Lw"], ex["P"]) == (2, 1, 1, 1, 5)
    assert ex["refbox_points"] == 4 and ex["all_reported_at"] is None
    assert team["products_delivered"] == 1
    delivery = summary["orders"][0]["teams"]["cyan"]["deliveries"][0]
    assert delivery["points"] is None and delivery["outcome"] == "delivered"
    assert summary["source"] == "referee box TCP" and summary["not_available"]
    assert summary["game"] == {"phase": "POST_GAME", "game_time": 901.0, "overtime": False}
    table = summary_table(summary)
    assert "not available" in table and "delivered at 0.10" in table
    assert not any("verdicts" in n for n in summary["not_available"])


def test_points_without_any_verdict_in_machine_info_mark_the_criteria_unavailable(
    tmp_path: Path,
) -> None:
    g = Game()
    g.state(GS.EXPLORATION, 20.0, 8)
    g.verdicts([(0, 0)] * 6)  # a referee box that fills no exploration_*_state
    g.state(GS.POST_GAME, 30.0, 8)
    settings = MatchSettings(run_dir=tmp_path, refbox=("127.0.0.1", 4444))
    summary = observed_summary(settings, g.view, g.record, {}, {})
    assert any("no exploration verdicts" in n for n in summary["not_available"])


def test_an_external_refbox_s_ports_come_from_its_options_and_ours_from_the_base() -> None:
    ports = match_ports(5040, ("127.0.0.1", 5544), {"public": None, "cyan": "6001/6002",
                                                    "magenta": None})  # fmt: skip
    assert (ports.refbox_tcp, ports.public, ports.cyan, ports.magenta) == (
        5544, (4444, 4445), (6001, 6002), (4442, 4447)
    )  # fmt: skip
    assert (ports.robots, ports.teamservers) == (5050, (5060, 5061))
    with pytest.raises(click.BadParameter, match="only with --refbox"):
        match_ports(4440, None, {"public": "1/2", "cyan": None, "magenta": None})
    with pytest.raises(click.BadParameter, match="SEND/RECV"):
        match_ports(4440, ("h", 1), {"public": "4444", "cyan": None, "magenta": None})
    with pytest.raises(ValueError, match="need --refbox"):
        MatchSettings(run_dir=Path("x"), referee_only=True)
