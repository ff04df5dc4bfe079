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
    """Detects tags for several robots at once (one vectorised pass per sensor firing)."""

    def __init__(self, config: TagSensorConfig) -> None:
        self._cfg = config

    def detect(
        self,
        robots: list[tuple[Pose2D, np.random.Generator, int]],
        table: TagTable,
        caster: RayCaster,
        circles: Circles,
    ) -> list[tuple[TagDetection, ...]]:
        """Per robot (true pose, its noise generator, its circle index): what it detects."""
        cfg = self._cfg
        n_tags = table.ids.shape[0]
        if n_tags == 0 or not robots:
            return [() for _ in robots]
        px = np.array([p.x for p, _, _ in robots])
        py = np.array([p.y for p, _, _ in robots])
        yaw = np.array([p.yaw for p, _, _ in robots])
        cx = px + cfg.mount_x * np.cos(yaw)
        cy = py + cfg.mount_x * np.sin(yaw)
        dx = table.xy[None, :, 0] - cx[:, None]
        dy = table.xy[None, :, 1] - cy[:, None]
        dist = np.hypot(dx, dy)
        two_pi = 2 * math.pi
        bearing = (np.arctan2(dy, dx) - yaw[:, None] + math.pi) % two_pi - math.pi
        # Angle between the tag's normal and the direction from the tag to the camera.
        view = np.abs((np.arctan2(-dy, -dx) - table.yaw[None, :] + math.pi) % two_pi - math.pi)
        cand = (
            (dist <= cfg.max_range)
            & (dist > 0.05)
            & (np.abs(bearing) <= cfg.hfov / 2)
            & (view <= cfg.max_view_angle)
        )
        ri, ti = np.nonzero(cand)
        if ri.shape[0]:
            own = np.array([c for _, _, c in robots], dtype=np.int64)
            origins = np.stack([cx[ri], cy[ri]], axis=1)
            blocked = caster.blocked(
                origins, table.xy[ti], circles, own[ri], skip_owner=table.owner[ti]
            )
            ri, ti = ri[~blocked], ti[~blocked]
        out: list[tuple[TagDetection, ...]] = []
        for k, (pose, rng, _) in enumerate(robots):
            sel = ti[ri == k]
            if sel.shape[0] == 0:
                out.append(())
                continue
            d = dist[k, sel]
            v = view[k, sel]
            gain = 1.0 + cfg.angle_noise_gain * (v / (math.pi / 2)) ** 2
            sig_xy = (cfg.sigma_xy_base + cfg.sigma_xy_per_metre * d) * gain
            sig_yaw = (cfg.sigma_yaw_base + cfg.sigma_yaw_per_metre * d) * gain
            n = rng.normal(0.0, 1.0, (sel.shape[0], 3))
            # Depth along the view ray is the least certain direction of a monocular estimate.
            ux, uy = dx[k, sel] / d, dy[k, sel] / d
            ex = (2.0 * n[:, 0] * ux - n[:, 1] * uy) * sig_xy
            ey = (2.0 * n[:, 0] * uy + n[:, 1] * ux) * sig_xy
            gx = table.xy[sel, 0] + ex - pose.x
            gy = table.xy[sel, 1] + ey - pose.y
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            lx = (c * gx + s * gy).tolist()
            ly = (-s * gx + c * gy).tolist()
            lyaw = (table.yaw[sel] - pose.yaw + n[:, 2] * sig_yaw).tolist()
            ids = table.ids[sel].tolist()
            out.append(
                tuple(
                    TagDetection(t, x, y, wrap_angle(a), cfg.height)
                    for t, x, y, a in zip(ids, lx, ly, lyaw, strict=True)
                )
            )
        return out
