"""Lamp codes and their mapping to the referee box's exploration signals."""

from __future__ import annotations

import pytest

from robot_agent.vision import Lamp, LampState, code_of, code_of_specs, lamps_of, name_of
from wireformat.msgs.llsf_msgs import ExplorationInfo_pb2, MachineInfo_pb2


def test_codes_are_the_2016_exploration_numbers() -> None:
    # rules-2016.md 4.1: 1 G; 2 Y; 3 G+Y; 4 R; 5 R+G; 6 R+Y; 7 R+Y+G
    expected = {
        1: {Lamp.GREEN},
        2: {Lamp.YELLOW},
        3: {Lamp.GREEN, Lamp.YELLOW},
        4: {Lamp.RED},
        5: {Lamp.RED, Lamp.GREEN},
        6: {Lamp.RED, Lamp.YELLOW},
        7: {Lamp.RED, Lamp.YELLOW, Lamp.GREEN},
    }
    for code, lit in expected.items():
        assert lamps_of(code) == lit
        assert code_of(lit) == code
    assert name_of(6) == "R+Y" and name_of(0) == "dark"
    with pytest.raises(ValueError):
        lamps_of(8)


def test_enum_values_match_the_referee_box_messages() -> None:
    assert int(Lamp.RED) == MachineInfo_pb2.RED and int(Lamp.GREEN) == MachineInfo_pb2.GREEN
    assert int(LampState.BLINK) == MachineInfo_pb2.BLINK and int(LampState.ON) == MachineInfo_pb2.ON


def test_an_exploration_signal_maps_to_its_code() -> None:
    sig = ExplorationInfo_pb2.ExplorationSignal(type="R1type01")
    for color, state in ((MachineInfo_pb2.RED, MachineInfo_pb2.ON),
                         (MachineInfo_pb2.YELLOW, MachineInfo_pb2.OFF),
                         (MachineInfo_pb2.GREEN, MachineInfo_pb2.ON)):  # fmt: skip
        sig.lights.add(color=color, state=state)
    assert code_of_specs(sig.lights) == 5
    assert code_of_specs({Lamp.YELLOW: LampState.ON}) == 2
    with pytest.raises(ValueError):
        code_of_specs({Lamp.RED: LampState.BLINK})
