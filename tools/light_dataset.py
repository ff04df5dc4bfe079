"""Labelled camera images of signal towers, rendered by the simulator's own camera.

Each sample is what a robot's front camera sends while it stands in front of a machine face
(input or output) to read its lights: ``physics_sim.camera.CameraRenderer`` with varied camera
settings (exposure spread, sensor noise, defocus, a per-camera tint and gain), robot pose
(distance to the face, lateral offset, heading error), turning rate (motion blur), JPEG quality
as streamed (or PNG), and sometimes a second machine farther away or another robot in view
that does not hide the tower. The label is the lit-lamp code of the front machine in that image
(a BLINK lamp is labelled by whether it was lit at the image's time) and the tower's box.

Only the training script, the benchmark and the tests use this module; the robot's runtime
code never imports the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace

import cv2
import numpy as np
import numpy.typing as npt

from field_model import Pose2D, Team
from physics_sim.camera import CameraRenderer, MachineView, RobotView, encode_image, lamp_lit
from physics_sim.config import CameraConfig
from physics_sim.geometry import LAMP_HEIGHT, MACHINE_DEPTH, TOWER_BASE, tower_position
from physics_sim.machines import Lamp as SimLamp
from physics_sim.machines import LampState as SimLampState
from robot_agent.vision.hog import BASE_SIZE, WINDOW_CELLS, Box

Image = npt.NDArray[np.uint8]
_BITS = {SimLamp.GREEN: 1, SimLamp.YELLOW: 2, SimLamp.RED: 4}
# The tower's lamp stack fills the middle 8 of the window's 12 cell rows.
_STACK_ROWS = 8


@dataclass(frozen=True, slots=True)
class Envelope:
    """The range of views a sample is drawn from (metres, radians)."""

    distance: tuple[float, float] = (0.5, 2.0)  # robot centre to the machine face
    lateral: tuple[float, float] = (-0.45, 0.45)  # along the face, from its centre
    heading_error: float = 0.3  # from facing the face centre
    omega: float = 0.8  # turning rate (motion blur)
    exposure_sigma: tuple[float, float] = (0.08, 0.3)
    noise_sigma: tuple[float, float] = (1.5, 9.0)
    blur_sigma: tuple[float, float] = (0.3, 1.0)
    jpeg_quality: tuple[int, int] = (55, 95)
    png_share: float = 0.2
    distractor_machine: float = 0.3  # chance of a second machine farther away
    distractor_robot: float = 0.3


@dataclass(frozen=True, slots=True)
class Sample:
    """One labelled image."""

    image: Image
    code: int  # lit lamps of the front machine: 4 red + 2 yellow + green
    box: Box  # the tower window of the front machine
    others: tuple[Box, ...]  # tower windows of other machines in view
    distance: float


def tower_box(renderer: CameraRenderer, robot: Pose2D, machine: Pose2D) -> Box | None:
    """The detector window of a machine's tower in the image, None if behind the camera."""
    tx, ty = tower_position(machine)
    u, _, d_mid = renderer.pixel(robot, tx, ty, TOWER_BASE + 1.5 * LAMP_HEIGHT)
    _, v_top, d_top = renderer.pixel(robot, tx, ty, TOWER_BASE + 3 * LAMP_HEIGHT)
    _, v_bot, d_bot = renderer.pixel(robot, tx, ty, TOWER_BASE)
    if min(d_mid, d_top, d_bot) <= 0.05:
        return None
    h = (v_bot - v_top) * WINDOW_CELLS[1] / _STACK_ROWS
    w = h * WINDOW_CELLS[0] / WINDOW_CELLS[1]
    return Box(u - w / 2, (v_top + v_bot) / 2 - h / 2, w, h)


def inside(box: Box, margin: float = 0.0) -> bool:
    """Whether a box lies within the image."""
    width, height = BASE_SIZE
    return (
        box.x >= -margin
        and box.y >= -margin
        and box.x + box.w <= width + margin
        and box.y + box.h <= height + margin
    )


