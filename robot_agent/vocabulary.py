"""Names shared by the mid and the low level: skills, facts, alignment stages, way-points.

The plan library calls skills by these names; the agent's shell binds a skill of the low
level to each (``SkillTable.bind``) and keeps the facts and evaluable predicates listed here in
the executive's database. One list, so that neither side guesses the other's spelling.

Skills (``act(name, *args)``):

* ``move_to_waypoint(waypoint)`` -- global plan plus local avoidance to a named way-point.
* ``look_around()`` -- turn on the spot once so that the tag camera sees what is around.
* ``align(machine, point, stage)`` -- the alignment controller (``AlignStage``) in front of a
  station point (``field_model.StationPoint``).
* ``gripper(action, machine, point)`` -- ``GripAction`` at a station point; the result is
  what the gripper holds afterwards; a pick that found the point empty fails with the reason
  ``NOTHING_THERE``.
* ``prepare_machine(machine, instruction)`` -- send a PrepareMachine; ``instruction`` is a
  tuple such as ``("BS", Side.OUTPUT, BaseColor.RED)``, ``("RS", RingColor.BLUE)``,
  ``("CS", "RETRIEVE_CAP")`` or ``("DS", gate)``.
* ``classify_light(machine)`` -- the light signal in front; the result is the pattern.
* ``report_observation(machine, zone, light)`` -- send an exploration observation upwards.

Facts and evaluable predicates/functions the plans read:

* ``(running)`` -- the game runs (context of the alignment plan, figure 6.7).
* ``(holding workpiece)`` -- the gripper holds a workpiece.
* ``(machine_state machine state)`` -- a ``field_model.MachineState`` value per machine.
* ``(shelf_empty machine point)`` -- the robot took the cap carrier of that shelf place, or
  found none there (the plans' own memory; the station refills its shelf once all are empty).
* predicate ``(waypoint_exists waypoint)`` -- the way-point is known (section 6.3.7).
* predicate ``(facing_machine machine)`` -- a tag of that machine is in view right now.
* function ``(zone_of_waypoint waypoint zone)`` -- the zone of a way-point (section 6.3.8).
* function ``(machine_in_zone zone machine)`` -- a machine seen in that zone.
* function ``(believed_zone machine zone)`` -- the zone the team believes a machine in (its
  TeamFieldBelief entry), for a machine whose pose nobody measured yet.
"""

from __future__ import annotations

import enum

from field_model import Side

MOVE_TO_WAYPOINT = "move_to_waypoint"
LOOK_AROUND = "look_around"
ALIGN = "align"
GRIPPER = "gripper"
PREPARE_MACHINE = "prepare_machine"
CLASSIFY_LIGHT = "classify_light"
REPORT_OBSERVATION = "report_observation"

RUNNING = "running"
HOLDING = "holding"
MACHINE_STATE = "machine_state"
WAYPOINT_EXISTS = "waypoint_exists"
FACING_MACHINE = "facing_machine"
ZONE_OF_WAYPOINT = "zone_of_waypoint"
MACHINE_IN_ZONE = "machine_in_zone"
BELIEVED_ZONE = "believed_zone"
SHELF_EMPTY = "shelf_empty"

NOTHING_THERE = "NOTHING_THERE"  # the gripper skill's reason for a pick at an empty point


class AlignStage(enum.IntEnum):
    """Alignment modes; the values of the thesis's action message (Listing 6.30)."""

    FINE = 1
    RAW_SAFE_DISTANCE = 2
    SAFE_DISTANCE = 3


class GripAction(enum.StrEnum):
    PICK = "pick"
    PLACE = "place"


def zone_waypoint(zone: int) -> str:
    """The way-point of a zone: ``Z10``."""
    return f"Z{zone}"


def machine_waypoint(machine: str, side: Side) -> str:
    """The way-point in front of a machine side at a safe distance: ``C-CS1-input``."""
    return f"{machine}-{side.name.lower()}"


def parse_machine_waypoint(waypoint: str) -> tuple[str, Side] | None:
    """``C-CS1-input`` -> (``C-CS1``, INPUT); None for any other name."""
    machine, _, side = waypoint.rpartition("-")
    try:
        return machine, Side[side.upper()]
    except KeyError:
        return None


def parse_zone_waypoint(waypoint: str) -> int | None:
    """``Z10`` -> 10; None for any other name."""
    if waypoint[:1] == "Z" and waypoint[1:].isdigit():
        zone = int(waypoint[1:])
        return zone if 1 <= zone <= 24 else None
    return None
