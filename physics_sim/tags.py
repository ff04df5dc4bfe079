"""The marker (ALVAR tag) sensor: ids and relative poses of visible tags, with noise.

Visible means: within range and the camera's horizontal field of view, facing the camera
closer than ``max_view_angle``, and a clear line of sight (walls, other machines and robots
block; the tag's own machine does not). Noise grows with distance and viewing angle, as the
thesis reports for tags seen by a 2-D camera (section 5.7).
"""

from __future__ import annotations

import math

import numpy as np

from field_model import Pose2D
from physics_sim.config import TagSensorConfig
from physics_sim.frames import TagDetection
from physics_sim.geometry import wrap_angle
from physics_sim.lidar import Circles, RayCaster
from physics_sim.machines import Tag


class TagTable:
    """All tags of the placed machines as arrays (rebuilt when machines move)."""

    def __init__(self, tags: list[Tag], owner_index: list[int]) -> None:
        self.ids = np.array([t.tag_id for t in tags], dtype=np.int64)
        self.xy = np.array([(t.pose.x, t.pose.y) for t in tags], dtype=np.float64).reshape(-1, 2)
        self.yaw = np.array([t.pose.yaw for t in tags], dtype=np.float64)
        self.owner = np.array(owner_index, dtype=np.int64)


class TagSensor:
    def __init__(self, config: TagSensorConfig, rng: np.random.Generator) -> None:
        self._cfg = config
        self._rng = rng

    def detect(
        self,
        robot: Pose2D,
        table: TagTable,
        caster: RayCaster,
        circles: Circles,
        own_circle: int,
    ) -> tuple[TagDetection, ...]:
        cfg = self._cfg
        if table.ids.shape[0] == 0:
            return ()
        c, s = math.cos(robot.yaw), math.sin(robot.yaw)
        cam = (robot.x + cfg.mount_x * c, robot.y + cfg.mount_x * s)
        dx = table.xy[:, 0] - cam[0]
        dy = table.xy[:, 1] - cam[1]
        dist = np.hypot(dx, dy)
        bearing = (np.arctan2(dy, dx) - robot.yaw + math.pi) % (2 * math.pi) - math.pi
        # Angle between the tag's normal and the direction from the tag to the camera.
        view = np.abs((np.arctan2(-dy, -dx) - table.yaw + math.pi) % (2 * math.pi) - math.pi)
        cand = (
            (dist <= cfg.max_range)
            & (dist > 0.05)
            & (np.abs(bearing) <= cfg.hfov / 2)
            & (view <= cfg.max_view_angle)
        )
        idx = np.nonzero(cand)[0]
        if idx.shape[0] == 0:
            return ()
        blocked = caster.blocked(
            cam, table.xy[idx], circles, skip_circle=own_circle, skip_owner=table.owner[idx]
        )
        idx = idx[~blocked]
        if idx.shape[0] == 0:
            return ()
        d = dist[idx]
        gain = 1.0 + cfg.angle_noise_gain * (view[idx] / (math.pi / 2)) ** 2
        sig_xy = (cfg.sigma_xy_base + cfg.sigma_xy_per_metre * d) * gain
        sig_yaw = (cfg.sigma_yaw_base + cfg.sigma_yaw_per_metre * d) * gain
        n = self._rng.normal(0.0, 1.0, (idx.shape[0], 3))
        # Depth along the view ray is the least certain direction of a monocular estimate.
        ux, uy = dx[idx] / d, dy[idx] / d
        ex = (2.0 * n[:, 0] * ux - n[:, 1] * uy) * sig_xy
        ey = (2.0 * n[:, 0] * uy + n[:, 1] * ux) * sig_xy
        gx = table.xy[idx, 0] + ex - robot.x
        gy = table.xy[idx, 1] + ey - robot.y
        lx = c * gx + s * gy
        ly = -s * gx + c * gy
        lyaw = table.yaw[idx] - robot.yaw + n[:, 2] * sig_yaw
        out = [
            TagDetection(int(t), float(x), float(y), wrap_angle(float(a)), cfg.height)
            for t, x, y, a in zip(table.ids[idx], lx, ly, lyaw, strict=True)
        ]
        return tuple(out)

