"""A headless top-down picture of the world (PNG): field, zones, walls, machines with their lamp
colours, workpieces, robots and optionally their last lidar scans. For tests and for people
debugging a match.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import numpy.typing as npt

from field_model import ZONES, Team, insertion_area, zone_bounds
from physics_sim.camera import lamp_lit
from physics_sim.config import LidarConfig
from physics_sim.geometry import StationPoint, machine_corners, point_world, tower_position
from physics_sim.machines import Lamp, LampState
from physics_sim.workpieces import BaseColor, Workpiece
from physics_sim.world import WorldSnapshot

_TEAM_BGR = {Team.CYAN: (200, 180, 0), Team.MAGENTA: (160, 0, 200)}
_LAMP_BGR = {Lamp.RED: (40, 40, 255), Lamp.YELLOW: (0, 220, 255), Lamp.GREEN: (40, 220, 40)}
_BASE_BGR = {
    BaseColor.RED: (30, 30, 220),
    BaseColor.BLACK: (20, 20, 20),
    BaseColor.SILVER: (200, 200, 200),
    BaseColor.CLEAR: (235, 235, 215),
}


class Canvas:
    """Field-to-pixel transform: ``scale`` pixels per metre, y up in the field."""

    def __init__(self, bounds: tuple[float, float, float, float], scale: float) -> None:
        self.x0, self.x1, self.y0, self.y1 = bounds
        self.scale = scale
        self.width = math.ceil((self.x1 - self.x0) * scale)
        self.height = math.ceil((self.y1 - self.y0) * scale)

    def px(self, x: float, y: float) -> tuple[int, int]:
        return (
            round((x - self.x0) * self.scale),
            round((self.y1 - y) * self.scale),
        )

    def poly(self, pts: list[tuple[float, float]]) -> npt.NDArray[np.int32]:
        return np.array([self.px(x, y) for x, y in pts], dtype=np.int32)


def render_top_down(
    snap: WorldSnapshot,
    scale: float = 60.0,
    lidar: LidarConfig | None = None,
) -> npt.NDArray[np.uint8]:
    """The picture as a BGR array; pass ``lidar`` to draw each robot's last scan."""
    cv = Canvas(snap.hall.hall_bounds, scale)
    img = np.full((cv.height, cv.width, 3), 70, dtype=np.uint8)
    fx0, fy0 = cv.px(-6.0, 0.0)
    fx1, fy1 = cv.px(6.0, 6.0)
    cv2.rectangle(img, (fx0, fy1), (fx1, fy0), (200, 200, 195), -1)
    for team in Team:
        x0, x1, y0, y1 = insertion_area(team)
        tint = tuple(int(0.3 * c + 0.7 * 200) for c in _TEAM_BGR[team])
        cv2.rectangle(img, cv.px(x0, y1), cv.px(x1, y0), tint, -1)
    font = cv2.FONT_HERSHEY_SIMPLEX
    for z in ZONES:
        x0, x1, y0, y1 = zone_bounds(z)
        cv2.rectangle(img, cv.px(x0, y1), cv.px(x1, y0), (170, 170, 165), 1)
        cv2.putText(img, f"Z{z}", cv.px(x0 + 0.05, y1 - 0.25), font, 0.3, (120, 120, 120), 1)
    wall_px = max(2, int(scale * 0.05))
    for a, b in snap.hall.field_walls:
        cv2.line(img, cv.px(*a), cv.px(*b), (40, 40, 40), wall_px)
    t = snap.time_ns / 1e9
    for m in snap.machines:
        team = Team.CYAN if m.name.startswith("C-") else Team.MAGENTA
        cv2.fillConvexPoly(img, cv.poly(machine_corners(m.pose)), _TEAM_BGR[team], cv2.LINE_AA)
        ix, iy, _ = point_world(m.pose, StationPoint.CONVEYOR_INPUT)
        ox, oy, _ = point_world(m.pose, StationPoint.CONVEYOR_OUTPUT)
        cv2.arrowedLine(img, cv.px(ox, oy), cv.px(ix, iy), (255, 255, 255), 1, cv2.LINE_AA, 0, 0.3)
        tx, ty = tower_position(m.pose)
        for k, lamp in enumerate((Lamp.RED, Lamp.YELLOW, Lamp.GREEN)):
            state = m.lamps.get(lamp, LampState.OFF)
            on = lamp_lit(state, t, snap.blink_hz)
            color = _LAMP_BGR[lamp] if on else (60, 60, 60)
            cx, cy = cv.px(tx, ty)
            lamp_r = max(2, int(scale * 0.04))
            cv2.circle(img, (cx + (k - 1) * 2 * lamp_r, cy), lamp_r, color, -1, cv2.LINE_AA)
        for point, wp in m.contents.items():
            if wp is not None:
                px, py, _ = point_world(m.pose, point)
                _draw_workpiece(img, cv, wp, px, py)
        label_at = cv.px(m.pose.x - 0.35, m.pose.y - 0.45)
        cv2.putText(img, f"{m.name} {m.refbox_state}", label_at, font, 0.35, (30, 30, 30), 1)
    for f in snap.floor:
        _draw_workpiece(img, cv, f.workpiece, f.x, f.y)
    for r in snap.robots:
        p = r.pose
        if lidar is not None and r.last_scan is not None:
            _draw_scan(img, cv, p.x, p.y, p.yaw, r.last_scan, lidar)
        color = _TEAM_BGR[r.id.team]
        center = cv.px(p.x, p.y)
        cv2.circle(img, center, int(r.radius * scale), color, -1, cv2.LINE_AA)
        cv2.circle(img, center, int(r.radius * scale), (30, 30, 30), 1, cv2.LINE_AA)
        tip = cv.px(p.x + r.radius * math.cos(p.yaw), p.y + r.radius * math.sin(p.yaw))
        cv2.line(img, center, tip, (255, 255, 255), 2, cv2.LINE_AA)
        cv2.putText(img, str(r.id.number), center, font, 0.4, (255, 255, 255), 1)
        if r.holding is not None:
            _draw_workpiece(img, cv, r.holding, p.x, p.y)
    cv2.putText(img, f"t = {t:8.2f} s", (8, 16), font, 0.45, (255, 255, 255), 1)
    return img


