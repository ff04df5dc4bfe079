"""What the stations physically do, and the events that tell the referee box about it.

The referee box owns the machine state machine (rules-2016.md 5.6); in simulation it declares
PROCESSED at once and leaves the physical durations to us (ARCHITECTURE.md, "Who owns machine
time"). So a station here: notices a workpiece at a prepared input (event AVAILABLE), holds it
for the processing time, changes it (ring, cap), puts it at the output (DELIVERED), notices it
being taken (RETRIEVED); a base station dispenses when the referee box shows it PROCESSING; a
ring station counts bases put on its slide (MachineAddBase); a delivery station consumes the
product and reports it by colours. These are exactly the 2016 Gazebo simulation's messages.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from field_model import MachineState, MachineType, Side, Team
from physics_sim.config import StationConfig
from physics_sim.geometry import SHELF_POINTS, StationPoint
from physics_sim.machines import Machine, shelf_workpiece_cap
from physics_sim.workpieces import (
    BaseColor,
    CapColor,
    RingColor,
    Workpiece,
    WorkpieceError,
    WorkpieceFactory,
)


class MpsEvent(enum.IntEnum):
    """Values equal ``llsf_msgs.MachineState`` (SetMachineState.state)."""

    AVAILABLE = 2
    DELIVERED = 4
    RETRIEVED = 5


@dataclass(frozen=True, slots=True)
class MachineStateReport:
    """SetMachineState for the referee box."""

    machine: str
    state: MpsEvent


@dataclass(frozen=True, slots=True)
class SlideBaseReport:
    """MachineAddBase: one base went onto a ring station's slide."""

    machine: str


@dataclass(frozen=True, slots=True)
class DeliveryReport:
    """SetOrderDeliveredByColor: a delivery station took this product."""

    team: Team
    base: BaseColor
    rings: tuple[int, ...]
    cap: CapColor


@dataclass(frozen=True, slots=True)
class ProductDiscarded:
    """A delivery station took a product the 2016 referee box cannot name (clear base or no
    cap); nothing is reported, but the world records it for logs and tests."""

    machine: str
    workpiece: str


RefboxReport = MachineStateReport | SlideBaseReport | DeliveryReport
StationEvent = RefboxReport | ProductDiscarded

_BUSY_STATES = frozenset({MachineState.PROCESSING, MachineState.PROCESSED})


@dataclass(slots=True)
class _Job:
    workpiece: Workpiece | None  # None: a base station dispensing
    remaining: float