def _lit_code(lamps: dict[SimLamp, SimLampState], time: float, blink_hz: float) -> int:
    return sum(bit for lamp, bit in _BITS.items() if lamp_lit(lamps[lamp], time, blink_hz))


def _lamps(code: int, blink: set[SimLamp]) -> dict[SimLamp, SimLampState]:
    out = {}
    for lamp, bit in _BITS.items():
        if lamp in blink:
            out[lamp] = SimLampState.BLINK
        else:
            out[lamp] = SimLampState.ON if code & bit else SimLampState.OFF
    return out


def _camera(rng: np.random.Generator, env: Envelope) -> CameraRenderer:
    cfg = replace(
        CameraConfig(enabled=True),
        exposure_sigma=float(rng.uniform(*env.exposure_sigma)),
        noise_sigma=float(rng.uniform(*env.noise_sigma)),
        blur_sigma=float(rng.uniform(*env.blur_sigma)),
    )
    return CameraRenderer(cfg, np.random.default_rng(int(rng.integers(2**32))))


def _front_view(rng: np.random.Generator, env: Envelope) -> tuple[Pose2D, Pose2D, float]:
    """A machine pose anywhere on the field and a robot in front of one of its faces."""
    machine = Pose2D(
        float(rng.uniform(-5.0, 5.0)), float(rng.uniform(1.0, 5.0)), float(rng.uniform(-3.14, 3.14))
    )
    face = machine.yaw + (0.0 if rng.random() < 0.5 else math.pi)
    d = float(rng.uniform(*env.distance))
    lat = float(rng.uniform(*env.lateral))
    c, s = math.cos(face), math.sin(face)
    fx, fy = machine.x + (MACHINE_DEPTH / 2) * c, machine.y + (MACHINE_DEPTH / 2) * s
    rx, ry = fx + d * c - lat * s, fy + d * s + lat * c
    yaw = math.atan2(fy - ry, fx - rx) + float(rng.uniform(-env.heading_error, env.heading_error))
    return machine, Pose2D(rx, ry, yaw), d


def _behind(rng: np.random.Generator, robot: Pose2D, machine: Pose2D) -> Pose2D:
    """A second machine 1.5 to 4 m beyond the first, roughly in the view direction."""
    bearing = math.atan2(machine.y - robot.y, machine.x - robot.x) + float(rng.uniform(-0.5, 0.5))
    dist = math.hypot(machine.x - robot.x, machine.y - robot.y) + float(rng.uniform(1.5, 4.0))
    return Pose2D(
        robot.x + dist * math.cos(bearing),
        robot.y + dist * math.sin(bearing),
        float(rng.uniform(-3.14, 3.14)),
    )


def _bystander(rng: np.random.Generator, robot: Pose2D, machine: Pose2D) -> RobotView:
    """Another robot in view that does not stand between the camera and the tower."""
    tx, ty = tower_position(machine)
    to_tower = math.atan2(ty - robot.y, tx - robot.x)
    side = 1.0 if rng.random() < 0.5 else -1.0
    bearing = to_tower + side * float(rng.uniform(0.35, 0.6))
    dist = float(rng.uniform(0.8, 3.0))
    return RobotView(
        robot.x + dist * math.cos(bearing), robot.y + dist * math.sin(bearing), 0.23, 0.95
    )


