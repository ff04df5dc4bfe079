"""Camera images of every lamp pattern, blinking, occlusion and exposure variation."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from field_model import Pose2D, Team
from physics_sim import CameraShot, Lamp, LampState, SimConfig, World
from physics_sim.camera import CameraRenderer, MachineView, RobotView
from physics_sim.config import CameraConfig
from physics_sim.frames import CameraFrame
from physics_sim.geometry import (
    LAMP_HEIGHT,
    TOWER_BASE,
    TOWER_DEPTH,
    TOWER_LATERAL,
    TOWER_RADIUS,
    tower_position,
)
from physics_sim.link import camera_image_message

MACHINE = Pose2D(0.0, 0.0, 0.0)
# In front of the output face at a safe distance, looking at the machine.
ROBOT = Pose2D(-0.175 - 0.8, 0.15, 0.0)
# The seven exploration codes of rules-2016.md 4.1, plus all off.
CODES = {
    "G": {Lamp.GREEN},
    "Y": {Lamp.YELLOW},
    "GY": {Lamp.GREEN, Lamp.YELLOW},
    "R": {Lamp.RED},
    "RG": {Lamp.RED, Lamp.GREEN},
    "RY": {Lamp.RED, Lamp.YELLOW},
    "RYG": {Lamp.RED, Lamp.YELLOW, Lamp.GREEN},
    "off": set(),
}


def _renderer(seed: int = 0) -> CameraRenderer:
    return CameraRenderer(CameraConfig(enabled=True), np.random.default_rng(seed))


def _pattern(lit: set[Lamp], state: LampState = LampState.ON) -> dict[Lamp, LampState]:
    return {lamp: (state if lamp in lit else LampState.OFF) for lamp in Lamp}


# The signal tower of the machine frame (physics_sim/geometry.py): lamps stacked green (bottom),
# yellow, red (top), each LAMP_HEIGHT tall above TOWER_BASE, at (TOWER_DEPTH, TOWER_LATERAL) in
# the machine's frame. The test projects them itself; it does not ask the renderer where they are.
LAMP_LEVEL = {Lamp.GREEN: 0, Lamp.YELLOW: 1, Lamp.RED: 2}


def lamp_pixel(cfg: CameraConfig, robot: Pose2D, machine: Pose2D, lamp: Lamp) -> tuple[float, ...]:
    """(u, v, depth) of a lamp's centre for the documented pinhole camera: ``mount_x`` ahead of
    the robot centre, ``mount_height`` above the floor, pitched up by ``pitch``, ``hfov`` wide,
    u to the right and v down from the image centre."""
    c, s = math.cos(machine.yaw), math.sin(machine.yaw)
    lx = machine.x + c * TOWER_DEPTH - s * TOWER_LATERAL
    ly = machine.y + s * TOWER_DEPTH + c * TOWER_LATERAL
    lz = TOWER_BASE + (LAMP_LEVEL[lamp] + 0.5) * LAMP_HEIGHT
    cx = robot.x + cfg.mount_x * math.cos(robot.yaw)
    cy = robot.y + cfg.mount_x * math.sin(robot.yaw)
    ahead = (lx - cx) * math.cos(robot.yaw) + (ly - cy) * math.sin(robot.yaw)
    left = -(lx - cx) * math.sin(robot.yaw) + (ly - cy) * math.cos(robot.yaw)
    above = lz - cfg.mount_height
    depth = ahead * math.cos(cfg.pitch) + above * math.sin(cfg.pitch)
    up = above * math.cos(cfg.pitch) - ahead * math.sin(cfg.pitch)
    f = cfg.width / 2 / math.tan(cfg.hfov / 2)
    return cfg.width / 2 - f * left / depth, cfg.height / 2 - f * up / depth, depth


def _lit_lamps(img: np.ndarray, r: CameraRenderer, robot: Pose2D = ROBOT) -> set[Lamp]:
    return _lit_lamps_at(img, r, robot, MACHINE)


def _lit_lamps_at(img: np.ndarray, r: CameraRenderer, robot: Pose2D, machine: Pose2D) -> set[Lamp]:
    """A crude classifier: a lamp is lit when enough pixels of its box are bright in its hue."""
    found = set()
    b, g, red = (img[:, :, i].astype(int) for i in range(3))
    f = r.cfg.width / 2 / math.tan(r.cfg.hfov / 2)
    for lamp in Lamp:
        u, v, depth = lamp_pixel(r.cfg, robot, machine, lamp)
        half_w = max(1, int(f * TOWER_RADIUS / depth * 0.9))
        half_h = max(1, int(f * LAMP_HEIGHT / depth * 0.25))
        ys = slice(int(v) - half_h, int(v) + half_h + 1)
        xs = slice(int(u) - half_w, int(u) + half_w + 1)
        bb, gg, rr = b[ys, xs], g[ys, xs], red[ys, xs]
        if lamp is Lamp.RED:
            match = (rr > 150) & (rr > gg + 60) & (rr > bb + 60)
        elif lamp is Lamp.YELLOW:
            match = (rr > 150) & (gg > 150) & (bb < np.minimum(rr, gg) - 60)
        else:
            match = (gg > 150) & (gg > rr + 50) & (gg > bb + 50)
        if int(match.sum()) >= 3:
            found.add(lamp)
    return found


def test_lamps_appear_where_the_documented_camera_puts_them() -> None:
    # Red on top, green at the bottom, all in the picture, for the test's own projection.
    cfg = CameraConfig(enabled=True)
    pixels = {lamp: lamp_pixel(cfg, ROBOT, MACHINE, lamp) for lamp in Lamp}
    assert pixels[Lamp.RED][1] < pixels[Lamp.YELLOW][1] < pixels[Lamp.GREEN][1]
    assert all(0 <= u < cfg.width and 0 <= v < cfg.height for u, v, _ in pixels.values())
    # A single lit lamp is found at its own place and nowhere else.
    r = _renderer()
    for lamp in Lamp:
        img = r.render(
            ROBOT, [MachineView(MACHINE, _pattern({lamp}), Team.CYAN)], [], 1.0, 0.0, 2.0
        )
        assert _lit_lamps(img, r) == {lamp}


@pytest.mark.parametrize("code", sorted(CODES))
def test_each_lamp_pattern_is_visible(code: str) -> None:
    r = _renderer()
    lit = CODES[code]
    img = r.render(ROBOT, [MachineView(MACHINE, _pattern(lit), Team.CYAN)], [], 1.0, 0.0, 2.0)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert _lit_lamps(img, r) == lit


def test_blinking_lamps_alternate_at_two_hertz() -> None:
    r = _renderer()
    m = MachineView(MACHINE, _pattern({Lamp.GREEN}, LampState.BLINK), Team.CYAN)
    on = r.render(ROBOT, [m], [], 0.10, 0.0, 2.0)
    off = r.render(ROBOT, [m], [], 0.35, 0.0, 2.0)
    again = r.render(ROBOT, [m], [], 0.60, 0.0, 2.0)
    assert _lit_lamps(on, r) == {Lamp.GREEN}
    assert _lit_lamps(off, r) == set()
    assert _lit_lamps(again, r) == {Lamp.GREEN}


def test_a_robot_in_between_occludes_the_tower() -> None:
    r = _renderer()
    m = MachineView(MACHINE, _pattern({Lamp.RED, Lamp.YELLOW, Lamp.GREEN}), Team.CYAN)
    tx, ty = tower_position(MACHINE)
    cam_x = ROBOT.x + r.cfg.mount_x
    blocker = RobotView(cam_x + 0.45 * (tx - cam_x), ROBOT.y + 0.45 * (ty - ROBOT.y), 0.23, 1.6)
    clear = r.render(ROBOT, [m], [], 1.0, 0.0, 2.0)
    hidden = r.render(ROBOT, [m], [blocker], 1.0, 0.0, 2.0)
    assert _lit_lamps(clear, r) == {Lamp.RED, Lamp.YELLOW, Lamp.GREEN}
    assert _lit_lamps(hidden, r) == set()


def test_a_robot_behind_the_machine_does_not_occlude() -> None:
    r = _renderer()
    m = MachineView(MACHINE, _pattern({Lamp.RED}), Team.CYAN)
    behind = RobotView(1.2, 0.25, 0.23, 1.6)
    img = r.render(ROBOT, [m], [behind], 1.0, 0.0, 2.0)
    assert _lit_lamps(img, r) == {Lamp.RED}


def test_exposure_and_noise_vary_but_the_pattern_stays() -> None:
    m = MachineView(MACHINE, _pattern({Lamp.RED, Lamp.GREEN}), Team.CYAN)
    images = []
    for seed in range(4):
        r = _renderer(seed)
        img = r.render(ROBOT, [m], [], 1.0, 0.0, 2.0)
        assert _lit_lamps(img, r) == {Lamp.RED, Lamp.GREEN}
        images.append(img.astype(int))
    means = [float(i.mean()) for i in images]
    assert max(means) - min(means) > 1.0  # the brightness differs between cameras/frames
    # Same seed, same scene: the same image (determinism).
    a = _renderer(9).render(ROBOT, [m], [], 1.0, 0.0, 2.0)
    b = _renderer(9).render(ROBOT, [m], [], 1.0, 0.0, 2.0)
    assert np.array_equal(a, b)


def test_turning_blurs_the_image() -> None:
    m = MachineView(MACHINE, _pattern({Lamp.RED}), Team.CYAN)
    cfg = CameraConfig(enabled=True, noise_sigma=0.0)  # noise would dominate the edge measure
    still = CameraRenderer(cfg, np.random.default_rng(1)).render(ROBOT, [m], [], 1.0, 0.0, 2.0)
    turning = CameraRenderer(cfg, np.random.default_rng(1)).render(ROBOT, [m], [], 1.0, 2.0, 2.0)
    sharpness = [float(cv2.Laplacian(i, cv2.CV_64F).var()) for i in (still, turning)]
    assert sharpness[1] < 0.7 * sharpness[0]


def test_world_camera_request_gives_an_encoded_image() -> None:
    world = World(SimConfig())
    world.place_machine("C-BS", MACHINE)
    world.set_lamps("C-BS", _pattern({Lamp.YELLOW}))
    rid = world.add_robot(Team.CYAN, 1, pose=ROBOT)
    world.apply(rid, CameraShot(5))
    world.step()
    (frame,) = [o for o in world.drain_outputs() if isinstance(o, CameraFrame)]
    assert frame.request_seq == 5
    msg = camera_image_message(frame)
    decoded = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
    assert decoded.shape == (msg.height, msg.width, 3)
    r = world._slots[rid].camera.renderer()
    assert _lit_lamps(decoded, r) == {Lamp.YELLOW}
    assert math.isclose(msg.sim_time.nsec / 1e9 + msg.sim_time.sec, world.time)


@pytest.mark.parametrize("machine_yaw", [0.0, math.pi / 4, 2.5])
@pytest.mark.parametrize("side", [0.0, math.pi])
def test_patterns_from_both_sides_and_several_distances(machine_yaw: float, side: float) -> None:
    machine = Pose2D(1.0, 2.0, machine_yaw)
    face = machine_yaw + side
    seed = 0
    for dist, lateral in ((0.45, 0.0), (0.8, -0.2), (1.5, 0.25)):
        x = machine.x + (0.175 + dist) * math.cos(face) - lateral * math.sin(face)
        y = machine.y + (0.175 + dist) * math.sin(face) + lateral * math.cos(face)
        robot = Pose2D(x + 0.18 * math.cos(face), y + 0.18 * math.sin(face), face + math.pi)
        for lit in CODES.values():
            seed += 1
            r = _renderer(seed)
            view = MachineView(machine, _pattern(lit), Team.MAGENTA)
            img = r.render(robot, [view], [], 1.0, 0.0, 2.0)
            assert _lit_lamps_at(img, r, robot, machine) == lit