class Station:
    """The process of one machine, driven by the world's steps and the referee box's info."""

    def __init__(
        self,
        machine: Machine,
        config: StationConfig,
        rng: np.random.Generator,
        factory: WorkpieceFactory,
    ) -> None:
        self.machine = machine
        self._cfg = config
        self._rng = rng
        self._factory = factory
        self.job: _Job | None = None
        self.finished: Workpiece | None = None  # processed, waiting for a free output
        self.awaiting_retrieval: StationPoint | None = None
        self.cap_buffer: CapColor | None = None  # cap station: cap held after a retrieve
        self._dispense_side: Side | None = None
        self._job_params: tuple[RingColor | None, bool | None] = (None, None)
        if machine.kind is MachineType.CS:
            self._refill_shelf()

    # -- helpers -------------------------------------------------------------------------------
    def _duration(self) -> float:
        t = self._cfg.times
        lo, hi = {
            MachineType.BS: t.bs,
            MachineType.RS: t.rs,
            MachineType.CS: t.cs,
            MachineType.DS: t.ds,
        }[self.machine.kind]
        return float(self._rng.uniform(lo, hi)) if hi > lo else float(lo)

    def _refill_shelf(self) -> None:
        cap = shelf_workpiece_cap(self.machine, self._cfg.cs1_cap, self._cfg.cs2_cap)
        for p in SHELF_POINTS[: self._cfg.shelf_slots]:
            if self.machine.contents.get(p) is None:
                self.machine.contents[p] = self._factory.make(BaseColor.CLEAR, cap=cap)

    @property
    def busy(self) -> bool:
        return self.job is not None or self.finished is not None

    def in_process(self) -> list[Workpiece]:
        """Workpieces inside the machine (not on a point)."""
        out = [w for w in (self.job.workpiece if self.job else None, self.finished) if w]
        return out

    # -- referee box ---------------------------------------------------------------------------
    def on_refbox_state(
        self, previous: str, state: str, late_steps: int = 0, dt: float = 0.0
    ) -> list[StationEvent]:
        """React to a change of the state string in MachineInfo, which the referee box made
        ``late_steps`` physics steps of ``dt`` seconds ago (0 when not known)."""
        job_before = self.job
        events = self._follow_state(previous, state)
        if late_steps > 0:
            self._catch_up(job_before, previous, state, late_steps, dt)
        return events

    def _catch_up(
        self, job_before: _Job | None, previous: str, state: str, steps: int, dt: float
    ) -> None:
        """Make processing time as if the change had reached us when it was made: a job it
        started (or resumed after DOWN) has run ``steps`` steps already; a job it paused (DOWN)
        ran that much too long. Credited step by step, as the stepped run sums it, so a job
        started late ends in the same step as one started on time."""
        job = self.job
        if job is None:
            return
        if job is not job_before or previous == MachineState.DOWN:
            for _ in range(steps):
                job.remaining -= dt
        elif state == MachineState.DOWN:
            for _ in range(steps):
                job.remaining += dt

    def _follow_state(self, previous: str, state: str) -> list[StationEvent]:
        m = self.machine
        events: list[StationEvent] = []
        if state == MachineState.BROKEN and previous != MachineState.BROKEN:
            # The referee removes the workpieces of a broken machine (rules-2016.md 5.6).
            self.job = None
            self.finished = None
            self.awaiting_retrieval = None
            for p in (StationPoint.CONVEYOR_INPUT, StationPoint.CONVEYOR_OUTPUT):
                if p in m.contents:
                    m.contents[p] = None
        if previous == MachineState.BROKEN and state == MachineState.IDLE:
            m.slide_count = 0  # loaded bases are voided on recovery
        if (
            m.kind is MachineType.BS
            and state in _BUSY_STATES
            and previous not in _BUSY_STATES
            and not self.busy  # back from DOWN: the dispense under way goes on
        ):
            side = m.instructions.bs_side
            if m.instructions.bs_color is not None and side is not None:
                self.job = _Job(None, self._duration())
                self._dispense_side = side
        if state == MachineState.PREPARED:
            events += self._take_input()
        return events

    # -- robots --------------------------------------------------------------------------------
    def on_placed(self, point: StationPoint) -> list[StationEvent]:
        """A robot put a workpiece on ``point`` (already stored in ``machine.contents``)."""
        if point is StationPoint.RING_SLIDE:
            self.machine.slide_count += 1
            return [SlideBaseReport(self.machine.name)]
        if point is StationPoint.CONVEYOR_INPUT:
            return self._take_input()
        return []

    def on_picked(self, point: StationPoint) -> list[StationEvent]:
        """A robot took the workpiece from ``point``."""
        events: list[StationEvent] = []
        if point == self.awaiting_retrieval:
            self.awaiting_retrieval = None
            events.append(MachineStateReport(self.machine.name, MpsEvent.RETRIEVED))
        if point in SHELF_POINTS and all(
            self.machine.contents.get(p) is None for p in SHELF_POINTS[: self._cfg.shelf_slots]
        ):
            self._refill_shelf()
        return events

    def _take_input(self) -> list[StationEvent]:
        m = self.machine
        wp = m.contents.get(StationPoint.CONVEYOR_INPUT)
        if wp is None or self.busy or m.kind is MachineType.BS:
            return []
        prepared = m.refbox_state == MachineState.PREPARED
        if not prepared:
            if not self._cfg.report_unprepared_input or self.awaiting_retrieval is not None:
                return []
            # A real MPS reports the workpiece; the referee box then breaks the machine.
            return [MachineStateReport(m.name, MpsEvent.AVAILABLE)]
        m.contents[StationPoint.CONVEYOR_INPUT] = None
        self.job = _Job(wp, self._duration())
        self._job_params = (m.instructions.rs_ring, m.instructions.cs_retrieve)
        return [MachineStateReport(m.name, MpsEvent.AVAILABLE)]

    # -- time ----------------------------------------------------------------------------------
    def advance(self, dt: float) -> list[StationEvent]:
        """Let ``dt`` seconds of processing pass (none while the machine is DOWN)."""
        m = self.machine
        if m.refbox_state == MachineState.DOWN:
            return []
        events: list[StationEvent] = []
        was_busy = self.busy
        if self.job is not None:
            self.job.remaining -= dt
            if self.job.remaining <= 0:
                job, self.job = self.job, None
                if job.workpiece is None:
                    self.finished = self._dispense()
                else:
                    events += self._finish(job.workpiece)
        if self.finished is not None:
            events += self._deliver()
        if was_busy and not self.busy:
            # the input's sensor sees a workpiece a robot put there while the machine worked
            # (the referee box may show a delivery station IDLE, so prepared again, at once)
            events += self._take_input()
        return events

    def _dispense(self) -> Workpiece | None:
        color = self.machine.instructions.bs_color
        return self._factory.make(color) if color is not None else None

    def _finish(self, wp: Workpiece) -> list[StationEvent]:
        m = self.machine
        ring, retrieve = self._job_params
        try:
            if m.kind is MachineType.RS and ring is not None:
                wp.mount_ring(ring)
            elif m.kind is MachineType.CS and retrieve is True:
                cap = wp.remove_cap()
                if cap is not None:
                    self.cap_buffer = cap
            elif m.kind is MachineType.CS and retrieve is False and self.cap_buffer is not None:
                wp.mount_cap(self.cap_buffer)
                self.cap_buffer = None
        except WorkpieceError:
            pass  # the physical product cannot take the step; it leaves unchanged
        if m.kind is MachineType.DS:
            if wp.base is BaseColor.CLEAR or wp.cap is None:
                return [ProductDiscarded(m.name, wp.describe())]
            return [DeliveryReport(m.team, wp.base, tuple(int(r) for r in wp.rings), wp.cap)]
        self.finished = wp
        return []

    def _deliver(self) -> list[StationEvent]:
        m = self.machine
        if self.finished is None:
            return []
        point = StationPoint.CONVEYOR_OUTPUT
        if m.kind is MachineType.BS and self._dispense_side is Side.INPUT:
            point = StationPoint.CONVEYOR_INPUT
        if m.contents.get(point) is not None:
            return []  # the conveyor end is blocked; wait until a robot clears it
        m.contents[point] = self.finished
        self.finished = None
        self.awaiting_retrieval = point
        return [MachineStateReport(m.name, MpsEvent.DELIVERED)]
