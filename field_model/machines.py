"""Machine names, types, teams and marker tag ids (rules-2016.md section 1.3)."""

from __future__ import annotations

import enum

from field_model.teams import Team


class MachineType(enum.StrEnum):
    BS = "BS"  # base station
    DS = "DS"  # delivery station
    RS = "RS"  # ring station
    CS = "CS"  # cap station


class MachineState(enum.StrEnum):
    """Production states of a machine; the value is the state string of MachineInfo
    (rules-2016.md section 5.4)."""

    IDLE = "IDLE"
    PREPARED = "PREPARED"
    PROCESSING = "PROCESSING"
    PROCESSED = "PROCESSED"
    READY_AT_OUTPUT = "READY-AT-OUTPUT"
    WAIT_IDLE = "WAIT-IDLE"
    BROKEN = "BROKEN"
    DOWN = "DOWN"


class Side(enum.IntEnum):
    """Machine side; values equal ``llsf_msgs.MachineSide``."""

    INPUT = 1
    OUTPUT = 2


_SHORT_NAMES = ("BS", "DS", "RS1", "RS2", "CS1", "CS2")
MACHINE_NAMES: tuple[str, ...] = tuple(f"{t.prefix}-{n}" for t in Team for n in _SHORT_NAMES)

_TAGS: dict[str, tuple[int, int]] = {
    "C-CS1": (1, 2),
    "C-CS2": (17, 18),
    "C-RS1": (33, 34),
    "C-RS2": (177, 178),
    "C-BS": (65, 66),
    "C-DS": (81, 82),
    "M-CS1": (97, 98),
    "M-CS2": (113, 114),
    "M-RS1": (129, 130),
    "M-RS2": (145, 146),
    "M-BS": (161, 162),
    "M-DS": (49, 50),
}
_BY_TAG: dict[int, tuple[str, Side]] = {}
for _name, (_inp, _out) in _TAGS.items():
    _BY_TAG[_inp] = (_name, Side.INPUT)
    _BY_TAG[_out] = (_name, Side.OUTPUT)


def _check(name: str) -> None:
    if name not in _TAGS:
        raise ValueError(f"unknown machine {name!r}; machines are {', '.join(MACHINE_NAMES)}")


def machine_team(name: str) -> Team:
    _check(name)
    return Team.CYAN if name.startswith("C-") else Team.MAGENTA


def machine_type(name: str) -> MachineType:
    _check(name)
    return MachineType(name[2:4])


def counterpart(name: str) -> str:
    """The other team's machine of the same name (C-RS1 <-> M-RS1)."""
    _check(name)
    return ("M" if name[0] == "C" else "C") + name[1:]


def tag_ids(name: str) -> tuple[int, int]:
    """(input, output) marker tag ids of a machine."""
    _check(name)
    return _TAGS[name]


def machine_of_tag(tag_id: int) -> tuple[str, Side] | None:
    """Machine name and side that carry a tag id, or None for an unknown id."""
    return _BY_TAG.get(tag_id)
