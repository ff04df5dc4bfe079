"""The report book's re-sends when the referee box forgets (a restarted referee box starts a new
game with no records), and when the clock it is given goes back (a guard)."""

from __future__ import annotations

from field_model import Team
from teamserver.reporting import ReportBook
from teamserver.schedulers.base import ReportEntry


def _names(book: ReportBook, now: float, listed: set[str]) -> list[str]:
    msg = book.due(now, listed)
    return [] if msg is None else [m.name for m in msg.machines]


def test_entries_of_a_machine_the_referee_box_no_longer_lists_go_out_again() -> None:
    book = ReportBook(Team.CYAN, period=1.0, repeats=1)
    book.add([ReportEntry("C-BS", 9, None, "seen"), ReportEntry("C-BS", None, "BS", "read")])
    book.add([ReportEntry("C-CS1", 3, None, "seen")])
    assert _names(book, 10.0, set()) == ["C-BS", "C-CS1"]
    assert _names(book, 11.0, {"C-BS", "C-CS1"}) == []  # listed: done
    assert book.pending == [] and book.resent == []
    # the referee box restarted: its first MachineReportInfo lists nothing
    msg = book.due(12.0, set())
    assert msg is not None
    assert [(m.name, m.zone, m.type) for m in msg.machines] == [("C-BS", 9, "BS"), ("C-CS1", 3, "")]
    assert book.resent == ["C-BS", "C-CS1"]
    book.resent.clear()
    assert _names(book, 13.0, set()) == ["C-BS", "C-CS1"]  # until listed again
    assert _names(book, 14.0, {"C-BS", "C-CS1"}) == []
    assert book.resent == []


def test_a_machine_never_listed_is_not_taken_as_forgotten() -> None:
    book = ReportBook(Team.CYAN, period=1.0, repeats=1)
    book.add([ReportEntry("C-BS", 9, None, "seen")])
    assert _names(book, 1.0, set()) == ["C-BS"]
    assert _names(book, 1.5, set()) == []  # not due yet, and nothing was listed before
    assert book.resent == []


def test_a_clock_that_went_back_makes_pending_entries_due() -> None:
    book = ReportBook(Team.CYAN, period=1.0, repeats=3)
    book.add([ReportEntry("C-BS", 9, None, "seen")])
    assert _names(book, 40.0, set()) == ["C-BS"]
    # without the guard the entry would wait until 41 s
    assert _names(book, 0.5, set()) == ["C-BS"]
    assert _names(book, 1.0, set()) == []
    assert _names(book, 1.5, set()) == ["C-BS"]


def test_a_machine_forgotten_while_a_later_entry_of_it_is_pending_gets_its_earlier_one_too() -> (
    None
):
    # the rr3 drill run: C-DS's zone listed by the old referee box, its type proposed while the
    # referee box was down; the new one lists nothing: both must go to it, not the type alone
    book = ReportBook(Team.CYAN, period=1.0, repeats=1)
    book.add([ReportEntry("C-DS", 4, None, "seen")])
    assert _names(book, 36.0, set()) == ["C-DS"]
    assert _names(book, 37.0, {"C-DS"}) == []
    book.add([ReportEntry("C-DS", None, "DStype01", "read")])  # the referee box is down
    msg = book.due(42.0, set())  # the new referee box's first MachineReportInfo
    assert msg is not None
    assert [(m.name, m.zone, m.type) for m in msg.machines] == [("C-DS", 4, "DStype01")]
    assert book.resent == ["C-DS"]
