"""The three-stage alignment controller in front of a machine (section 6.3.2.1, eqs. 6.1-6.10).

Errors are measured in the face frame: x along the face's inward normal (towards the machine),
y along the face to the robot's left, theta the rotation that squares the robot to the face.
``FaceError.from_front`` derives them from a lidar measurement (``MachineFront``). Commands
come out in the robot frame, since the base is omnidirectional and each axis is controlled on
its own.

* Stage 1, alignment at a safe distance (eq. 6.1): P on x only, ``v_x = P (dx - d_safe)``,
  until ``|dx - d_safe|`` is below a coarse tolerance. First and last step of every alignment.
* Stage 2, raw alignment at the safe distance (eqs. 6.2-6.4): PI on x, y and theta. Fast; it
  may overshoot, which is harmless at the safe distance.
* Stage 3, fine alignment (eqs. 6.5-6.10): integral action with saturation and anti-windup
  (Astrom's back-calculation, which the thesis cites). Two decisions:

  - Eq. 6.8 subtracts the last step's saturation excess ``T_k (v - sat(v))`` outside the
    integral; taken literally the integral itself keeps winding up while the command is
    saturated. We feed the excess back *into* the integrator (back-calculation), which is what
    the cited method does and what limits the overshoot.
  - A pure integral law on a velocity-commanded base is marginally stable (x'' = -I_k x: the
    robot oscillates about the target for ever). The fine stage therefore keeps a small P term
    (``fine_p``); ``fine_p = 0`` is the thesis's literal law.

No number for any gain, target or limit is in the thesis; the defaults below are ours, tuned on
the simulator's Robotino (1 m/s, 1.2 m/s^2) at a 10 Hz lidar. Every controller is a pure
function of the errors it is fed and the time step: no clock of its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from field_model import MACHINE_DEPTH, StationPoint
from field_model.machine_frame import POINT_SPECS
from robot_agent.executive import SkillState
from robot_agent.skills.machine_front import (
    MachineDetectionError,
    MachineFront,
    detect_machine_front,
)
from robot_agent.skills.motion import Velocity
from robot_agent.skills.scan import LaserScan
from robot_agent.vocabulary import AlignStage


@dataclass(frozen=True, slots=True)
class FaceError:
    """Where the robot stands against a target in front of a face (face frame)."""

    dx: float  # distance from the robot centre to the face, along the face normal
    dy: float  # the target's offset along the face, positive to the robot's left
    dtheta: float  # rotation that squares the robot to the face, positive to the left

    @staticmethod
    def from_front(front: MachineFront, lateral: float = 0.0) -> FaceError:
        """Errors towards the point ``lateral`` metres left of the face centre."""
        theta = front.heading_error
        tx, ty = front.along(lateral)
        # The target in the face frame: rotate the robot-frame point by -theta.
        c, s = math.cos(theta), math.sin(theta)
        return FaceError(front.distance, -s * tx + c * ty, theta)


@dataclass(frozen=True, slots=True)
class AlignmentGains:
    """Gains, targets, limits and tolerances of the three stages (SI units)."""

    safe_distance: float = 0.55  # d_safe: face to robot centre, room to turn (radius 0.23)
    # Stage 1 (eq. 6.1)
    safe_p: float = 1.2
    safe_tolerance: float = 0.05  # "can be chosen rather high"
    safe_speed: float = 0.35
    # Stage 2 (eqs. 6.2-6.4); the same P_k and I_k on every axis, as in the thesis
    raw_p: float = 1.2
    raw_i: float = 0.15
    raw_tolerance_xy: float = 0.015
    raw_tolerance_theta: float = math.radians(1.5)
    raw_speed: float = 0.35
    raw_omega: float = 0.8
    # Stage 3 (eqs. 6.5-6.10)
    fine_i: float = 0.3
    fine_p: float = 1.0  # 0 is the thesis's pure integral law (see the module docstring)
    fine_anti_windup: float = 1.0  # T_k
    fine_speed: float = 0.12  # v_max = -v_min
    fine_omega: float = 0.25  # omega_max = -omega_min
    fine_tolerance_xy: float = 0.004
    fine_tolerance_theta: float = math.radians(0.4)
    settle_speed: float = 0.02  # m/s: and the command is this slow (not passing through)
    settle_omega: float = 0.05  # rad/s
    settle_steps: int = 5  # a stage ends when the mean error of this many updates is within


def sat(value: float, low: float, high: float) -> float:
    """Eq. 6.5: max(x_min, min(x_max, x))."""
    return max(low, min(high, value))


@dataclass(slots=True)
class _Integrator:
    value: float = 0.0

    def reset(self) -> None:
        self.value = 0.0


@dataclass(frozen=True, slots=True)
class AlignmentTarget:
    """Targets x_t, y_t, theta_t of eqs. 6.2-6.10 (face frame)."""

    x: float
    y: float = 0.0
    theta: float = 0.0


@dataclass
class AlignmentController:
    """One stage's control law; ``update`` returns the command and whether the stage is done."""

    stage: AlignStage
    target: AlignmentTarget
    gains: AlignmentGains = field(default_factory=AlignmentGains)

    def __post_init__(self) -> None:
        self._ix, self._iy, self._it = _Integrator(), _Integrator(), _Integrator()
        self._last = (0.0, 0.0, 0.0)  # unsaturated v_x, v_y, omega of the last step
        self._recent: list[tuple[float, float, float]] = []

    def reset(self) -> None:
        for i in (self._ix, self._iy, self._it):
            i.reset()
        self._last = (0.0, 0.0, 0.0)
        self._recent.clear()

    def update(self, error: FaceError, dt: float) -> tuple[Velocity, bool]:
        """The command for the measured errors after ``dt`` seconds; True once settled."""
        ex = error.dx - self.target.x
        ey = error.dy - self.target.y
        et = error.dtheta - self.target.theta
        g = self.gains
        if self.stage is AlignStage.SAFE_DISTANCE:
            face = (sat(g.safe_p * ex, -g.safe_speed, g.safe_speed), 0.0, 0.0)  # eq. 6.1
        elif self.stage is AlignStage.RAW_SAFE_DISTANCE:
            face = (
                self._pi(self._ix, ex, dt, g.raw_speed),  # eq. 6.2
                self._pi(self._iy, ey, dt, g.raw_speed),  # eq. 6.3
                self._pi(self._it, et, dt, g.raw_omega),  # eq. 6.4
            )
        else:
            face = self._fine(ex, ey, et, dt)
        # A stage with integral action may pass through the target fast: it must also rest.
        at_rest = self.stage is AlignStage.SAFE_DISTANCE or _at_rest(face, g)
        done = self._settle(ex, ey, et) and at_rest
        if done:
            return Velocity.zero(), True
        return _to_robot(face, error.dtheta), False

    def _settle(self, ex: float, ey: float, et: float) -> bool:
        """True once the mean error of the last ``settle_steps`` updates is within the
        stage's tolerance (the mean, since single lidar measurements are noisy)."""
        g = self.gains
        self._recent.append((ex, ey, et))
        del self._recent[: -g.settle_steps]
        if len(self._recent) < g.settle_steps:
            return False
        mx, my, mt = (sum(e[k] for e in self._recent) / len(self._recent) for k in range(3))
        if self.stage is AlignStage.SAFE_DISTANCE:
            return abs(mx) < g.safe_tolerance
        if self.stage is AlignStage.RAW_SAFE_DISTANCE:
            tol_xy, tol_t = g.raw_tolerance_xy, g.raw_tolerance_theta
        else:
            tol_xy, tol_t = g.fine_tolerance_xy, g.fine_tolerance_theta
        return abs(mx) < tol_xy and abs(my) < tol_xy and abs(mt) < tol_t

    def _pi(self, integ: _Integrator, e: float, dt: float, limit: float) -> float:
        # Clamp the integral so that its share alone cannot exceed the limit.
        bound = limit / max(self.gains.raw_i, 1e-9)
        integ.value = sat(integ.value + e * dt, -bound, bound)
        return sat(self.gains.raw_p * e + self.gains.raw_i * integ.value, -limit, limit)

    def _fine(self, ex: float, ey: float, et: float, dt: float) -> tuple[float, float, float]:
        g = self.gains
        limits = (g.fine_speed, g.fine_speed, g.fine_omega)
        out = []
        for integ, e, last, limit in zip(
            (self._ix, self._iy, self._it), (ex, ey, et), self._last, limits, strict=True
        ):
            # eqs. 6.8-6.10 with the windup excess fed back into the integrator
            excess = last - sat(last, -limit, limit)
            integ.value += dt * (g.fine_i * e - g.fine_anti_windup * excess)
            out.append(g.fine_p * e + integ.value)
        self._last = (out[0], out[1], out[2])
        return (
            sat(out[0], -limits[0], limits[0]),
            sat(out[1], -limits[1], limits[1]),
            sat(out[2], -limits[2], limits[2]),
        )


