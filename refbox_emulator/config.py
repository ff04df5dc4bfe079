"""Typed configuration of the emulator core and the fixed-game fixture format.

A fixture injects the parameterisation (zones, signals, rings, orders, down times) instead of
drawing it from the seeded RNG. Colours, complexities and zones are written by name
(``BLACK``, ``C2``, ``Z9``); numbers work too. ``load_config`` and ``load_fixture`` read a YAML
or JSON file (by suffix) at start-up; the engine itself does no I/O.
"""

from __future__ import annotations

import enum
import json
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainSerializer,
    model_validator,
)

from refbox_emulator.orders import OrderSpec
from refbox_emulator.parameters import DownPeriod, GameParameters
from refbox_emulator.products import BaseColor, CapColor, Complexity, Product, RingColor

E = TypeVar("E", bound=enum.IntEnum)


def _by_name(enum_type: type[E]) -> BeforeValidator:
    """Accept an enum member by name (case-insensitive, optional ``BASE_``/``RING_``/``CAP_``
    prefix as in the protobuf names) or by value."""

    def parse(value: Any) -> Any:
        if isinstance(value, str) and value.isdigit():
            return int(value)  # a JSON object key
        if isinstance(value, str):
            key = value.upper().removeprefix("BASE_").removeprefix("RING_").removeprefix("CAP_")
            try:
                return enum_type[key]
            except KeyError:
                raise ValueError(f"{value!r} is not a {enum_type.__name__}") from None
        return value

    return BeforeValidator(parse)


def _zone(value: Any) -> Any:
    if isinstance(value, str) and value.upper().startswith("Z"):
        value = int(value[1:])
    if not isinstance(value, int) or not 1 <= value <= 24:
        raise ValueError(f"{value!r} is not a zone Z1..Z24")
    return value


