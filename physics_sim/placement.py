"""Machine placement files: metric poses for a referee box that sends zones only.

JSON: ``{"C-BS": {"x": 5.0, "y": 0.75, "yaw_deg": 90}, ...}`` (yaw in degrees, the simulator's
machine-frame convention of :mod:`physics_sim.geometry`: yaw is the input face's normal).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from field_model import MACHINE_NAMES, Pose2D


class PlacementError(ValueError):
    """A placement file names an unknown machine or lacks a coordinate."""


def parse_placement(data: object) -> dict[str, Pose2D]:
    if not isinstance(data, dict):
        raise PlacementError("a placement is an object of machine name -> pose")
    poses: dict[str, Pose2D] = {}
    for name, pose in data.items():
        if name not in MACHINE_NAMES:
            raise PlacementError(f"unknown machine {name!r}")
        try:
            x, y = float(pose["x"]), float(pose["y"])
            yaw = math.radians(float(pose.get("yaw_deg", 0.0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise PlacementError(f"{name}: needs numbers x, y and optionally yaw_deg") from exc
        poses[name] = Pose2D(x, y, yaw)
    return poses


def load_placement(path: str | Path) -> dict[str, Pose2D]:
    """Read a placement file (see the module docstring)."""
    return parse_placement(json.loads(Path(path).read_text()))
