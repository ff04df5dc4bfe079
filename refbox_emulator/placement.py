"""Machine placement (rules-2016.md section 2.1) and the emulator's metric machine poses.

The 2016 refbox assigns a zone per machine only; the referee puts the machine anywhere in its
zone, in any orientation (rules-2016.md 1.3). As a documented emulator extension, every machine
also gets a metric pose for the simulator, placed as a referee would, so that a robot can serve
both faces:

* a yaw that is a multiple of 45 degrees, drawn per cyan machine among the yaws that *fit*
  its zone (below); the magenta machine gets the mirror pose of its cyan namesake (x -> -x,
  yaw -> 180 deg - yaw; field_model.mirror_pose), which fits the mirror zone by symmetry;
  the yaws of all six are drawn again until a robot can drive from the insertion areas to
  the front of every face (``refbox_emulator.reachability``: two machines turned towards each
  other in neighbouring zones can wall in a face);
* the zone centre, moved inwards just as far as needed (at most ``MAX_SHIFT``) so that in front
  of the input and the output face there is room for a robot: its centre, ``SERVE_DISTANCE``
  from the face, must stay ``EDGE_ROOM`` inside the field's edges (the walls). The footprint
  always stays inside the zone.

A yaw fits a zone if such a position exists. In the inner zones every yaw fits at the centre;
at the field's edges a face pointing at the wall does not fit, and a diagonal one fits with a
few centimetres of shift. Before this rule, zone centres with any yaw could leave a cap
station's input 0.58 m from a wall, where no robot can stand (seed 1). A fixture's yaw that
does not fit (only possible by hand) keeps the zone centre.
"""

from __future__ import annotations

import math
import random

from field_model import (
    FIELD_X,
    FIELD_Y,
    MACHINE_DEPTH,
    MACHINE_WIDTH,
    Pose2D,
    Team,
    counterpart,
    mirror_pose,
    mirror_zone,
    zone_bounds,
    zone_center,
)
from field_model.geometry import normalize_angle
from refbox_emulator.reachability import EDGE_ROOM, FACE_TO_ROBOT, unreachable_faces

PAIRS: tuple[str, ...] = ("BS", "DS", "RS1", "RS2", "CS1", "CS2")
"""Short machine names; C-X and M-X form the pair X."""

FIXED_CYAN_ZONES: dict[str, int] = {"C-BS": 9, "C-DS": 4}
_SHUFFLE_STEPS = 200
_PLACED_IN_ORDER = ("C-RS1", "C-RS2", "C-CS1", "C-CS2")  # the refbox's fixed internal order


def pair_of(name: str) -> str:
    """The pair (short name) of a machine name: ``C-RS1`` -> ``RS1``."""
    return name[2:]


def machine_name(team: Team, pair: str) -> str:
    """The machine of a team in a pair: (MAGENTA, ``RS1``) -> ``M-RS1``."""
    return f"{team.prefix}-{pair}"


def place_machines(rng: random.Random) -> dict[str, int]:
    """Zones of all 12 machines, generated from scratch as the 2016 refbox does.

    BS and DS are fixed, the four other cyan machines take the first four free zones of a
    shuffled cyan zone list, magenta mirrors cyan, then one RS pair and one CS pair swap sides.
    """
    zones = list(range(1, 13))
    for _ in range(_SHUFFLE_STEPS):
        i, j = rng.randrange(12), rng.randrange(12)
        zones[i], zones[j] = zones[j], zones[i]
    free = [z for z in zones if z not in FIXED_CYAN_ZONES.values()]
    placement = dict(FIXED_CYAN_ZONES)
    for name, zone in zip(_PLACED_IN_ORDER, free, strict=False):
        placement[name] = zone
    for name in list(placement):
        placement[counterpart(name)] = mirror_zone(placement[name])
    for swapped in (rng.choice(("RS1", "RS2")), rng.choice(("CS1", "CS2"))):
        cyan, magenta = machine_name(Team.CYAN, swapped), machine_name(Team.MAGENTA, swapped)
        placement[cyan], placement[magenta] = placement[magenta], placement[cyan]
    return placement


YAWS_DEG: tuple[float, ...] = tuple(45.0 * k for k in range(8))
MAX_SHIFT = 0.15  # how far a machine may move from its zone centre, per axis


