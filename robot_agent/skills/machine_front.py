"""Machine front detection on a lidar scan, after Algorithm 1 (section 6.3.1.1).

From the central beam, walk beam by beam to each side until the reflections jump by more than
``epsilon``: the last beam before the jump is the machine's edge on that side. The two edges
give the face's centre and, with a line through the face's points, its orientation.

Ambiguities of the thesis, decided here:

* Algorithm 1 compares every beam with the *central* point (``old_point`` is never updated);
  the prose says "the Euclidean distance between adjacent beams". We compare adjacent beams:
  against the centre point any epsilon small enough to see a jump would stop inside a 0.70 m
  face.
* Algorithm 1 returns the first beam *off* the machine (the index where the jump happens). We
  return the last beam *on* it; the other one lies on whatever is behind the machine.
* "Left" in the thesis iterates to lower beam indices. Here left means the robot's left (+y),
  i.e. higher beam indices of a counter-clockwise scan, as the robot link delivers it.
* A face seen at an angle runs on into the machine's side face without a jump at the corner,
  so a side also ends where the points leave the face's line by more than ``line_tolerance``.
* The thesis computes centre and orientation "from these outer points"; the centre is the
  midpoint of the edges projected onto the face's line, the orientation is that line's, fitted
  to all the face's points (two points 0.7 m apart with 1 cm lidar noise give about 1.6 degrees
  of noise, the fit a fraction of it).
* Beams without a return (+inf) or out of range count as a jump.
* "No AR tag visible" is the caller's knowledge: it passes ``tag_visible``.
* The true corner lies between the last beam on the face and the first beam off it; each edge
  is moved out by half the beam spacing there, the expected distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot_agent.skills.scan import FloatArray, LaserScan

D_MAX = 1.5  # m: farthest central-beam range at which a machine is looked for
EPSILON = 0.08  # m: the largest jump between adjacent reflections on one face
LINE_TOLERANCE = 0.035  # m: how far a face point may lie off the face's line
MIN_FACE_POINTS = 5


class MachineDetectionError(Exception):
    """No machine front could be measured in a scan (the reason is the message)."""


class NoMachineFound(MachineDetectionError):
    """Nothing within ``d_max`` on the central beam."""


class NotAMachine(MachineDetectionError):
    """Something is in front, but no machine tag is visible."""


class EdgeNotVisible(MachineDetectionError):
    """One side of the face runs out of the scan (or the face is too short to fit)."""


@dataclass(frozen=True, slots=True)
class MachineFront:
    """A measured machine face in the robot frame (metres, radians).

    ``normal_yaw`` is the direction of the face's outward normal (from the face towards the
    robot); a robot squarely facing the face sees it at pi. ``left`` is on the robot's left.
    """

    left: tuple[float, float]
    right: tuple[float, float]
    center: tuple[float, float]
    normal_yaw: float
    width: float
    points: int

    @property
    def distance(self) -> float:
        """Perpendicular distance from the robot centre to the face's line."""
        nx, ny = math.cos(self.normal_yaw), math.sin(self.normal_yaw)
        return -(self.center[0] * nx + self.center[1] * ny)

    @property
    def heading_error(self) -> float:
        """The rotation that would make the robot face the face squarely (positive: left)."""
        return math.atan2(-math.sin(self.normal_yaw), -math.cos(self.normal_yaw))

    def along(self, lateral: float) -> tuple[float, float]:
        """The point ``lateral`` metres from the centre along the face, towards ``left``."""
        dx, dy = self.left[0] - self.right[0], self.left[1] - self.right[1]
        norm = math.hypot(dx, dy) or 1.0
        return self.center[0] + lateral * dx / norm, self.center[1] + lateral * dy / norm