def _at_rest(face: tuple[float, float, float], gains: AlignmentGains) -> bool:
    """The commanded motion is small: the robot is not passing through the target."""
    vx, vy, omega = face
    limit = gains.settle_speed
    return abs(vx) < limit and abs(vy) < limit and abs(omega) < gains.settle_omega


def _to_robot(face: tuple[float, float, float], dtheta: float) -> Velocity:
    """A face-frame velocity in the robot frame: the face frame's x axis lies at ``dtheta``."""
    c, s = math.cos(dtheta), math.sin(dtheta)
    vx, vy, omega = face
    return Velocity(c * vx - s * vy, s * vx + c * vy, omega)


MIN_FACE_WIDTH = 0.2  # m: shorter runs are noise or a robot
MAX_FACE_WIDTH = 0.85  # m: a machine face is 0.70 m (0.35 m at its sides)


def point_lateral(point: StationPoint) -> float:
    """A station point's offset from its face's centre, positive to the left of a robot that
    faces the face (input face: the machine's -y; output face: its +y)."""
    spec = POINT_SPECS[point]
    return spec.y if point is StationPoint.CONVEYOR_OUTPUT else -spec.y


def fine_distance(point: StationPoint, reach: float) -> float:
    """Face-to-centre distance at which a gripper ``reach`` ahead of the robot centre is on the
    station point."""
    return reach - (MACHINE_DEPTH / 2 - abs(POINT_SPECS[point].x))