_AS_NAME = PlainSerializer(lambda member: member.name, return_type=str, when_used="json")
BaseName = Annotated[BaseColor, _by_name(BaseColor), _AS_NAME]
RingName = Annotated[RingColor, _by_name(RingColor), _AS_NAME]
CapName = Annotated[CapColor, _by_name(CapColor), _AS_NAME]
ComplexityName = Annotated[Complexity, _by_name(Complexity), _AS_NAME]
ZoneName = Annotated[int, BeforeValidator(_zone)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class MachineDriver(enum.StrEnum):
    """Who produces the MPS events."""

    AUTO = "auto"
    """INTERNAL until a simulator's SetMachineState, MachineAddBase or
    SetOrderDeliveredByColor arrives over TCP, SIMULATOR from then on."""
    INTERNAL = "internal"
    """The emulator's own machine model (games without a simulator)."""
    SIMULATOR = "simulator"
    """A simulator sends the events; PROCESSING becomes PROCESSED at once (2016 sim mode)."""
    MANUAL = "manual"
    """Every event, PROCESSED included, comes by SetMachineState (referee tools, tests),
    as with real PLCs."""


class Behaviour(enum.StrEnum):
    """Which referee box the emulator behaves as, where teams can tell them apart."""

    EMULATOR = "emulator"
    """The emulator's own timing: a simulator's sync ticks the game at once (echoed, with the
    MachineInfo pushed), periodic messages on the game clock (GameState once per game
    second), exploration verdicts in every phase."""
    REAL_2016_1 = "real-2016-1"
    """As the real refbox of tag 2016-1 (docs/match.md): rules run in 40 ms wall-time cycles
    over what arrived meanwhile, with its message re-fire (refbox_emulator.cycles); periodic
    messages on the wall clock (GameState once per wall second, whatever the game speed);
    exploration verdicts in MachineInfo only during EXPLORATION; no simulator-link
    extensions (no echo, no pushed MachineInfo)."""


class StrictModes(_Strict):
    """Rulebook behaviour instead of the refbox's quirks; every switch defaults to faithful."""

    distinct_point_events: bool = False
    """Count identical point events separately (refbox: they collapse, quirk 1)."""
    prepare_busy_machine_breaks: bool = False
    """A prepare for a machine that is not IDLE breaks it (refbox: silently ignored, quirk 6)."""
    exploration_reports_own_channel_only: bool = False
    """Accept a MachineReport only on the reporting team's private channel (refbox: any)."""
    no_overtime_on_zero_tie: bool = False
    """A 0:0 at the end of production ends the game (refbox: overtime on any tie)."""
    down_resume_without_entry_actions: bool = False
    """Leaving DOWN restores the state without re-running its entry actions (quirk 4)."""


class ProcessingTimes(_Strict):
    """Processing-time ranges [low, high] in seconds of the emulator's machine model
    (rulebook: CS 15-25 s, RS 40-60 s, DS 20-40 s, BS "minimum physical time")."""

    bs: tuple[float, float] = (2.0, 4.0)
    rs: tuple[float, float] = (40.0, 60.0)
    cs: tuple[float, float] = (15.0, 25.0)
    ds: tuple[float, float] = (20.0, 40.0)


class SignalSpec(_Strict):
    """Light code (1..7) and type string of a machine pair."""

    light_code: int = Field(ge=1, le=7)
    type: str


class OrderFixture(_Strict):
    """One order of a fixture; times are production seconds."""

    id: int
    complexity: ComplexityName | None = None
    base: BaseName
    rings: list[RingName] = []
    cap: CapName
    quantity: int = Field(ge=1)
    start: int
    end: int
    gate: int = Field(ge=1, le=3)
    activation: int

    @model_validator(mode="after")
    def _consistent(self) -> OrderFixture:
        if self.complexity is not None and int(self.complexity) != len(self.rings):
            raise ValueError(
                f"order {self.id}: {self.complexity.name} needs {int(self.complexity)} rings"
            )
        if self.end < self.start:
            raise ValueError(f"order {self.id}: window ends before it starts")
        return self

    def to_spec(self) -> OrderSpec:
        """The order as the engine uses it."""
        return OrderSpec(
            id=self.id,
            product=Product(self.base, tuple(self.rings), self.cap),
            quantity=self.quantity,
            start=self.start,
            end=self.end,
            gate=self.gate,
            activation=self.activation,
        )


class Fixture(_Strict):
    """A fixed game parameterisation (e.g. F16 of rules-2016.md section 8.0)."""

    zones: dict[str, ZoneName]
    yaw_deg: dict[str, float] = {}
    """Emulator extension: yaw of cyan machines in degrees (multiples of 45; default 0)."""
    signals: dict[str, SignalSpec]
    ring_stations: dict[str, tuple[RingName, RingName]]
    ring_costs: dict[RingName, int]
    orders: list[OrderFixture]
    down_periods: dict[str, tuple[float, float]] = {}

    @model_validator(mode="after")
    def _yaws(self) -> Fixture:
        for name, yaw in self.yaw_deg.items():
            if not name.startswith("C-") or yaw % 45:
                raise ValueError(f"yaw of {name}: cyan machines only, multiples of 45 degrees")
        return self

    def to_parameters(self) -> GameParameters:
        """The game parameterisation this fixture describes (validated)."""
        return GameParameters(
            zones=dict(self.zones),
            cyan_yaw_deg=dict(self.yaw_deg),
            light_codes={pair: s.light_code for pair, s in self.signals.items()},
            type_strings={pair: s.type for pair, s in self.signals.items()},
            rs_colors=dict(self.ring_stations),
            ring_costs=dict(self.ring_costs),
            orders=tuple(o.to_spec() for o in self.orders),
            down_periods={p: DownPeriod(a, b) for p, (a, b) in self.down_periods.items()},
        )


class VersionSpec(_Strict):
    """What VersionInfo announces (unverified default: the 1.1.0 release, whose game logic
    tag 2016-1 carries)."""

    major: int = 1
    minor: int = 1
    micro: int = 0
    string: str = "1.1.0"


class EmulatorConfig(_Strict):
    """Everything the emulator core is built from."""

    seed: int = 0
    """Seed of every random draw (field, signals, orders, shuffles, processing times)."""
    fixture: Fixture | None = None
    """A fixed parameterisation used for every game instead of a random one."""
    rules_profile: str = "rcll2016"
    known_teams: list[str] = ["Carologistics"]
    crypto_keys: dict[str, str] = {"Carologistics": "randomkey"}
    """Team name -> key; a team without a key gets an unencrypted team channel."""
    team_cipher: str = "aes-128-cbc"
    machine_driver: MachineDriver = MachineDriver.AUTO
    processing_times: ProcessingTimes = ProcessingTimes()
    shelf_caps: dict[str, CapName] = {"CS1": CapColor.GREY, "CS2": CapColor.BLACK}
    """Cap colour of each cap station's shelf in the machine model."""
    publish_machine_poses: bool = True
    """Emulator extension: fill Machine.pose in the full-detail MachineInfo for TCP clients."""
    simulator_link_extensions: bool = True
    """Emulator extensions for TCP clients that send SimTimeSync (simulators): echo each sync
    after its tick, and send the full MachineInfo in every tick in which it changed. False: the
    simulator link behaves as a real 2016 refbox's (no echo, MachineInfo every 0.25 s)."""
    behaviour: Behaviour = Behaviour.EMULATOR
    """REAL_2016_1 turns the simulator-link extensions off whatever the switch above says."""
    strict: StrictModes = StrictModes()
    version: VersionSpec = VersionSpec()

    @property
    def real(self) -> bool:
        """Behaves as the real 2016-1 refbox (:class:`Behaviour`)."""
        return self.behaviour is Behaviour.REAL_2016_1

    @property
    def sim_link_extensions(self) -> bool:
        """The simulator-link extensions are in force (asked for, and not the real refbox)."""
        return self.simulator_link_extensions and not self.real

    def key_for(self, team_name: str) -> str | None:
        """The crypto key of a team name, or None (team channel unencrypted)."""
        return self.crypto_keys.get(team_name)


def _read(path: Path) -> Any:
    text = path.read_text(encoding="utf-8")
    if path.suffix.lower() == ".json":
        return json.loads(text)
    import yaml  # type: ignore[import-untyped, unused-ignore]

    return yaml.safe_load(text)


def load_fixture(path: str | Path) -> Fixture:
    """Read a fixture file (YAML, or JSON by the ``.json`` suffix)."""
    return Fixture.model_validate(_read(Path(path)))


def load_config(path: str | Path) -> EmulatorConfig:
    """Read a config file (YAML or JSON); ``fixture`` may be inline or a path relative to it."""
    path = Path(path)
    data = _read(path)
    fixture = data.get("fixture") if isinstance(data, dict) else None
    if isinstance(fixture, str):
        data["fixture"] = _read(path.parent / fixture)
    return EmulatorConfig.model_validate(data)
