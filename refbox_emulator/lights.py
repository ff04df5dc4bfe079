"""Machine light signals: the seven exploration codes (section 4.1) and the production signals
of each machine state (section 5.4)."""

from __future__ import annotations

from dataclasses import dataclass

from field_model.lights import Lamp, LampState


@dataclass(frozen=True, slots=True)
class Lights:
    """The three lights of a machine's signal tower."""

    red: LampState = LampState.OFF
    yellow: LampState = LampState.OFF
    green: LampState = LampState.OFF

    def items(self) -> tuple[tuple[Lamp, LampState], ...]:
        """(colour, state) in the order RED, YELLOW, GREEN, as the refbox lists them."""
        return (
            (Lamp.RED, self.red),
            (Lamp.YELLOW, self.yellow),
            (Lamp.GREEN, self.green),
        )


ON, OFF, BLINK = LampState.ON, LampState.OFF, LampState.BLINK

ALL_OFF = Lights()
ALL_ON = Lights(ON, ON, ON)  # boot state of every machine
GREEN_ON = Lights(green=ON)
GREEN_BLINK = Lights(green=BLINK)
RED_ON = Lights(red=ON)
RED_BLINK = Lights(red=BLINK)
YELLOW_ON = Lights(yellow=ON)
YELLOW_BLINK = Lights(yellow=BLINK)
GREEN_YELLOW_ON = Lights(yellow=ON, green=ON)
BROKEN_LIGHTS = Lights(red=BLINK, yellow=BLINK)

LIGHT_CODES: tuple[int, ...] = (1, 2, 3, 4, 5, 6, 7)


def light_code_lights(code: int) -> Lights:
    """Steady lights of an exploration code: bit 0 green, bit 1 yellow, bit 2 red
    (1 G, 2 Y, 3 G+Y, 4 R, 5 R+G, 6 R+Y, 7 R+Y+G)."""
    if code not in LIGHT_CODES:
        raise ValueError(f"light code must be 1..7, not {code}")
    return Lights(
        red=ON if code & 4 else OFF,
        yellow=ON if code & 2 else OFF,
        green=ON if code & 1 else OFF,
    )
