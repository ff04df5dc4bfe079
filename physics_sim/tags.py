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
from physics_sim.lidar import Circles, RayCaster
from physics_sim.machines import Tag


class TagTable:
    """All tags of the placed machines as arrays (rebuilt when machines move)."""

    def __init__(self, tags: list[Tag], owner_index: list[int]) -> None:
        self.ids = np.array([t.tag_id for t in tags], dtype=np.int64)
        self.xy = np.array([(t.pose.x, t.pose.y) for t in tags], dtype=np.float64).reshape(-1, 2)
        self.yaw = np.array([t.pose.yaw for t in tags], dtype=np.float64)
        self.owner = np.array(owner_index, dtype=np.int64)
        self.x = self.xy[:, 0].copy()
        self.y = self.xy[:, 1].copy()
        self.normal_x = np.cos(self.yaw)
        self.normal_y = np.sin(self.yaw)


class TagSensor:
    """Detects tags for several robots at once (one vectorised pass per sensor firing)."""

    def __init__(self, config: TagSensorConfig) -> None:
        self._cfg = config
        self._cos_half_fov = math.cos(min(config.hfov / 2, math.pi))
        self._cos_max_view = math.cos(min(config.max_view_angle, math.pi))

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
        pose = np.array([(p.x, p.y, p.yaw) for p, _, _ in robots], dtype=np.float64)
        px, py, yaw = pose[:, 0], pose[:, 1], pose[:, 2]
        c, s = np.cos(yaw), np.sin(yaw)
        cx = px + cfg.mount_x * c
        cy = py + cfg.mount_x * s
        dx = table.x - cx[:, None]
        dy = table.y - cy[:, None]
        dist = np.hypot(dx, dy)
        # Cosines instead of angles: the bearing from the optical axis, and the angle between
        # the tag's normal and the direction from the tag to the camera, times the distance.
        ahead = c[:, None] * dx + s[:, None] * dy
        facing = -(dx * table.normal_x + dy * table.normal_y)
        cand = (
            (dist <= cfg.max_range)
            & (dist > 0.05)
            & (ahead >= self._cos_half_fov * dist)
            & (facing >= self._cos_max_view * dist)
        )
        ri, ti = np.nonzero(cand)
        if ri.shape[0]:
            own = np.array([k for _, _, k in robots], dtype=np.int64)
            origins = np.stack([cx[ri], cy[ri]], axis=1)
            blocked = caster.blocked(
                origins, table.xy[ti], circles, own[ri], skip_owner=table.owner[ti]
            )
            keep = ~blocked
            ri, ti = ri[keep], ti[keep]
        if ri.shape[0] == 0:
            return [() for _ in robots]
        counts = np.bincount(ri, minlength=len(robots)).tolist()
        # Each robot's noise from its own generator, in robot order (np.nonzero is row-major).
        n = np.concatenate(
            [
                rng.normal(0.0, 1.0, (k, 3))
                for (_, rng, _), k in zip(robots, counts, strict=True)
                if k
            ]
        )
        d = dist[ri, ti]
        v = np.arccos(np.clip(facing[ri, ti] / d, -1.0, 1.0))
        gain = 1.0 + cfg.angle_noise_gain * (v / (math.pi / 2)) ** 2
        sig_xy = (cfg.sigma_xy_base + cfg.sigma_xy_per_metre * d) * gain
        sig_yaw = (cfg.sigma_yaw_base + cfg.sigma_yaw_per_metre * d) * gain
        # Depth along the view ray is the least certain direction of a monocular estimate.
        ux, uy = dx[ri, ti] / d, dy[ri, ti] / d
        ex = (2.0 * n[:, 0] * ux - n[:, 1] * uy) * sig_xy
        ey = (2.0 * n[:, 0] * uy + n[:, 1] * ux) * sig_xy
        gx = table.x[ti] + ex - px[ri]
        gy = table.y[ti] + ey - py[ri]
        cr, sr = c[ri], s[ri]
        lx = (cr * gx + sr * gy).tolist()
        ly = (-sr * gx + cr * gy).tolist()
        lyaw = table.yaw[ti] - yaw[ri] + n[:, 2] * sig_yaw
        lyaw = ((lyaw + math.pi) % (2 * math.pi) - math.pi).tolist()
        ids = table.ids[ti].tolist()
        height = cfg.height
        found = [
            TagDetection(t, x, y, a, height) for t, x, y, a in zip(ids, lx, ly, lyaw, strict=True)
        ]
        out: list[tuple[TagDetection, ...]] = []
        at = 0
        for k in counts:
            out.append(tuple(found[at : at + k]))
            at += k
        return out
