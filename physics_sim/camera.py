"""The front colour camera: renders what a robot sees of machines and their signal towers.

A pinhole camera on the robot (mount offset, height and upward pitch from CameraConfig) looks
at the scene; machines are boxes with their marker tags, each with a pole and three stacked
lamps (green bottom, yellow, red top); robots are dark cylinders. Objects are painted far to
near, so nearer machines and robots occlude towers partially, as they would in a real image.
Lamps ON are bright and bloom, OFF are dark tinted plastic, BLINK alternates at ``blink_hz``
in simulated time. Each image gets an exposure gain, sensor noise, defocus blur and motion
blur while turning, drawn from the robot's seeded generator.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from field_model import Pose2D, Team
from physics_sim.config import CameraConfig
from physics_sim.geometry import (
    LAMP_HEIGHT,
    MACHINE_HEIGHT,
    MACHINE_WIDTH,
    TAG_SIZE,
    TOWER_BASE,
    TOWER_RADIUS,
    machine_corners,
    tower_position,
)
from physics_sim.machines import Lamp, LampPattern, LampState

Image = npt.NDArray[np.uint8]
# The simulator renders many tiny images on one core; OpenCV's thread pool costs more than it
# saves on 160 x 120 pixels (measured 2-3x slower per call on a loaded two-core machine).
cv2.setNumThreads(1)
_NEAR = 0.03
_LAMP_ORDER = (Lamp.GREEN, Lamp.YELLOW, Lamp.RED)  # bottom to top
# BGR colours: a lit lamp, its bloom, and the unlit plastic.
_LIT = {Lamp.RED: (60, 50, 255), Lamp.YELLOW: (60, 225, 255), Lamp.GREEN: (90, 255, 70)}
_GLOW = {Lamp.RED: (20, 20, 200), Lamp.YELLOW: (20, 160, 200), Lamp.GREEN: (30, 190, 20)}
_UNLIT = {Lamp.RED: (40, 36, 72), Lamp.YELLOW: (34, 68, 80), Lamp.GREEN: (42, 72, 38)}
_TEAM = {Team.CYAN: (200, 190, 30), Team.MAGENTA: (170, 40, 190)}
_TAG_HEIGHT = 0.54
_TAG_INK = (25, 25, 25)
_DARK = (0, 0, 0)
Color = tuple[int, int, int]


class _Scene:
    """Quads in painting order (far to near): their 3-D corners as blocks of (4 k, 3) arrays,
    so that one numpy projection serves the whole image, and their colours."""

    __slots__ = ("blocks", "colors", "glows")

    def __init__(self) -> None:
        self.blocks: list[npt.NDArray[np.float64]] = []
        self.colors: list[Color] = []
        self.glows: list[Color] = []

    def add(self, block: _Quads) -> None:
        self.blocks.append(block.points)
        self.colors += block.colors
        self.glows += block.glows


class _Quads:
    """Vertical (or flat) quads: corners (4 k, 3) and a colour and bloom colour per quad."""

    __slots__ = ("_pts", "colors", "glows", "points")

    def __init__(self) -> None:
        self.colors: list[Color] = []
        self.glows: list[Color] = []
        self._pts: list[tuple[float, float, float]] = []
        self.points = np.empty((0, 3))

    def quad(
        self,
        a: tuple[float, float],
        b: tuple[float, float],
        z0: float,
        z1: float,
        color: Color,
        glow: Color = (0, 0, 0),
    ) -> None:
        """A vertical rectangle from a to b between heights z0 and z1."""
        self._pts += [(a[0], a[1], z0), (b[0], b[1], z0), (b[0], b[1], z1), (a[0], a[1], z1)]
        self.colors.append(color)
        self.glows.append(glow)

    def flat(self, pts: list[tuple[float, float, float]], color: Color) -> None:
        self._pts += pts
        self.colors.append(color)
        self.glows.append((0, 0, 0))

    def done(self) -> _Quads:
        self.points = np.array(self._pts, dtype=np.float64).reshape(-1, 3)
        return self


class _Silhouette:
    """Quads across the view ray of an upright body of revolution (tower, robot): corner
    j lies at centre + r_j * (unit vector across the ray), at height z_j."""

    __slots__ = ("colors", "glows", "r", "z")

    def __init__(self, bands: list[tuple[float, float, float, float, Color, Color]]) -> None:
        # (z0, z1, r_lo, r_hi, colour, glow) per quad; corners as in _Quads.quad(a, b, ...).
        self.r = np.array([[lo, hi, hi, lo] for _, _, lo, hi, _, _ in bands]).reshape(-1, 1)
        self.z = np.array([[z0, z0, z1, z1] for z0, z1, _, _, _, _ in bands]).reshape(-1)
        self.colors = [b[4] for b in bands]
        self.glows = [b[5] for b in bands]

    def place(self, x: float, y: float, px: float, py: float) -> _Quads:
        q = _Quads()
        pts = np.empty((self.z.shape[0], 3))
        pts[:, 0:2] = self.r * (px, py)
        pts[:, 0] += x
        pts[:, 1] += y
        pts[:, 2] = self.z
        q.points = pts
        q.colors = self.colors
        q.glows = self.glows
        return q


def _tower_bands(
    lit: tuple[bool, bool, bool], detailed: bool
) -> list[tuple[float, float, float, float, Color, Color]]:
    bands: list[tuple[float, float, float, float, Color, Color]] = [
        (MACHINE_HEIGHT, TOWER_BASE, -0.012, 0.012, (45, 45, 45), _DARK)
    ]
    for i, lamp in enumerate(_LAMP_ORDER):
        z0 = TOWER_BASE + i * LAMP_HEIGHT
        z1 = z0 + LAMP_HEIGHT - 0.004
        if lit[i]:
            bands.append((z0, z1, -TOWER_RADIUS, TOWER_RADIUS, _LIT[lamp], _GLOW[lamp]))
            if detailed:
                core = TOWER_RADIUS * 0.45
                bands.append((z0 + 0.015, z1 - 0.015, -core, core, (235, 245, 250), _GLOW[lamp]))
        else:
            u = _UNLIT[lamp]
            bands.append((z0, z1, -TOWER_RADIUS, TOWER_RADIUS, u, _DARK))
            if detailed:
                # Specular highlight on the unlit plastic.
                off = 0.4 * TOWER_RADIUS
                r = TOWER_RADIUS * 0.15
                shine = (u[0] + 40, u[1] + 40, u[2] + 40)
                bands.append((z0 + 0.01, z1 - 0.01, off - r, off + r, shine, _DARK))
    top = TOWER_BASE + 3 * LAMP_HEIGHT
    bands.append((top, top + 0.025, -TOWER_RADIUS, TOWER_RADIUS, (55, 55, 58), _DARK))
    return bands


_TOWERS = {
    ((g, y, r), detailed): _Silhouette(_tower_bands((g, y, r), detailed))
    for g, y, r in itertools.product((False, True), repeat=3)
    for detailed in (False, True)
}


class _MachineModel:
    """A machine's box quads in the field frame, per set of visible faces and level of detail
    (a machine's pose rarely changes, so the camera builds these once, not per image)."""

    __slots__ = ("_boxes", "corners", "mids", "normals", "shades", "team", "tower", "x", "y")

    def __init__(self, pose: Pose2D, team: Team) -> None:
        self.x, self.y = pose.x, pose.y
        self.corners = machine_corners(pose)
        self.team = team
        self.tower = tower_position(pose)
        self.normals: list[tuple[float, float]] = []
        self.mids: list[tuple[float, float]] = []
        for i in range(4):
            (ax, ay), (bx, by) = self.corners[i], self.corners[(i + 1) % 4]
            edge_len = math.hypot(bx - ax, by - ay)
            self.normals.append(((by - ay) / edge_len, -(bx - ax) / edge_len))  # outward
            self.mids.append(((ax + bx) / 2, (ay + by) / 2))
        self._boxes: dict[tuple[int, bool, bool], _Quads] = {}

    def visible_faces(self, x0: float, y0: float) -> int:
        mask = 0
        for i in range(4):
            (nx, ny), (mx, my) = self.normals[i], self.mids[i]
            if nx * (x0 - mx) + ny * (y0 - my) > 0:
                mask |= 1 << i
        return mask

    def box(self, faces: int, detailed: bool, top: bool) -> _Quads:
        key = (faces, detailed, top)
        quads = self._boxes.get(key)
        if quads is None:
            quads = self._boxes[key] = self._build_box(faces, detailed, top)
        return quads

    def _build_box(self, faces: int, detailed: bool, top: bool) -> _Quads:
        q = _Quads()
        corners = self.corners
        tc = _TEAM[self.team]
        for i in range(4):
            if not faces & (1 << i):
                continue  # back face
            (ax, ay), (bx, by) = corners[i], corners[(i + 1) % 4]
            nx, ny = self.normals[i]
            edge_len = math.hypot(bx - ax, by - ay)
            # Lambert-like shading against a light from the hall's ceiling corner.
            shade = 0.65 + 0.35 * max(0.0, 0.6 * nx + 0.8 * ny)
            body = int(150 * shade)
            q.quad((ax, ay), (bx, by), 0.0, MACHINE_HEIGHT, (body, body, body + 4))
            if not detailed:
                continue
            team = (int(tc[0] * shade), int(tc[1] * shade), int(tc[2] * shade))
            q.quad((ax, ay), (bx, by), MACHINE_HEIGHT - 0.12, MACHINE_HEIGHT - 0.06, team)
            if abs(edge_len - MACHINE_WIDTH) < 1e-6:
                mx, my = (ax + bx) / 2 + 0.004 * nx, (ay + by) / 2 + 0.004 * ny
                tx, ty = (bx - ax) / edge_len, (by - ay) / edge_len
                for half, color in ((TAG_SIZE / 2, (235, 235, 235)), (TAG_SIZE * 0.35, _TAG_INK)):
                    q.quad(
                        (mx - half * tx, my - half * ty),
                        (mx + half * tx, my + half * ty),
                        _TAG_HEIGHT - half,
                        _TAG_HEIGHT + half,
                        color,
                    )
        if top:
            q.flat([(x, y, MACHINE_HEIGHT) for x, y in corners], (175, 175, 178))
        return q.done()


@functools.lru_cache(maxsize=128)
def _machine_model(pose: Pose2D, team: Team) -> _MachineModel:
    return _MachineModel(pose, team)


@dataclass(frozen=True, slots=True)
class MachineView:
    """What the camera needs of a machine."""

    pose: Pose2D
    lamps: LampPattern
    team: Team


@dataclass(frozen=True, slots=True)
class RobotView:
    x: float
    y: float
    radius: float
    height: float


def lamp_lit(state: LampState, time: float, blink_hz: float) -> bool:
    """Whether a lamp emits light at ``time`` (BLINK: on in the first half of each period)."""
    if state is LampState.ON:
        return True
    if state is LampState.BLINK:
        return math.floor(time * blink_hz * 2.0) % 2 == 0
    return False


class CameraRenderer:
    """Renders images for one robot's camera; keeps the background and a noise bank."""

    def __init__(self, config: CameraConfig, rng: np.random.Generator) -> None:
        self.cfg = config
        self._rng = rng
        w, h = config.width, config.height
        self.fx = (w / 2) / math.tan(config.hfov / 2)
        self.cx, self.cy = w / 2, h / 2
        # A per-robot white balance and brightness, as two real cameras differ.
        self._tint = np.exp(rng.normal(0.0, 0.04, 3))
        self._base_gain = math.exp(rng.normal(0.0, 0.08))
        self._background = self._make_background(rng)
        self._robot_bodies: dict[tuple[float, float], _Silhouette] = {}
        n = h * w * 3
        self._defocus = (
            cv2.getGaussianKernel(3, config.blur_sigma) if config.blur_sigma > 0.3 else None
        )
        noise = np.clip(np.round(rng.normal(0.0, config.noise_sigma, 2 * n)), -255, 255)
        self._noise_up = np.maximum(noise, 0).astype(np.uint8)
        self._noise_down = np.maximum(-noise, 0).astype(np.uint8)

    # -- projection ----------------------------------------------------------------------------
    def _camera(self, robot: Pose2D) -> tuple[float, float, float, float]:
        c, s = math.cos(robot.yaw), math.sin(robot.yaw)
        return robot.x + self.cfg.mount_x * c, robot.y + self.cfg.mount_x * s, c, s

    def _project(
        self, cam: tuple[float, float, float, float], pts: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Pixel coordinates (N, 2) and depths (N,) of field-frame points (N, 3)."""
        x0, y0, c, s = cam
        dx = pts[:, 0] - x0
        dy = pts[:, 1] - y0
        dz = pts[:, 2] - self.cfg.mount_height
        fwd = c * dx + s * dy
        left = -s * dx + c * dy
        cp, sp = math.cos(self.cfg.pitch), math.sin(self.cfg.pitch)
        depth = fwd * cp + dz * sp
        up = -fwd * sp + dz * cp
        safe = np.where(depth > _NEAR, depth, _NEAR)
        u = self.cx - self.fx * left / safe
        v = self.cy - self.fx * up / safe
        return np.stack([u, v], axis=1), depth

    def pixel(self, robot: Pose2D, x: float, y: float, z: float) -> tuple[float, float, float]:
        """Where a field point appears in this robot's image: (u, v, depth); depth <= 0 is
        behind the camera. For tests and for labelling training images."""
        uv, depth = self._project(self._camera(robot), np.array([[x, y, z]]))
        return float(uv[0, 0]), float(uv[0, 1]), float(depth[0])

    def lamp_pixel(self, robot: Pose2D, machine: Pose2D, lamp: Lamp) -> tuple[float, float, float]:
        """Image position of the centre of one lamp of a machine's signal tower."""
        tx, ty = tower_position(machine)
        z = TOWER_BASE + (_LAMP_ORDER.index(lamp) + 0.5) * LAMP_HEIGHT
        return self.pixel(robot, tx, ty, z)

    # -- scene ---------------------------------------------------------------------------------
    def _make_background(self, rng: np.random.Generator) -> Image:
        cfg = self.cfg
        w, h = cfg.width, cfg.height
        horizon = self.cy + self.fx * math.tan(cfg.pitch)
        rows = np.arange(h, dtype=np.float64)[:, None]
        wall = 150.0 + 25.0 * (rows / h)
        floor = 95.0 - 15.0 * np.clip((rows - horizon) / max(h - horizon, 1.0), 0.0, 1.0)
        grey = np.where(rows < horizon, wall, floor)
        img = np.repeat(np.repeat(grey, w, axis=1)[:, :, None], 3, axis=2)
        img *= np.array([1.02, 1.0, 0.97]) * self._tint  # warm hall light, camera white balance
        # Unsaturated clutter on the hall wall (doors, posters, tables) behind the field.
        for _ in range(4):
            x0 = int(rng.integers(0, w))
            bw = int(rng.integers(w // 16 + 1, w // 5 + 2))
            top = int(max(0.0, horizon - rng.integers(h // 10 + 1, h // 3 + 2)))
            shade = rng.uniform(0.75, 1.15)
            img[top : int(max(horizon, 1)), x0 : x0 + bw] *= shade
        # Vignetting of a cheap lens.
        yy, xx = np.mgrid[0:h, 0:w]
        r2 = ((xx - self.cx) / w) ** 2 + ((yy - self.cy) / h) ** 2
        img *= (1.0 - 0.5 * r2)[:, :, None]
        out: Image = np.clip(img, 0, 255).astype(np.uint8)
        return out

    def render(
        self,
        robot: Pose2D,
        machines: list[MachineView],
        robots: list[RobotView],
        time: float,
        omega: float,
        blink_hz: float,
    ) -> Image:
        """The image the robot at ``robot`` sees at simulated ``time``."""
        cam = self._camera(robot)
        items: list[tuple[float, int, MachineView | RobotView]] = []
        half_fov = self.cfg.hfov / 2
        for i, m in enumerate(machines):
            if self._in_view(cam, m.pose.x, m.pose.y, 0.45, half_fov):
                items.append((self._distance(cam, m.pose.x, m.pose.y), i, m))
        for j, r in enumerate(robots):
            if self._in_view(cam, r.x, r.y, r.radius + 0.05, half_fov):
                items.append((self._distance(cam, r.x, r.y), len(machines) + j, r))
        items.sort(key=lambda it: (-it[0], it[1]))
        scene = _Scene()
        for _, _, obj in items:
            if isinstance(obj, MachineView):
                self._add_machine(scene, cam, obj, time, blink_hz)
            else:
                self._add_robot(scene, cam, obj)
        img = self._background.copy()
        glow = self._paint(scene, cam, img)
        return self._expose(img, glow, omega)

    @staticmethod
    def _distance(cam: tuple[float, float, float, float], x: float, y: float) -> float:
        return math.hypot(x - cam[0], y - cam[1])

    @staticmethod
    def _in_view(
        cam: tuple[float, float, float, float], x: float, y: float, radius: float, half_fov: float
    ) -> bool:
        x0, y0, c, s = cam
        dx, dy = x - x0, y - y0
        fwd = c * dx + s * dy
        left = -s * dx + c * dy
        d = math.hypot(dx, dy)
        if d <= radius:
            return fwd > -radius  # the camera is inside the object's bounding circle
        if fwd < -radius:
            return False
        bearing = abs(math.atan2(left, fwd))
        return bearing - math.asin(min(radius / d, 1.0)) <= half_fov

    def _paint(
        self, scene: _Scene, cam: tuple[float, float, float, float], img: Image
    ) -> Image | None:
        """Fill the quads into ``img``; returns the lamps' bloom image if a lamp is lit."""
        colors, glows = scene.colors, scene.glows
        if not colors:
            return None
        pts = scene.blocks[0] if len(scene.blocks) == 1 else np.concatenate(scene.blocks)
        uv, depth = self._project(cam, pts)
        fixed = np.clip(np.round(uv * 16), -(2**24), 2**24).astype(np.int32).reshape(-1, 4, 2)
        # In front of the camera and overlapping the image (fixed point: 16 per pixel).
        lo_px = fixed.min(axis=1)
        hi_px = fixed.max(axis=1)
        w16, h16 = 16 * self.cfg.width, 16 * self.cfg.height
        on_image = (
            (depth.reshape(-1, 4).min(axis=1) > _NEAR)
            & (hi_px[:, 0] >= -16)
            & (lo_px[:, 0] < w16 + 16)
            & (hi_px[:, 1] >= -16)
            & (lo_px[:, 1] < h16 + 16)
        )
        drawable = np.flatnonzero(on_image).tolist()
        for i in drawable:
            cv2.fillConvexPoly(img, fixed[i], colors[i], lineType=cv2.LINE_8, shift=4)
        first_lit = next((i for i in drawable if glows[i] != _DARK), None)
        if first_lit is None:
            return None
        # What is painted in front of a lit lamp also hides its bloom; a quad that overlaps no
        # bloom painted before it changes nothing there, so only those near the lamps are drawn.
        glow = np.zeros_like(img)
        lo = lo_px.tolist()
        hi = hi_px.tolist()
        box: list[int] | None = None
        for i in drawable:
            if i < first_lit:
                continue
            g = glows[i]
            (x0, y0), (x1, y1) = lo[i], hi[i]
            if g != _DARK:
                box = (
                    [x0, y0, x1, y1]
                    if box is None
                    else [min(box[0], x0), min(box[1], y0), max(box[2], x1), max(box[3], y1)]
                )
            elif box is None or x0 > box[2] or x1 < box[0] or y0 > box[3] or y1 < box[1]:
                continue
            cv2.fillConvexPoly(glow, fixed[i], g, lineType=cv2.LINE_8, shift=4)
        return glow

    def _add_machine(
        self,
        scene: _Scene,
        cam: tuple[float, float, float, float],
        m: MachineView,
        time: float,
        blink_hz: float,
    ) -> None:
        x0, y0, _, _ = cam
        model = _machine_model(m.pose, m.team)
        # Level of detail: beyond this distance stripes and tags are under two pixels tall.
        detailed = math.hypot(model.x - x0, model.y - y0) * 30.0 < self.fx
        box = model.box(
            model.visible_faces(x0, y0), detailed, self.cfg.mount_height > MACHINE_HEIGHT
        )
        if box.colors:
            scene.add(box)
        tx, ty = model.tower
        vx, vy = tx - x0, ty - y0
        d = math.hypot(vx, vy)
        if d < 1e-6:
            return
        lamps = m.lamps
        off = LampState.OFF
        lit = (
            lamp_lit(lamps.get(Lamp.GREEN, off), time, blink_hz),
            lamp_lit(lamps.get(Lamp.YELLOW, off), time, blink_hz),
            lamp_lit(lamps.get(Lamp.RED, off), time, blink_hz),
        )
        # The tower's silhouette edges lie across the view ray; highlights only when they are
        # wider than about a pixel.
        tower = _TOWERS[(lit, d * 12.0 < self.fx)]
        scene.add(tower.place(tx, ty, -vy / d, vx / d))

    def _add_robot(
        self, scene: _Scene, cam: tuple[float, float, float, float], r: RobotView
    ) -> None:
        x0, y0, _, _ = cam
        vx, vy = r.x - x0, r.y - y0
        d = math.hypot(vx, vy)
        if d <= r.radius:
            return
        key = (r.radius, r.height)
        body = self._robot_bodies.get(key)
        if body is None:
            rad, top = r.radius, r.height
            body = self._robot_bodies[key] = _Silhouette(
                [
                    (0.0, 0.32, -rad, rad, (45, 45, 48), _DARK),
                    (0.32, top, -0.8 * rad, 0.8 * rad, (105, 108, 110), _DARK),
                ]
            )
        scene.add(body.place(r.x, r.y, -vy / d, vx / d))

    # -- sensor effects ------------------------------------------------------------------------
    def _expose(self, img: Image, glow: Image | None, omega: float) -> Image:
        cfg = self.cfg
        gain = self._base_gain * math.exp(self._rng.normal(0.0, cfg.exposure_sigma))
        # The gain rides on a pass that runs anyway (bloom mix or defocus), not one of its own.
        kernel = self._defocus
        if glow is not None:
            # Bloom: blur at half resolution (a full-size Gaussian costs several times more).
            w, h = cfg.width, cfg.height
            small = cv2.resize(glow, (max(w // 2, 1), max(h // 2, 1)), interpolation=cv2.INTER_AREA)
            small = cv2.blur(small, (3, 3))
            bloom = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
            out = cv2.addWeighted(img, gain, bloom, 0.6 * gain, 0.0)
            if kernel is not None:
                out = cv2.sepFilter2D(out, -1, kernel, kernel)
        elif kernel is not None:
            out = cv2.sepFilter2D(img, -1, kernel * gain, kernel)
        else:
            out = cv2.convertScaleAbs(img, alpha=gain)
        smear = abs(omega) * cfg.motion_blur_exposure * self.fx
        if smear >= 1.5:
            k = min(round(smear), cfg.width // 4)
            out = cv2.blur(out, (k, 1))
        # Sensor noise: a random window of a pre-drawn bank, added and subtracted with
        # saturation (uint8 OpenCV arithmetic is several times cheaper than int16 numpy).
        n = out.size
        off = int(self._rng.integers(0, self._noise_up.shape[0] - n))
        shape = out.shape
        out = cv2.add(out, self._noise_up[off : off + n].reshape(shape))
        result = cv2.subtract(out, self._noise_down[off : off + n].reshape(shape))
        return np.asarray(result, dtype=np.uint8)


def encode_image(image: Image, jpeg: bool, quality: int = 85) -> bytes:
    """PNG or JPEG bytes of a BGR image."""
    if jpeg:
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    else:
        ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise RuntimeError("OpenCV could not encode the camera image")
    return bytes(buf.tobytes())