def _draw_workpiece(
    img: npt.NDArray[np.uint8], cv: Canvas, wp: Workpiece, x: float, y: float
) -> None:
    r = max(2, int(cv.scale * 0.035))
    c = cv.px(x, y)
    cv2.circle(img, c, r, _BASE_BGR[wp.base], -1, cv2.LINE_AA)
    if wp.cap is not None:
        cv2.circle(img, c, max(1, r // 2), (40, 40, 40) if wp.cap == 1 else (140, 140, 140), -1)
    cv2.circle(img, c, r, (0, 0, 0), 1, cv2.LINE_AA)


def _draw_scan(
    img: npt.NDArray[np.uint8],
    cv: Canvas,
    x: float,
    y: float,
    yaw: float,
    ranges: npt.NDArray[np.float32],
    lidar: LidarConfig,
) -> None:
    k = np.arange(ranges.shape[0])
    ang = yaw + lidar.angle_min + k * lidar.angle_increment
    hit = np.isfinite(ranges)
    r = np.where(hit, ranges, lidar.range_max)
    start = cv.px(x, y)
    for a, d, h in zip(ang.tolist(), r.tolist(), hit.tolist(), strict=True):
        end = cv.px(x + d * math.cos(a), y + d * math.sin(a))
        cv2.line(img, start, end, (0, 140, 255) if h else (190, 190, 160), 1)


def top_down_png(
    snap: WorldSnapshot, scale: float = 60.0, lidar: LidarConfig | None = None
) -> bytes:
    """The top-down picture encoded as PNG."""
    ok, buf = cv2.imencode(".png", render_top_down(snap, scale, lidar))
    if not ok:
        raise RuntimeError("OpenCV could not encode the picture")
    return bytes(buf.tobytes())