def _fit_line(pts: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Centroid and unit direction of the total-least-squares line through points."""
    centroid = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - centroid, full_matrices=False)
    return centroid, vt[0]


def _walk(
    xy: FloatArray, ok: np.ndarray, start: int, step: int, epsilon: float, wraps: bool
) -> int | None:
    """The last index of a continuous run from ``start`` in direction ``step``, or None when
    the run leaves the scan (a partial scan) or goes all the way round."""
    n = xy.shape[0]
    prev = start
    for k in range(1, n):
        i = start + step * k
        if wraps:
            i %= n
        elif not 0 <= i < n:
            return None
        if not ok[i] or float(np.hypot(*(xy[i] - xy[prev]))) > epsilon:
            return prev
        prev = i
    return None


def _stretch_end(off_line: np.ndarray, start: int, step: int, limit: int) -> int:
    """The last index from ``start`` towards ``limit`` before two points in a row leave the
    line (the ends themselves must lie on it)."""
    i = start
    while i != limit:
        nxt = i + step
        if off_line[nxt] and (nxt == limit or off_line[nxt + step]):
            break
        i = nxt
    while i != start and off_line[i]:
        i -= step
    return i


def detect_machine_front(
    scan: LaserScan,
    tag_visible: bool = True,
    bearing: float = 0.0,
    d_max: float = D_MAX,
    epsilon: float = EPSILON,
    line_tolerance: float = LINE_TOLERANCE,
) -> MachineFront:
    """The machine face hit by the beam towards ``bearing`` (default: straight ahead).

    Raises ``NoMachineFound``, ``NotAMachine`` or ``EdgeNotVisible`` (all
    ``MachineDetectionError``), as Algorithm 1 throws its exceptions.
    """
    ok = scan.valid()
    a = scan.angles()
    r = np.where(ok, scan.ranges, 0.0)
    xy = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    c = scan.index_of(bearing)
    if not ok[c] or scan.ranges[c] > d_max:
        raise NoMachineFound(f"no machine within {d_max:g} m in front")
    if not tag_visible:
        raise NotAMachine("the object in front is no machine (no tag visible)")
    wraps = scan.full_circle
    hi = _walk(xy, ok, c, +1, epsilon, wraps)
    lo = _walk(xy, ok, c, -1, epsilon, wraps)
    if hi is None:
        raise EdgeNotVisible("left edge of the machine is not visible")
    if lo is None:
        raise EdgeNotVisible("right edge of the machine is not visible")
    idx = np.arange(c - ((c - lo) % scan.beams), c + ((hi - c) % scan.beams) + 1)
    if wraps:
        idx %= scan.beams
    pts = xy[idx]
    centre_pos = int(np.nonzero(idx == c)[0][0])
    # Fit the whole run, then trim it to the stretch around the central beam that stays on the
    # line (a single noisy beam does not end it); repeat until the stretch no longer changes.
    first, last = 0, len(pts) - 1
    for _ in range(6):
        centroid, direction = _fit_line(pts[first : last + 1])
        normal = np.array([-direction[1], direction[0]])
        off_line = np.abs((pts - centroid) @ normal) > line_tolerance
        new_first = _stretch_end(off_line, centre_pos, -1, 0)
        new_last = _stretch_end(off_line, centre_pos, +1, len(pts) - 1)
        if (new_first, new_last) == (first, last):
            break
        first, last = new_first, new_last
    face = pts[first : last + 1]
    if face.shape[0] < MIN_FACE_POINTS:
        raise EdgeNotVisible("the face is too short to measure")
    centroid, direction = _fit_line(face)
    normal = np.array([-direction[1], direction[0]])
    if float(normal @ centroid) > 0:  # make the normal point from the face to the robot
        normal = -normal
    # The true corner lies between the last beam on the face and the first one off it: move
    # each edge out by half the beam spacing there.
    s0 = float((face[0] - centroid) @ direction)
    s1 = float((face[-1] - centroid) @ direction)
    lo_step = abs(float((face[1] - face[0]) @ direction)) / 2
    hi_step = abs(float((face[-1] - face[-2]) @ direction)) / 2
    s0 += -lo_step if s0 < s1 else lo_step
    s1 += hi_step if s1 > s0 else -hi_step
    right_end = centroid + s0 * direction
    left_end = centroid + s1 * direction
    centre = (left_end + right_end) / 2
    return MachineFront(
        left=(float(left_end[0]), float(left_end[1])),
        right=(float(right_end[0]), float(right_end[1])),
        center=(float(centre[0]), float(centre[1])),
        normal_yaw=math.atan2(float(normal[1]), float(normal[0])),
        width=float(np.hypot(*(left_end - right_end))),
        points=int(face.shape[0]),
    )