def render(
    rng: np.random.Generator,
    code: int,
    env: Envelope = Envelope(),
    blink: set[SimLamp] | None = None,
    blink_hz: float = 2.0,
    renderer: CameraRenderer | None = None,
) -> Sample:
    """One sample of a front machine showing ``code`` (lamps in ``blink`` blink instead)."""
    cam = renderer if renderer is not None else _camera(rng, env)
    lamps = _lamps(code, blink or set())
    while True:
        machine, robot, d = _front_view(rng, env)
        box = tower_box(cam, robot, machine)
        if box is not None and inside(box):
            break
    time = float(rng.uniform(0.0, 1000.0))
    machines = [MachineView(machine, lamps, Team.CYAN if rng.random() < 0.5 else Team.MAGENTA)]
    others: list[Box] = []
    if rng.random() < env.distractor_machine:
        far = _behind(rng, robot, machine)
        other = _lamps(int(rng.integers(0, 8)), set())
        machines.append(MachineView(far, other, Team.CYAN if rng.random() < 0.5 else Team.MAGENTA))
        far_box = tower_box(cam, robot, far)
        if far_box is not None:
            others.append(far_box)
    robots = [_bystander(rng, robot, machine)] if rng.random() < env.distractor_robot else []
    omega = float(rng.uniform(-env.omega, env.omega))
    img = cam.render(robot, machines, robots, time, omega, blink_hz)
    img = _transmit(rng, img, env)
    return Sample(img, _lit_code(lamps, time, blink_hz), box, tuple(others), d)


def _transmit(rng: np.random.Generator, img: Image, env: Envelope) -> Image:
    """The image as the robot decodes it from the link (JPEG at a random quality, or PNG)."""
    if rng.random() < env.png_share:
        return img
    data = encode_image(img, True, int(rng.integers(env.jpeg_quality[0], env.jpeg_quality[1] + 1)))
    out = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    return np.asarray(out, dtype=np.uint8)


def render_empty(rng: np.random.Generator, env: Envelope = Envelope()) -> Image:
    """An image with no tower in it: the hall, machines whose tower is out of view, robots."""
    cam = _camera(rng, env)
    while True:
        machine, robot, _ = _front_view(rng, env)
        box = tower_box(cam, robot, machine)
        if box is None or not inside(box, margin=box.w):
            break
        robot = Pose2D(robot.x, robot.y, robot.yaw + float(rng.uniform(0.9, 2.0)))
        box = tower_box(cam, robot, machine)
        if box is None or not inside(box, margin=box.w):
            break
    machines = [MachineView(machine, _lamps(int(rng.integers(0, 8)), set()), Team.CYAN)]
    robots = [
        RobotView(
            robot.x + float(rng.uniform(0.6, 2.5)) * math.cos(robot.yaw + a),
            robot.y + float(rng.uniform(0.6, 2.5)) * math.sin(robot.yaw + a),
            0.23,
            0.95,
        )
        for a in rng.uniform(-0.6, 0.6, int(rng.integers(0, 3))).tolist()
    ]
    img = cam.render(robot, machines, robots, 0.0, float(rng.uniform(-0.5, 0.5)), 2.0)
    return _transmit(rng, img, env)


def samples(
    seed: int, codes: tuple[int, ...], per_code: int, env: Envelope = Envelope()
) -> Iterator[Sample]:
    """``per_code`` samples of each code, reproducible from ``seed``; each camera serves a
    few images, as a robot's camera would."""
    rng = np.random.default_rng(seed)
    cam: CameraRenderer | None = None
    n = 0
    for _ in range(per_code):
        for code in codes:
            if n % 5 == 0:
                cam = _camera(rng, env)
            n += 1
            yield render(rng, code, env, renderer=cam)


def sequence(
    rng: np.random.Generator,
    lamps: dict[SimLamp, SimLampState],
    times: list[float],
    env: Envelope = Envelope(),
    blink_hz: float = 2.0,
) -> list[Sample]:
    """Images of one still robot's camera at ``times`` of a machine showing ``lamps`` (BLINK
    allowed), each labelled with the lamps lit at its time."""
    cam = _camera(rng, env)
    while True:
        machine, robot, d = _front_view(rng, env)
        box = tower_box(cam, robot, machine)
        if box is not None and inside(box):
            break
    view = MachineView(machine, dict(lamps), Team.CYAN)
    out = []
    for t in times:
        img = _transmit(rng, cam.render(robot, [view], [], t, 0.0, blink_hz), env)
        out.append(Sample(img, _lit_code(lamps, t, blink_hz), box, (), d))
    return out
