"""The headless top-down picture."""

from __future__ import annotations

import cv2
import numpy as np

from field_model import Pose2D, Team
from physics_sim import Lamp, LampState
from physics_sim.render import Canvas, render_top_down, top_down_png
from tests.physics_sim.sim_harness import make_world


def test_picture_shows_machines_lamps_and_robots() -> None:
    world = make_world()
    world.set_lamps("C-BS", {Lamp.RED: LampState.ON})
    world.add_robot(Team.MAGENTA, 2, pose=Pose2D(-2.0, 3.0, 0.0))
    world.step()
    snap = world.snapshot()
    png = top_down_png(snap, scale=40.0, lidar=world.config.lidar)
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    canvas = Canvas(snap.hall.hall_bounds, 40.0)
    assert img.shape == (canvas.height, canvas.width, 3)
    plain = render_top_down(snap, scale=40.0)
    # A magenta robot at (-2, 3); a cyan machine body at the C-RS1 centre.
    u, v = canvas.px(-2.0 - 0.1, 3.0 - 0.12)
    assert tuple(int(c) for c in plain[v, u]) == (160, 0, 200)
    m = world.machines["C-RS1"].pose
    u, v = canvas.px(m.x - 0.1, m.y - 0.25)
    assert tuple(int(c) for c in plain[v, u]) == (200, 180, 0)
    # The lidar rays change the picture.
    assert not np.array_equal(img, plain)
