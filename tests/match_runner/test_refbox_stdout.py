"""The real refbox's console, tallied: lines in the form the 2016-1 refbox prints them."""
# ruff: noqa: E501  (console lines are as long as the refbox prints them)

from __future__ import annotations

from match_runner.referee.refbox_stdout import tally

CONSOLE = """\
RefBox: using config dir cfg-match
07:51:13.426508 C: Correct partial report: C-CS2 (zone Z1). Awarding 3 points.
07:51:13.426898 C: Awarding 3 points to team CYAN: Correct partial exploration report for C-CS2: zone = Z1 (EXPLORATION @ 12.4)
07:51:19.468799 C: Awarding 5 points to team CYAN: Correct partial exploration report for C-DS: type = e3oMBn$u (EXPLORATION @ 29.05)
07:51:20.000001 C: Awarding -2 points to team MAGENTA: Wrong partial exploration report for M-RS1: zone = Z3 (EXPLORATION @ 31.5)
07:51:20.100001 C: Awarding -2 points to team MAGENTA: Wrong partial exploration report for M-RS1: type = abc (EXPLORATION @ 31.6)
07:52:09.980000 C: Add base to machine C-RS1
07:52:10.000000 C: Awarding 2 points to team CYAN: Added additional base to C-RS1 (PRODUCTION @ 80.2)
07:52:40.000000 C: Awarding 10 points to team CYAN: Mounted cap for order 1 (PRODUCTION @ 190)
07:52:41.000000 C: Awarding 20 points to team CYAN: Delivered item for order 1 (PRODUCTION @ 200.5)
07:52:41.040000 C: Delivered item for order 1 (too many)
07:52:43.000000 C: Awarding 1 points to team CYAN: Delivered item for order 5 (wrong delivery gate) (PRODUCTION @ 751.3)
07:52:44.000000 C: Awarding 5 points to team CYAN: Delivered item for order 3 (too late delivery) (PRODUCTION @ 836.35)
07:52:41.040100 C: Awarding 1 points to team CYAN: Delivered item for order 1 (too many) (PRODUCTION @ 200.6)
07:52:45.000000 C: Add base to machine C-RS1
07:52:45.039000 C: Add base to machine C-RS1
07:52:49.900000 C: Received state AVAILABLE for machine M-CS2
07:52:49.950000 C: Received state AVAILABLE for machine M-CS2
07:52:49.990000 C: Received state PROCESSED for machine M-CS2
07:52:50.000000 C: Machine M-CS2 broken: Input belt occupied
07:53:50.000000 C: Machine C-RS1 broken: C-RS1: too many additional bases loaded
"""


def test_awards_verdicts_deliveries_and_breakages_go_to_their_teams() -> None:
    t = tally(CONSOLE.splitlines())
    cyan, magenta = t.teams["CYAN"], t.teams["MAGENTA"]
    assert cyan.points == 3 + 5 + 2 + 10 + 20 + 1 + 1 + 5
    assert cyan.by_phase == {"EXPLORATION": 8, "PRODUCTION": 39}
    assert cyan.verdicts == {"Zr": 1, "Zw": 0, "Lr": 1, "Lw": 0}
    assert (cyan.deliveries, cyan.too_many, cyan.additional_bases) == (2, 1, 1)
    assert cyan.wrong_gate == 1
    assert cyan.repeated == 1  # the second of 07:52:45, not the one 35 s before
    assert cyan.broken == ["C-RS1: C-RS1: too many additional bases loaded"]
    assert cyan.broken_by_repeat == 0  # the team's own fault, no message handled twice
    assert magenta.points == -4 and magenta.verdicts == {"Zr": 0, "Zw": 1, "Lr": 0, "Lw": 1}
    assert magenta.broken == ["M-CS2: Input belt occupied"]
    assert magenta.repeated == 1  # AVAILABLE twice; PROCESSED is another message
    assert magenta.broken_by_repeat == 1  # 50 ms after the repeated AVAILABLE


def test_a_console_without_awards_has_no_teams() -> None:
    assert (
        tally(["RefBox: using config dir cfg-match", "07:00:00.0 C: Machine C-BS is up"]).teams
        == {}
    )
