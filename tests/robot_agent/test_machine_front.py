"""Machine front detection (Algorithm 1) on synthetic scans and on the simulator's lidar."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from field_model import MACHINE_WIDTH, Pose2D, Team
from robot_agent.skills.machine_front import (
    EdgeNotVisible,
    MachineDetectionError,
    NoMachineFound,
    NotAMachine,
    detect_machine_front,
)
from robot_agent.skills.scan import LaserScan
from tests.support.synthetic_scans import in_robot_frame, machine_segments, scan_at

MACHINE = Pose2D(1.0, 3.75, 0.0)  # input face at x = 1.175, facing +x
FACE_X = 1.175


def test_a_square_view_gives_edges_centre_width_and_orientation() -> None:
    robot = Pose2D(FACE_X + 0.6, 3.75, math.pi)
    front = detect_machine_front(scan_at(robot, machine_segments(MACHINE)))
    assert front.distance == pytest.approx(0.6, abs=1e-6)
    assert front.center == pytest.approx((0.6, 0.0), abs=2e-3)
    assert front.heading_error == pytest.approx(0.0, abs=1e-6)
    assert abs(front.normal_yaw) == pytest.approx(math.pi, abs=1e-6)  # towards the robot
    assert front.width == pytest.approx(MACHINE_WIDTH, abs=0.015)
    # Left is the robot's left: the machine's -y end when the robot faces the input face.
    assert front.left[1] > 0 > front.right[1]
    assert front.left == pytest.approx(in_robot_frame(robot, FACE_X, 3.75 - 0.35), abs=0.01)


@pytest.mark.parametrize(("dy", "yaw_off"), [(0.1, 0.2), (-0.15, -0.3), (0.05, 0.35)])
def test_an_oblique_view_stops_at_the_corner_to_the_side_face(dy: float, yaw_off: float) -> None:
    robot = Pose2D(FACE_X + 0.55, 3.75 + dy, math.pi + yaw_off)
    front = detect_machine_front(scan_at(robot, machine_segments(MACHINE)))
    assert front.distance == pytest.approx(0.55, abs=2e-3)
    assert front.heading_error == pytest.approx(-yaw_off, abs=2e-3)
    assert front.center == pytest.approx(in_robot_frame(robot, FACE_X, 3.75), abs=0.01)
    assert front.width == pytest.approx(MACHINE_WIDTH, abs=0.02)


def test_noise_of_one_centimetre_keeps_the_measurement_usable() -> None:
    rng = np.random.default_rng(3)
    errors = []
    for seed in range(40):
        dy, yaw_off, d = rng.uniform(-0.15, 0.15), rng.uniform(-0.3, 0.3), rng.uniform(0.4, 0.9)
        robot = Pose2D(FACE_X + d, 3.75 + dy, math.pi + yaw_off)
        front = detect_machine_front(
            scan_at(robot, machine_segments(MACHINE), noise=0.01, seed=seed)
        )
        cx, cy = in_robot_frame(robot, FACE_X, 3.75)
        errors.append((front.distance - d, front.heading_error + yaw_off, front.center[1] - cy))
        assert front.center[0] == pytest.approx(cx, abs=0.03)
    e = np.abs(np.array(errors))
    assert e[:, 0].max() < 0.005
    assert e[:, 1].max() < math.radians(1.5)
    assert e[:, 2].max() < 0.03


def test_nothing_in_front_and_no_tag_and_an_edge_out_of_view() -> None:
    far = Pose2D(FACE_X + 2.0, 3.75, math.pi)
    with pytest.raises(NoMachineFound):
        detect_machine_front(scan_at(far, machine_segments(MACHINE)))
    near = Pose2D(FACE_X + 0.6, 3.75, math.pi)
    with pytest.raises(NotAMachine):
        detect_machine_front(scan_at(near, machine_segments(MACHINE)), tag_visible=False)
    # A wall that continues the face: the run ends only where the grazing beams spread apart,
    # so the "face" comes out far wider than a machine (MachineAlignment refuses such a face).
    wall = [((FACE_X, 3.75 - 0.35), (FACE_X, 30.0))]
    front = detect_machine_front(scan_at(near, machine_segments(MACHINE) + wall, range_max=30.0))
    assert front.width > 1.5


def test_a_partial_scan_with_the_face_cut_off_raises() -> None:
    full = scan_at(Pose2D(FACE_X + 0.3, 3.75, math.pi), machine_segments(MACHINE))
    # Only the 41 beams from -20 to +20 degrees: the face runs out of the scan on both sides.
    cut = LaserScan(
        full.ranges[160:201].copy(), full.angle_min + 160 * full.increment, full.increment
    )
    with pytest.raises(EdgeNotVisible):
        detect_machine_front(cut)


def test_the_simulator_s_lidar_gives_the_same_face() -> None:
    from physics_sim import SimConfig, World
    from physics_sim.frames import SensorFrame

    world = World(SimConfig())
    world.place_machine("C-RS1", MACHINE)
    robot = Pose2D(FACE_X + 0.5, 3.8, math.pi - 0.1)
    world.add_robot(Team.CYAN, 1, pose=robot)
    lid = world.config.lidar
    ranges = None
    for _ in range(10):
        world.step()
        for out in world.drain_outputs():
            if isinstance(out, SensorFrame) and out.ranges is not None:
                ranges = out.ranges
    assert ranges is not None
    scan = LaserScan.from_bytes(
        ranges.astype("<f4").tobytes(),
        lid.angle_min,
        lid.angle_increment,
        lid.range_min,
        lid.range_max,
    )
    front = detect_machine_front(scan)
    assert front.distance == pytest.approx(0.5, abs=0.005)
    assert front.heading_error == pytest.approx(0.1, abs=math.radians(1.5))
    assert front.width == pytest.approx(MACHINE_WIDTH, abs=0.04)


@settings(max_examples=300, deadline=None)
@given(
    ranges=st.lists(
        st.one_of(
            st.floats(0.0, 6.0),
            st.just(math.inf),
            st.just(math.nan),
            st.floats(allow_nan=True, allow_infinity=True),
        ),
        min_size=3,
        max_size=400,
    ),
    bearing=st.floats(-math.pi, math.pi),
    full=st.booleans(),
)
def test_any_scan_gives_a_front_or_a_detection_error(
    ranges: list[float], bearing: float, full: bool
) -> None:
    n = len(ranges)
    increment = 2 * math.pi / n if full else math.radians(1.0)
    scan = LaserScan(np.array(ranges, dtype=np.float64), -increment * (n // 2), increment)
    try:
        front = detect_machine_front(scan, bearing=bearing)
    except MachineDetectionError:
        return
    assert math.isfinite(front.distance) and math.isfinite(front.normal_yaw)
    assert front.points >= 5 and front.width >= 0.0
