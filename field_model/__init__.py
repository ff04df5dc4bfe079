"""The shared field model of the RCLL: teams, zones, coordinates, mirroring, machine names, tag
ids, signal tower lamps and the rule constants of a rules profile. Geometry is defined here
once, for every process.

Pure data and functions; no I/O and no protobuf (numbers match the llsf_msgs enums so that
``Team(msg.team_color)`` and ``Zone(msg.zone)`` work directly).
"""

from field_model.geometry import Pose2D, mirror_pose, normalize_angle
from field_model.lights import Lamp, LampState
from field_model.machine_frame import (
    MACHINE_DEPTH,
    MACHINE_WIDTH,
    StationPoint,
    approach_pose,
    point_world,
    tag_pose,
    to_local,
    to_world,
)
from field_model.machines import (
    MACHINE_NAMES,
    MachineState,
    MachineType,
    Side,
    counterpart,
    machine_of_tag,
    machine_team,
    machine_type,
    tag_ids,
)
from field_model.rules import RCLL2016, RulesProfile, profile
from field_model.teams import Team
from field_model.zones import (
    FIELD_X,
    FIELD_Y,
    ZONE_HEIGHT,
    ZONE_WIDTH,
    ZONES,
    in_field,
    insertion_area,
    mirror_zone,
    start_positions,
    zone_bounds,
    zone_center,
    zone_of,
    zone_team,
)

__all__ = [
    "FIELD_X",
    "FIELD_Y",
    "MACHINE_DEPTH",
    "MACHINE_NAMES",
    "MACHINE_WIDTH",
    "RCLL2016",
    "ZONES",
    "ZONE_HEIGHT",
    "ZONE_WIDTH",
    "Lamp",
    "LampState",
    "MachineState",
    "MachineType",
    "Pose2D",
    "RulesProfile",
    "Side",
    "StationPoint",
    "Team",
    "approach_pose",
    "counterpart",
    "in_field",
    "insertion_area",
    "machine_of_tag",
    "machine_team",
    "machine_type",
    "mirror_pose",
    "mirror_zone",
    "normalize_angle",
    "point_world",
    "profile",
    "start_positions",
    "tag_ids",
    "tag_pose",
    "to_local",
    "to_world",
    "zone_bounds",
    "zone_center",
    "zone_of",
    "zone_team",
]
