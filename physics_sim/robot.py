"""A Robotino-sized omni-drive robot: body, drive, wheel odometry and localisation estimate.

Drive as in pymunk's ``examples/tank.py``: a kinematic control body carries the commanded
velocity and is joined to the robot body by a PivotJoint and a GearJoint with ``max_bias = 0``
(no position correction) and a force limit. The joints pull the body towards the commanded
velocity with at most the wheels' force, so collisions stop the robot, robots push each other,
and wheels "slip" when blocked (odometry then counts distance the body did not travel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from field_model import Pose2D, Team
from physics_sim.config import SimConfig
from physics_sim.geometry import wrap_angle
from physics_sim.workpieces import Workpiece

ROBOT_CATEGORY = 0b10


@dataclass(frozen=True, slots=True, order=True)
class RobotId:
    """A robot's identity on the field: team colour and jersey number."""

    team: Team
    number: int

    def __str__(self) -> str:
        return f"{self.team.name.lower()}-{self.number}"


@dataclass(slots=True)
class OdometryReading:
    pose: Pose2D
    vx: float
    vy: float
    omega: float


class Robot:
    """One robot in the world. The world steps it; sensors read its true and measured state."""

    def __init__(
        self,
        space: pymunk.Space,
        robot_id: RobotId,
        pose: Pose2D,
        config: SimConfig,
        rng: np.random.Generator,
        name: str = "",
    ) -> None:
        self.id = robot_id
        self.name = name or str(robot_id)
        self._cfg = config
        self._drive = config.drive
        body_cfg = config.body
        self.radius = body_cfg.radius
        self.height = body_cfg.height
        moment = pymunk.moment_for_circle(body_cfg.mass, 0.0, body_cfg.radius)
        self.body = pymunk.Body(body_cfg.mass, moment)
        self.body.position = (pose.x, pose.y)
        self.body.angle = pose.yaw
        self.shape = pymunk.Circle(self.body, body_cfg.radius)
        self.shape.friction = body_cfg.friction
        self.shape.elasticity = body_cfg.elasticity
        self.shape.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY)
        self.control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.control.position = (pose.x, pose.y)
        self.control.angle = pose.yaw
        self.pivot = pymunk.PivotJoint(self.control, self.body, (0, 0), (0, 0))
        self.pivot.max_bias = 0.0
        self.pivot.max_force = self._drive.max_force
        self.gear = pymunk.GearJoint(self.control, self.body, 0.0, 1.0)
        self.gear.max_bias = 0.0
        self.gear.max_force = self._drive.max_torque
        space.add(self.body, self.shape, self.control, self.pivot, self.gear)
        self._space = space

        self.target = (0.0, 0.0, 0.0)  # commanded (vx, vy, omega), robot frame
        self._control_moving = False  # the control body's velocity was last set non-zero
        self._control_omega = 0.0
        self.setpoint = (0.0, 0.0, 0.0)  # after the acceleration limits: what the wheels do
        self.last_command_time = 0.0
        self.holding: Workpiece | None = None
        self.gripper_busy_until: float | None = None

        odo = config.odometry
        self._rng = rng
        # Systematic calibration errors, fixed for the robot's life.
        self._odo_scale = 1.0 + rng.normal(0.0, odo.scale_error_sigma)
        self._odo_yaw_scale = 1.0 + rng.normal(0.0, odo.yaw_scale_error_sigma)
        self._odo = [pose.x, pose.y, pose.yaw]
        self._odo_dist = 0.0  # path length and rotation since the last noise draw
        self._odo_turn = 0.0
        loc = config.localisation
        start_bias = rng.normal(0.0, 1.0, 3)
        self._loc_bias = [
            float(start_bias[0]) * loc.bias_sigma_xy,
            float(start_bias[1]) * loc.bias_sigma_xy,
            float(start_bias[2]) * loc.bias_sigma_yaw,
        ]
        self._loc_time = 0.0
        # Normal draws in blocks: one generator call per 64 frames instead of two per frame.
        self._normals = np.empty((0, 9))
        self._normal_at = 0

    # -- commands ------------------------------------------------------------------------------
    def command_velocity(self, vx: float, vy: float, omega: float, now: float) -> None:
        """Set the target velocity (robot frame); limited to the drive's maxima."""
        d = self._drive
        if not all(math.isfinite(v) for v in (vx, vy, omega)):
            vx = vy = omega = 0.0
        speed = math.hypot(vx, vy)
        if speed > d.max_speed:
            vx, vy = vx * d.max_speed / speed, vy * d.max_speed / speed
        omega = max(-d.max_omega, min(d.max_omega, omega))
        self.target = (vx, vy, omega)
        self.last_command_time = now

    # -- stepping ------------------------------------------------------------------------------
    def before_step(self, dt: float, now: float) -> None:
        """Ramp the set-point towards the target and hand it to the control body."""
        d = self._drive
        tx, ty, tw = self.target
        if d.command_timeout is not None and now - self.last_command_time > d.command_timeout:
            tx = ty = tw = 0.0
            self.target = (0.0, 0.0, 0.0)
        sx, sy, sw = self.setpoint
        ex, ey = tx - sx, ty - sy
        e = math.hypot(ex, ey)
        dv = d.max_accel * dt
        if e > dv:
            ex, ey = ex * dv / e, ey * dv / e
        dw = d.max_alpha * dt
        ew = max(-dw, min(dw, tw - sw))
        sx, sy, sw = sx + ex, sy + ey, sw + ew
        self.setpoint = (sx, sy, sw)
        # pymunk's attribute setters cost microseconds each: skip the ones that change nothing.
        if sx or sy or self._control_moving:
            angle = self.body.angle
            c, s = math.cos(angle), math.sin(angle)
            self.control.velocity = (c * sx - s * sy, s * sx + c * sy)
            self._control_moving = bool(sx or sy)
        if sw != self._control_omega:
            self.control.angular_velocity = sw
            self._control_omega = sw
        if sx or sy or sw:
            self._integrate_odometry(dt, sx, sy, sw)

    def _integrate_odometry(self, dt: float, vx: float, vy: float, omega: float) -> None:
        # Wheel odometry integrates what the wheels turn (the set-point), not what the body
        # did: a blocked robot's odometry keeps counting.
        vx *= self._odo_scale
        vy *= self._odo_scale
        omega *= self._odo_yaw_scale
        x, y, yaw = self._odo
        mid = yaw + 0.5 * omega * dt
        c, s = math.cos(mid), math.sin(mid)
        self._odo[0] = x + (c * vx - s * vy) * dt
        self._odo[1] = y + (s * vx + c * vy) * dt
        self._odo[2] = yaw + omega * dt
        self._odo_dist += math.hypot(vx, vy) * dt
        self._odo_turn += abs(omega) * dt

    # -- state ---------------------------------------------------------------------------------
    @property
    def pose(self) -> Pose2D:
        """Ground-truth pose."""
        p = self.body.position
        return Pose2D(p.x, p.y, wrap_angle(self.body.angle))

    @property
    def velocity(self) -> tuple[float, float, float]:
        """Ground-truth velocity in the field frame."""
        v = self.body.velocity
        return v.x, v.y, self.body.angular_velocity

    def in_contact(self) -> bool:
        touching = False

        def seen(_arbiter: pymunk.Arbiter) -> None:
            nonlocal touching
            touching = True

        self.body.each_arbiter(seen)
        return touching

    def _frame_normals(self) -> list[float]:
        """Nine standard normal draws for one frame (odometry and localisation noise)."""
        if self._normal_at >= self._normals.shape[0]:
            self._normals = self._rng.normal(0.0, 1.0, (64, 9))
            self._normal_at = 0
        row: list[float] = self._normals[self._normal_at].tolist()
        self._normal_at += 1
        return row

    def read_odometry(self) -> OdometryReading:
        """The odometry pose, with noise for the path travelled since the last reading."""
        odo = self._cfg.odometry
        if self._odo_dist > 0.0 or self._odo_turn > 0.0:
            n = self._frame_normals()
            sig = odo.noise_per_metre * math.sqrt(self._odo_dist)
            self._odo[0] += n[0] * sig
            self._odo[1] += n[1] * sig
            self._odo[2] += n[2] * odo.yaw_noise_per_radian * math.sqrt(self._odo_turn)
            self._odo_dist = self._odo_turn = 0.0
        sx, sy, sw = self.setpoint
        return OdometryReading(
            Pose2D(self._odo[0], self._odo[1], wrap_angle(self._odo[2])),
            sx * self._odo_scale,
            sy * self._odo_scale,
            sw * self._odo_yaw_scale,
        )

    def read_localisation(self, now: float) -> Pose2D:
        """Truth plus an Ornstein-Uhlenbeck bias and white noise (stand-in for AMCL)."""
        loc = self._cfg.localisation
        dt = max(now - self._loc_time, 0.0)
        self._loc_time = now
        decay = math.exp(-dt / loc.bias_time_constant)
        keep = math.sqrt(max(1.0 - decay * decay, 0.0))
        n = self._frame_normals()[3:]
        sig_b = (loc.bias_sigma_xy, loc.bias_sigma_xy, loc.bias_sigma_yaw)
        sig_w = (loc.noise_sigma_xy, loc.noise_sigma_xy, loc.noise_sigma_yaw)
        b = self._loc_bias
        for i in range(3):
            b[i] = b[i] * decay + sig_b[i] * keep * n[i]
        p = self.body.position
        return Pose2D(
            p.x + b[0] + sig_w[0] * n[3],
            p.y + b[1] + sig_w[1] * n[4],
            wrap_angle(wrap_angle(self.body.angle) + b[2] + sig_w[2] * n[5]),
        )

    def gripper_point(self) -> tuple[float, float]:
        """Field-frame position of the gripper's working point."""
        p = self.body.position
        a = self.body.angle
        reach = self._cfg.gripper.reach
        return p.x + reach * math.cos(a), p.y + reach * math.sin(a)

    def remove(self) -> None:
        self._space.remove(self.body, self.shape, self.control, self.pivot, self.gear)