class MachineAlignment:
    """One alignment stage as a skill on lidar scans.

    Fed each new scan (and whether a tag of the machine is in view), it measures the face
    (``detect_machine_front``) and returns the drive command with the skill's state: RUNNING,
    SUCCESS once the stage settled, FAIL when the machine cannot be measured for ``lost_limit``
    seconds (the robot stops meanwhile).
    """

    def __init__(
        self,
        stage: AlignStage,
        point: StationPoint | None,
        reach: float = 0.28,
        gains: AlignmentGains | None = None,
        lost_limit: float = 1.0,
    ) -> None:
        self.gains = gains or AlignmentGains()
        x = self.gains.safe_distance
        if stage is AlignStage.FINE:
            if point is None:
                raise ValueError("fine alignment needs a station point")
            x = fine_distance(point, reach)
        lateral = 0.0 if point is None else point_lateral(point)
        self.lateral = lateral
        self.controller = AlignmentController(stage, AlignmentTarget(x), self.gains)
        self.lost_limit = lost_limit
        self._last_time: float | None = None
        self._last_seen: float | None = None
        self._bearing = 0.0  # towards the face centre last measured; straight ahead at first

    def step(self, scan: LaserScan, tag_visible: bool, now: float) -> tuple[Velocity, SkillState]:
        dt = 0.0 if self._last_time is None else max(now - self._last_time, 0.0)
        self._last_time = now
        if self._last_seen is None:
            self._last_seen = now
        try:
            front = detect_machine_front(scan, tag_visible, bearing=self._bearing)
            if not MIN_FACE_WIDTH <= front.width <= MAX_FACE_WIDTH:
                raise MachineDetectionError(f"a face {front.width:.2f} m wide is no machine's")
        except MachineDetectionError as exc:
            if now - self._last_seen >= self.lost_limit:
                return Velocity.zero(), SkillState.fail(f"machine lost: {exc}")
            return Velocity.zero(), SkillState.running()
        self._last_seen = now
        self._bearing = math.atan2(front.center[1], front.center[0])
        command, done = self.controller.update(FaceError.from_front(front, self.lateral), dt)
        return command, SkillState.success() if done else SkillState.running()
