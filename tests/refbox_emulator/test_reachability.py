"""The referee's check that robots can reach every face of a layout (reachability.py)."""

from __future__ import annotations

import math
import random

from field_model import Pose2D
from refbox_emulator.placement import draw_yaws, machine_poses, place_machines
from refbox_emulator.reachability import EDGE_ROOM, serving_spots, unreachable_faces


def test_serving_spots_stand_in_front_of_the_input_and_the_output_face() -> None:
    (ix, iy), (ox, oy) = serving_spots(Pose2D(3.0, 2.25, math.pi / 2))
    assert math.isclose(ix, 3.0, abs_tol=1e-9) and math.isclose(iy, 2.25 + 0.725)
    assert math.isclose(ox, 3.0, abs_tol=1e-9) and math.isclose(oy, 2.25 - 0.725)


def test_a_lone_machine_in_the_open_field_is_reachable_from_both_sides() -> None:
    assert unreachable_faces({"C-RS1": Pose2D(3.0, 2.25, 0.0)}) == []


def test_a_face_towards_a_wall_is_out_of_reach() -> None:
    # Z4's centre at yaw 90: the input's robot would stand 0.03 m from the far wall
    assert unreachable_faces({"C-DS": Pose2D(1.0, 5.25, math.pi / 2)}) == ["C-DS input"]
    # the same machine turned along the wall: both robots stand beside it
    assert unreachable_faces({"C-DS": Pose2D(1.0, 5.25, 0.0)}) == []


def test_a_face_walled_in_by_two_machines_is_out_of_reach() -> None:
    """A machine in front of the face, another closing the way past it along the wall."""
    bs = Pose2D(5.0, 0.9, math.pi / 2)  # output face down, towards the insertion area
    assert unreachable_faces({"C-BS": bs}) == []
    blocker = Pose2D(5.0, 2.4, math.pi / 2)  # 1.5 m above: 0.8 m between the footprints
    assert unreachable_faces({"C-BS": bs, "M-RS2": blocker}) == []
    # a third one beside the input's robot closes the last way in: field edge, two machines
    walled = {"C-BS": bs, "M-RS2": blocker, "C-RS1": Pose2D(3.9, 1.65, 0.0)}
    assert "C-BS input" in unreachable_faces(walled)


def test_the_room_to_the_edges_is_the_robots_planner_s() -> None:
    near = Pose2D(3.0, 2.25, 0.0)
    y = 6.0 - EDGE_ROOM - 0.725  # the input's robot just keeps its room to the far wall
    assert unreachable_faces({"C-CS1": Pose2D(3.0, y - 0.03, math.pi / 2)}) == []
    assert unreachable_faces({"C-CS1": Pose2D(3.0, y + 0.06, math.pi / 2)}) == ["C-CS1 input"]
    assert unreachable_faces({"C-CS1": near}) == []


def test_every_drawn_field_leaves_every_face_reachable() -> None:
    for seed in range(60):
        rng = random.Random(seed)
        zones = place_machines(rng)
        assert unreachable_faces(machine_poses(zones, draw_yaws(rng, zones))) == [], seed


def test_start_spots_walled_in_by_machines_are_named() -> None:
    """Two machines across the mouth of the cyan insertion area: its robots cannot get out."""
    mouth = {"C-BS": Pose2D(4.0, 0.45, math.pi / 2), "C-RS1": Pose2D(5.4, 0.45, math.pi / 2)}
    # seen from the first cyan start spot, shut in with the other two: everything outside
    assert unreachable_faces(mouth) == [
        "M-START1", "M-START2", "M-START3", "C-BS input", "C-RS1 input"
    ]  # fmt: skip
