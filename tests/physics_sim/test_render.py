"""The headless top-down picture.

Expected colours are stated as what a person sees (hue bands of colorsys), not read from the
renderer's palette: a palette mistake (a cyan robot drawn magenta, a red lamp drawn orange)
fails here.
"""

from __future__ import annotations

import colorsys
from collections import Counter

import cv2
import numpy as np

from field_model import Pose2D, Team
from physics_sim import Lamp, LampState
from physics_sim.geometry import tower_position
from physics_sim.render import Canvas, render_top_down, top_down_png
from tests.support.sim_harness import make_world

# Hue bands in degrees (colour names as a person would use them).
HUES = {
    "red": (345.0, 15.0),
    "yellow": (45.0, 65.0),
    "green": (100.0, 140.0),
    "cyan": (170.0, 200.0),
    "magenta": (285.0, 320.0),
}


def colour_name(bgr: tuple[int, ...]) -> str:
    """The colour of one BGR pixel: a hue band of HUES when saturated and bright, else grey."""
    b, g, r = (c / 255 for c in bgr)
    h, s, v = colorsys.rgb_to_hsv(r, g, b)
    if s < 0.5 or v < 0.4:
        return "grey"
    deg = h * 360
    for name, (lo, hi) in HUES.items():
        if (lo <= deg <= hi) if lo < hi else (deg >= lo or deg <= hi):
            return name
    return "other"


def colours_near(img: np.ndarray, canvas: Canvas, x: float, y: float, radius_m: float) -> set[str]:
    """Colours that cover at least 5 pixels (more than an anti-aliased edge) around a point."""
    u, v = canvas.px(x, y)
    r = max(1, round(radius_m * canvas.scale))
    patch = img[v - r : v + r + 1, u - r : u + r + 1].reshape(-1, 3)
    counts = Counter(colour_name(tuple(int(c) for c in px)) for px in patch)
    return {name for name, n in counts.items() if n >= 5}


def test_colour_names_of_plain_colours() -> None:
    # The test's own yardstick, on colours anyone would name the same way.
    assert colour_name((0, 0, 255)) == "red"
    assert colour_name((0, 255, 255)) == "yellow"
    assert colour_name((0, 255, 0)) == "green"
    assert colour_name((255, 255, 0)) == "cyan"
    assert colour_name((255, 0, 255)) == "magenta"
    assert colour_name((128, 128, 128)) == "grey"


def test_picture_shows_machines_lamps_and_robots() -> None:
    world = make_world()
    world.set_lamps("C-BS", {Lamp.RED: LampState.ON})
    world.set_lamps("M-BS", {Lamp.YELLOW: LampState.ON, Lamp.GREEN: LampState.ON})
    world.add_robot(Team.MAGENTA, 2, pose=Pose2D(-2.0, 3.0, 0.0))
    world.add_robot(Team.CYAN, 1, pose=Pose2D(2.0, 3.0, 0.0))
    world.step()
    snap = world.snapshot()
    png = top_down_png(snap, scale=40.0, lidar=world.config.lidar)
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    canvas = Canvas(snap.hall.hall_bounds, 40.0)
    assert img.shape == (canvas.height, canvas.width, 3)
    plain = render_top_down(snap, scale=40.0)
    # Robots in their team's colour (the number and heading line are drawn over the centre).
    u, v = canvas.px(-2.0 - 0.1, 3.0 - 0.12)
    assert colour_name(tuple(plain[v, u])) == "magenta"
    u, v = canvas.px(2.0 - 0.1, 3.0 - 0.12)
    assert colour_name(tuple(plain[v, u])) == "cyan"
    # Machine bodies in their team's colour.
    for name, colour in (("C-RS1", "cyan"), ("M-RS1", "magenta")):
        m = world.machines[name].pose
        u, v = canvas.px(m.x - 0.1, m.y - 0.25)
        assert colour_name(tuple(plain[v, u])) == colour, name
    # Lit lamps show their colour at the signal tower; unlit ones do not.
    lamp_colours = {"red", "yellow", "green"}
    c_bs = colours_near(plain, canvas, *tower_position(world.machines["C-BS"].pose), 0.2)
    m_bs = colours_near(plain, canvas, *tower_position(world.machines["M-BS"].pose), 0.2)
    assert c_bs & lamp_colours == {"red"}
    assert m_bs & lamp_colours == {"yellow", "green"}
    # The lidar rays change the picture.
    assert not np.array_equal(img, plain)