def _axis_range(
    centre: float,
    zone: tuple[float, float],
    field: tuple[float, float],
    extent: float,
    reach: float,
) -> tuple[float, float] | None:
    """Where on one axis a machine centre may stand: footprint (half-``extent``) inside the
    zone, serving robots (``reach`` from the centre, both ways) ``EDGE_ROOM`` inside the field,
    at most ``MAX_SHIFT`` from the zone centre; None if nowhere."""
    lo = max(zone[0] + extent, field[0] + EDGE_ROOM + reach, centre - MAX_SHIFT)
    hi = min(zone[1] - extent, field[1] - EDGE_ROOM - reach, centre + MAX_SHIFT)
    return (lo, hi) if lo <= hi + 1e-9 else None


def fit_pose(zone: int, yaw_deg: float) -> Pose2D | None:
    """The pose nearest the zone centre with room to serve both faces, or None if ``yaw_deg``
    does not fit the zone (module docstring)."""
    yaw = normalize_angle(math.radians(yaw_deg))
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    x0, x1, y0, y1 = zone_bounds(zone)
    cx, cy = zone_center(zone)
    hd, hw = MACHINE_DEPTH / 2, MACHINE_WIDTH / 2
    xs = _axis_range(cx, (x0, x1), FIELD_X, hd * c + hw * s, FACE_TO_ROBOT * c)
    ys = _axis_range(cy, (y0, y1), FIELD_Y, hd * s + hw * c, FACE_TO_ROBOT * s)
    if xs is None or ys is None:
        return None
    return Pose2D(min(max(cx, xs[0]), xs[1]), min(max(cy, ys[0]), ys[1]), yaw)


def fitting_yaws(zone: int) -> list[float]:
    """The yaws (degrees, of ``YAWS_DEG``) that fit a zone."""
    return [yaw for yaw in YAWS_DEG if fit_pose(zone, yaw) is not None]


MAX_DRAWS = 1000  # yaw draws before a field is given up on (1,000 seeds needed at most 65)


def draw_yaws(rng: random.Random, zones: dict[str, int]) -> dict[str, float]:
    """A yaw per cyan machine, uniform among those that fit its zone (the magenta ones follow
    by mirroring), drawn again until a robot can reach every face of every machine from the
    insertion areas (``reachability``); ValueError if no draw of ``MAX_DRAWS`` does."""
    cyan_machines = [machine_name(Team.CYAN, pair) for pair in PAIRS]
    choices = {m: fitting_yaws(zones[m]) for m in cyan_machines}
    for _ in range(MAX_DRAWS):
        yaws = {m: choices[m][rng.randrange(len(choices[m]))] for m in cyan_machines}
        blocked = unreachable_faces(machine_poses(zones, yaws))
        if not blocked:
            return yaws
    raise ValueError(f"no yaws in {MAX_DRAWS} draws leave every face reachable: {blocked}")


def machine_poses(zones: dict[str, int], cyan_yaw_deg: dict[str, float]) -> dict[str, Pose2D]:
    """Metric pose of every machine: the fitted pose (or, for a yaw that does not fit, the zone
    centre) for cyan, its mirror pose for magenta.

    A magenta machine whose zone is not the mirror of its namesake's (possible only with a
    hand-written fixture) gets the pose fitted to its own zone with the mirrored yaw.
    """
    poses: dict[str, Pose2D] = {}
    for pair in PAIRS:
        cyan, magenta = machine_name(Team.CYAN, pair), machine_name(Team.MAGENTA, pair)
        yaw_deg = cyan_yaw_deg.get(cyan, 0.0)
        pose = _pose_in(zones[cyan], yaw_deg)
        poses[cyan] = pose
        mirrored = mirror_pose(pose)
        if zones[magenta] == mirror_zone(zones[cyan]):
            poses[magenta] = mirrored
        else:
            poses[magenta] = _pose_in(zones[magenta], math.degrees(mirrored.yaw))
    return poses


def _pose_in(zone: int, yaw_deg: float) -> Pose2D:
    fitted = fit_pose(zone, yaw_deg)
    if fitted is not None:
        return fitted
    x, y = zone_center(zone)
    return Pose2D(x, y, normalize_angle(math.radians(yaw_deg)))
