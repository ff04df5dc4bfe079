"""The 2016 RCLL referee box as an I/O-free core (rules-2016.md; refbox tag 2016-1).

The network shell feeds :class:`RefereeBox` every received message with its origin and the
clock's time, ticks it every 40 ms, and carries out the effects it returns.
"""

from field_model import MachineState
from refbox_emulator.config import (
    EmulatorConfig,
    Fixture,
    MachineDriver,
    ProcessingTimes,
    StrictModes,
    load_config,
    load_fixture,
)
from refbox_emulator.engine import RefereeBox
from refbox_emulator.game_state import GameState, Phase
from refbox_emulator.machine_model import MachineModelError
from refbox_emulator.outgoing import (
    ALL_TCP,
    AllTcp,
    Channel,
    Destination,
    Effect,
    FromUdp,
    LogEntry,
    Origin,
    Outgoing,
    RekeyTeamChannel,
    TcpClient,
)
from refbox_emulator.products import BaseColor, CapColor, Product, RingColor, Workpiece
from refbox_emulator.report import GameReport

__all__ = [
    "ALL_TCP",
    "AllTcp",
    "BaseColor",
    "CapColor",
    "Channel",
    "Destination",
    "Effect",
    "EmulatorConfig",
    "Fixture",
    "FromUdp",
    "GameReport",
    "GameState",
    "LogEntry",
    "MachineDriver",
    "MachineModelError",
    "MachineState",
    "Origin",
    "Outgoing",
    "Phase",
    "ProcessingTimes",
    "Product",
    "RefereeBox",
    "RekeyTeamChannel",
    "RingColor",
    "StrictModes",
    "TcpClient",
    "Workpiece",
    "load_config",
    "load_fixture",
]
