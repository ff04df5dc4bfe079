"""The emulator's own MPS model for games without a simulator (rules-2016.md section 5.7).

It plays the part of the Festo PLCs: it carries out the refbox's commands (dispense, mount
ring, cap operation, deliver, reset) on tracked workpieces, takes the configured processing
time (production game time, so a pause freezes it) and then reports PROCESSED and DELIVERED
like a real station; a delivery station reports the delivered workpiece's composition. Whoever
moves workpieces (a robot stand-in, a test) calls :meth:`put`, :meth:`take`,
:meth:`take_from_shelf` and :meth:`feed_slide`. When a simulator drives the machines this
model is switched off (ARCHITECTURE.md, "Who owns machine time").
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from field_model import MachineType
from refbox_emulator.machines import (
    CsOperation,
    DeliverProduct,
    Dispense,
    MountRing,
    MpsCommand,
    MpsEvent,
    OperateCap,
    ResetMps,
)
from refbox_emulator.products import BaseColor, CapColor, Workpiece

SHELF_SLOTS = 3


class MachineModelError(Exception):
    """The caller asked for something the physical station cannot do (e.g. a second
    workpiece on an occupied input)."""


@dataclass(frozen=True, slots=True)
class DurationRange:
    """A processing time drawn uniformly from [low, high] seconds."""

    low: float
    high: float


@dataclass(frozen=True, slots=True)
class MpsReport:
    """An event the model reports for a station; ``workpiece`` is set on a DS PROCESSED
    (the delivered product)."""

    machine: str
    event: MpsEvent
    workpiece: Workpiece | None = None


@dataclass(slots=True)
class _Station:
    type: MachineType
    input: Workpiece | None = None
    output: Workpiece | None = None
    job: MpsCommand | None = None
    done_at: float | None = None
    cap: CapColor | None = None  # CS cap buffer
    shelf: int = SHELF_SLOTS
    slide: int = 0


@dataclass(slots=True)
class MachineModel:
    """Workpieces and processing timers of all 12 stations."""

    types: dict[str, MachineType]
    durations: dict[MachineType, DurationRange]
    shelf_caps: dict[str, CapColor]
    """Cap colour of each CS's shelf pieces (2016 simulation: CS1 GREY, CS2 BLACK)."""
    rng: random.Random
    _stations: dict[str, _Station] = field(init=False)

    def __post_init__(self) -> None:
        self._stations = {name: _Station(t) for name, t in self.types.items()}

    # -- the physical side (robots) ----------------------------------------------------------

    def put(self, machine: str, workpiece: Workpiece) -> MpsReport:
        """A workpiece placed on a station's input conveyor."""
        station = self._station(machine)
        if station.input is not None or station.type is MachineType.BS:
            raise MachineModelError(f"{machine} has no free input")
        station.input = workpiece
        return MpsReport(machine, MpsEvent.AVAILABLE)

    def take(self, machine: str) -> tuple[Workpiece, MpsReport]:
        """The workpiece at a station's output, taken away."""
        station = self._station(machine)
        if station.output is None:
            raise MachineModelError(f"nothing at the output of {machine}")
        workpiece, station.output = station.output, None
        return workpiece, MpsReport(machine, MpsEvent.RETRIEVED)

    def take_from_shelf(self, machine: str) -> Workpiece:
        """A clear base with a cap from a cap station's shelf (refilled when empty)."""
        station = self._station(machine)
        if station.type is not MachineType.CS:
            raise MachineModelError(f"{machine} has no shelf")
        station.shelf -= 1
        if station.shelf == 0:
            station.shelf = SHELF_SLOTS
        return Workpiece(BaseColor.CLEAR, [], self.shelf_caps[machine])

    def feed_slide(self, machine: str, workpiece: Workpiece) -> int:
        """A base put on a ring station's slide; returns the slide counter. The refbox is
        told with :meth:`Machine.add_base` (the caller's job, as for MachineAddBase)."""
        station = self._station(machine)
        if station.type is not MachineType.RS:
            raise MachineModelError(f"{machine} has no slide")
        del workpiece  # a base on the slide is consumed material
        station.slide += 1
        return station.slide

    def contents(self, machine: str) -> tuple[Workpiece | None, Workpiece | None, CapColor | None]:
        """(input, output, buffered cap) of a station."""
        s = self._station(machine)
        return s.input, s.output, s.cap

    # -- the refbox side ---------------------------------------------------------------------

    def command(self, cmd: MpsCommand, t: float, holds_cap: bool) -> None:
        """Carry out a refbox command; ``holds_cap`` is the refbox's view of the CS buffer
        (a reset drops the cap when the refbox has dropped it)."""
        station = self._station(cmd.machine)
        if isinstance(cmd, ResetMps):
            station.input = station.output = None
            station.job = station.done_at = None
            if not holds_cap:
                station.cap = None
            return
        if not isinstance(cmd, Dispense) and station.input is None:
            return  # nothing to work on: the station waits (the refbox sees no progress)
        duration = self.durations[station.type]
        station.job = cmd
        station.done_at = t + self.rng.uniform(duration.low, duration.high)

    def due(self, t: float) -> list[MpsReport]:
        """Events of every job finished by production time ``t``."""
        reports: list[MpsReport] = []
        for name, station in self._stations.items():
            if station.job is None or station.done_at is None or t < station.done_at:
                continue
            job, station.job, station.done_at = station.job, None, None
            reports.extend(self._finish(name, station, job))
        return reports

    def _finish(self, name: str, station: _Station, job: MpsCommand) -> list[MpsReport]:
        if isinstance(job, Dispense):
            station.output = Workpiece(job.color, [])
        elif isinstance(job, DeliverProduct):
            delivered, station.input = station.input, None
            return [MpsReport(name, MpsEvent.PROCESSED, delivered)]
        else:
            piece, station.input = station.input, None
            assert piece is not None
            if isinstance(job, MountRing):
                piece.rings.append(job.color)
            elif isinstance(job, OperateCap) and job.operation is CsOperation.RETRIEVE_CAP:
                station.cap, piece.cap = piece.cap, None
            elif isinstance(job, OperateCap):
                piece.cap, station.cap = station.cap, None
            station.output = piece
        return [MpsReport(name, MpsEvent.PROCESSED), MpsReport(name, MpsEvent.DELIVERED)]

    def _station(self, machine: str) -> _Station:
        try:
            return self._stations[machine]
        except KeyError:
            raise MachineModelError(f"no machine {machine!r}") from None
