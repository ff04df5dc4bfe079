"""The vectorised ray caster against a plain per-ray reference written from its documented
geometry: two-sided walls, one-sided machine faces (seen only from the side their outward
normal (dy, -dx) points to), exact circles, a scanner never sees its own body, nothing beyond
range_max; sight lines blocked by what stands strictly between their ends and, with heights,
is taller than the line there."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics_sim.lidar import BeamPattern, Circles, RayCaster, StaticGeometry

Seg = tuple[tuple[float, float], tuple[float, float]]


def ray_segment(ox: float, oy: float, dx: float, dy: float, seg: Seg) -> float | None:
    """Distance along a unit ray to a segment, or None."""
    (ax, ay), (bx, by) = seg
    ex, ey = bx - ax, by - ay
    denom = dx * ey - dy * ex
    if abs(denom) < 1e-15:
        return None
    wx, wy = ax - ox, ay - oy
    t = (wx * ey - wy * ex) / denom
    s = (wx * dy - wy * dx) / denom
    return t if t > 0 and 0 <= s <= 1 else None


def ray_circle(ox: float, oy: float, dx: float, dy: float, c: tuple[float, float], r: float):  # type: ignore[no-untyped-def]
    px, py = c[0] - ox, c[1] - oy
    along = px * dx + py * dy
    d2 = px * px + py * py - along * along
    if d2 > r * r or along <= 0:
        return None
    return along - math.sqrt(r * r - d2)


def reference_scan(
    origin: tuple[float, float],
    heading: float,
    beams: int,
    angle_min: float,
    inc: float,
    walls: list[Seg],
    faces: list[Seg],
    circles: list[tuple[tuple[float, float], float]],
    own: int,
    range_max: float,
) -> list[float]:
    out = []
    for k in range(beams):
        a = heading + angle_min + k * inc
        dx, dy = math.cos(a), math.sin(a)
        hits = [ray_segment(*origin, dx, dy, w) for w in walls]
        for (ax, ay), (bx, by) in faces:
            nx, ny = by - ay, -(bx - ax)  # outward normal
            if dx * nx + dy * ny < 0:  # the ray meets the face from the front
                hits.append(ray_segment(*origin, dx, dy, ((ax, ay), (bx, by))))
        hits += [ray_circle(*origin, dx, dy, c, r) for i, (c, r) in enumerate(circles) if i != own]
        best = min((h for h in hits if h is not None), default=math.inf)
        out.append(best if best <= range_max else math.inf)
    return out


def box(cx: float, cy: float, yaw: float, hx: float, hy: float) -> list[Seg]:
    """A rectangle's faces, counter-clockwise so that (dy, -dx) points outwards."""
    c, s = math.cos(yaw), math.sin(yaw)
    corners = ((hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy))
    pts = [(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners]
    return [(pts[i], pts[(i + 1) % 4]) for i in range(4)]


Disc = tuple[tuple[float, float], float]


def scene(seed: int) -> tuple[list[Seg], list[Seg], list[int], list[Disc]]:
    rng = np.random.default_rng(seed)
    walls: list[Seg] = [((-6, 0), (6, 0)), ((6, 0), (6, 6)), ((6, 6), (-6, 6)), ((-6, 6), (-6, 0))]
    for _ in range(3):
        x, y = rng.uniform(-5, 5, 2)
        a = rng.uniform(0, math.pi)
        walls.append(((x, y), (x + math.cos(a), y + math.sin(a))))
    faces: list[Seg] = []
    owners: list[int] = []
    for m in range(5):
        faces += box(rng.uniform(-5, 5), rng.uniform(0.5, 5.5), rng.uniform(-3, 3), 0.175, 0.35)
        owners += [m] * 4
    for _ in range(4):  # lone faces: seen from behind, they are not there
        x, y = rng.uniform(-5, 5), rng.uniform(0.5, 5.5)
        a = rng.uniform(-math.pi, math.pi)
        faces.append(((x, y), (x + 0.7 * math.cos(a), y + 0.7 * math.sin(a))))
        owners.append(5)
    circles = [((float(rng.uniform(-5, 5)), float(rng.uniform(0.5, 5.5))), 0.23) for _ in range(4)]
    return walls, faces, owners, circles


def caster(walls: list[Seg], faces: list[Seg], owners: list[int]) -> RayCaster:
    return RayCaster(StaticGeometry.build(walls, 0.5, list(zip(faces, owners, strict=True)), 0.92))


def as_circles(circles: list[tuple[tuple[float, float], float]], heights: float = 1.0) -> Circles:
    centers = np.array([c for c, _ in circles], dtype=np.float64).reshape(-1, 2)
    radii = np.array([r for _, r in circles], dtype=np.float64)
    return Circles(centers, radii, np.full(len(circles), heights))


PATTERNS = {
    "full circle": (360, -math.pi, 2 * math.pi / 360),
    "front 270": (541, -0.75 * math.pi, 1.5 * math.pi / 540),
    "narrow across the wrap": (13, 2.9, 0.05),
    "odd full circle": (7, 0.3, 2 * math.pi / 7),
}


@pytest.mark.parametrize("pattern", sorted(PATTERNS))
@pytest.mark.parametrize("seed", range(4))
def test_scan_equals_the_per_ray_reference(pattern: str, seed: int) -> None:
    beams, angle_min, inc = PATTERNS[pattern]
    walls, faces, owners, circles = scene(seed)
    rng = np.random.default_rng(100 + seed)
    # Two scanners are robots of the circle list (they must not see themselves), one is not.
    origins = [circles[0][0], circles[1][0], (float(rng.uniform(-5, 5)), 3.0)]
    own = [0, 1, -1]
    headings = rng.uniform(-math.pi, math.pi, 3)
    range_max = 4.0
    got = caster(walls, faces, owners).scan(
        np.array(origins),
        headings,
        BeamPattern(beams, angle_min, inc),
        as_circles(circles),
        np.array(own),
        range_max,
    )
    assert got.shape == (3, beams)
    for r in range(3):
        expected = reference_scan(
            origins[r], headings[r], beams, angle_min, inc, walls, faces, circles, own[r], range_max
        )
        for k, (g, e) in enumerate(zip(got[r].tolist(), expected, strict=True)):
            assert (math.isinf(g) and math.isinf(e)) or abs(g - e) < 1e-7, (r, k, g, e)


def test_scan_range_limit_and_empty_inputs() -> None:
    walls: list[Seg] = [((2.0, -1.0), (2.0, 1.0))]
    rc = caster(walls, [], [])
    pattern = BeamPattern(4, 0.0, math.pi / 2)
    none = as_circles([])
    for range_max, expected in ((2.5, 2.0), (2.0, 2.0), (1.99, math.inf)):
        ranges = rc.scan(
            np.array([[0.0, 0.0]]), np.array([0.0]), pattern, none, np.array([-1]), range_max
        )
        assert ranges[0, 0] == expected and np.isinf(ranges[0, 1:]).all()
    assert rc.scan(
        np.zeros((0, 2)), np.zeros(0), pattern, none, np.zeros(0, np.int64), 5.0
    ).shape == (0, 4)
    with pytest.raises(ValueError):
        BeamPattern(0, 0.0, 0.1)
    with pytest.raises(ValueError):
        BeamPattern(3, 0.0, 0.0)


def reference_blocked(
    o: tuple[float, float],
    e: tuple[float, float],
    segs: list[Seg],
    heights: list[float],
    owners: list[int],
    circles: list[tuple[tuple[float, float], float]],
    circle_heights: list[float],
    skip_circle: int,
    skip_owner: int | None,
    line: tuple[float, float] | None,
) -> bool:
    ex, ey = e[0] - o[0], e[1] - o[1]

    def line_height(t: float) -> float:
        return -math.inf if line is None else line[0] + (line[1] - line[0]) * t

    for seg, h, owner in zip(segs, heights, owners, strict=True):
        if skip_owner is not None and owner == skip_owner:
            continue
        (ax, ay), (bx, by) = seg
        dx, dy = bx - ax, by - ay
        denom = ex * dy - ey * dx
        if denom == 0:
            continue
        wx, wy = ax - o[0], ay - o[1]
        t = (wx * dy - wy * dx) / denom
        s = (wx * ey - wy * ex) / denom
        if 1e-6 < t < 1 - 1e-6 and 0 <= s <= 1 and h > line_height(t):
            return True
    for i, ((cx, cy), r) in enumerate(circles):
        if i == skip_circle:
            continue
        t = ((cx - o[0]) * ex + (cy - o[1]) * ey) / (ex * ex + ey * ey)
        if not 0 < t < 1:
            continue
        qx, qy = o[0] + t * ex - cx, o[1] + t * ey - cy
        if qx * qx + qy * qy < r * r and circle_heights[i] > line_height(t):
            return True
    return False


@pytest.mark.parametrize("heights", [False, True])
@pytest.mark.parametrize("seed", range(3))
def test_sight_lines_equal_the_reference(seed: int, heights: bool) -> None:
    walls, faces, owners, circles = scene(seed)
    rc = caster(walls, faces, owners)
    segs = walls + faces
    seg_heights = [0.5] * len(walls) + [0.92] * len(faces)
    seg_owners = [-1] * len(walls) + owners
    rng = np.random.default_rng(200 + seed)
    n = 300
    origins = np.column_stack([rng.uniform(-6, 6, n), rng.uniform(0, 6, n)])
    targets = np.column_stack([rng.uniform(-6, 6, n), rng.uniform(0, 6, n)])
    skip_circle = rng.integers(-1, len(circles), n)
    skip_owner = rng.integers(-1, 6, n)
    circle_heights = [0.4, 0.7, 1.0, 1.3]
    h0, ht = rng.uniform(0.0, 1.5, n), rng.uniform(0.0, 1.5, n)
    circ = Circles(
        np.array([c for c, _ in circles]),
        np.array([r for _, r in circles]),
        np.array(circle_heights),
    )
    got = rc.blocked(origins, targets, circ, skip_circle, skip_owner, (h0, ht) if heights else None)
    expected = [
        reference_blocked(
            tuple(origins[q]), tuple(targets[q]), segs, seg_heights, seg_owners, circles,
            circle_heights, int(skip_circle[q]), int(skip_owner[q]),
            (float(h0[q]), float(ht[q])) if heights else None,
        )
        for q in range(n)
    ]  # fmt: skip
    assert got.tolist() == expected
    assert 0.2 * n < sum(expected) < 0.9 * n  # the scene exercises both verdicts
    assert rc.blocked(np.zeros((0, 2)), np.zeros((0, 2)), circ, np.zeros(0, np.int64)).shape == (0,)


def test_a_sight_line_ending_on_a_face_is_not_blocked_by_it() -> None:
    # A tag sits on its machine's face: the line to it ends there (up to rounding, 1e-6 of its
    # length) and is not blocked by the face itself; one micrometre short or long is the same.
    rc = caster([((2.0, -1.0), (2.0, 1.0))], [], [])
    none = as_circles([])
    for end in (2.0, 2.0 + 1e-7, 2.0 - 1e-7):
        line = (np.array([[0.0, 0.0]]), np.array([[end, 0.0]]))
        assert not rc.blocked(*line, none, np.array([-1]))[0], end
        back = (np.array([[end, 0.0]]), np.array([[0.0, 0.0]]))
        assert not rc.blocked(*back, none, np.array([-1]))[0], end
    assert rc.blocked(np.array([[0.0, 0.0]]), np.array([[2.1, 0.0]]), none, np.array([-1]))[0]


def _one_scan(rc: RayCaster, pattern: BeamPattern, circles: Circles, own: int, rmax: float):  # type: ignore[no-untyped-def]
    return rc.scan(np.array([[0.0, 0.0]]), np.array([0.0]), pattern, circles, np.array([own]), rmax)


@pytest.mark.parametrize("pattern", sorted(PATTERNS))
def test_scenes_with_only_circles_or_only_segments(pattern: str) -> None:
    beams, angle_min, inc = PATTERNS[pattern]
    bp = BeamPattern(beams, angle_min, inc)
    discs = [((0.0, 0.0), 0.23), ((1.5, 0.4), 0.23)]  # the scanner's own body, one other robot
    walls: list[Seg] = [((-1.03, -2.01), (2.07, -1.97)), ((-2.02, -1.09), (-1.98, 1.53))]
    for segs, circles, own in (([], discs, 0), ([], discs[1:], -1), (walls, [], -1)):
        got = _one_scan(caster(segs, [], []), bp, as_circles(circles), own, 4.0)
        expected = reference_scan(
            (0.0, 0.0), 0.0, beams, angle_min, inc, segs, [], circles, own, 4.0
        )
        assert np.isfinite(expected).any() or pattern == "narrow across the wrap"
        for g, e in zip(got[0].tolist(), expected, strict=True):
            assert (math.isinf(g) and math.isinf(e)) or abs(g - e) < 1e-7


def test_many_scanners_in_one_call() -> None:
    walls, faces, owners, circles = scene(7)
    rc = caster(walls, faces, owners)
    rng = np.random.default_rng(9)
    origins = np.column_stack([rng.uniform(-5, 5, 12), rng.uniform(0.5, 5.5, 12)])
    headings = rng.uniform(-math.pi, math.pi, 12)
    beams, angle_min, inc = PATTERNS["full circle"]
    pattern = BeamPattern(beams, angle_min, inc)
    # One scanner first, then twelve: the pattern's cached tables must grow.
    rc.scan(origins[:1], headings[:1], pattern, as_circles(circles), np.full(1, -1), 4.0)
    got = rc.scan(origins, headings, pattern, as_circles(circles), np.full(12, -1), 4.0)
    for r in range(12):
        expected = reference_scan(
            tuple(origins[r]), headings[r], beams, angle_min, inc, walls, faces, circles, -1, 4.0
        )
        for g, e in zip(got[r].tolist(), expected, strict=True):
            assert (math.isinf(g) and math.isinf(e)) or abs(g - e) < 1e-7


def test_short_range_sees_a_wall_just_inside_it_and_ranges_can_change() -> None:
    rc = caster([((0.615, -0.1), (0.615, 0.1)), ((3.0, -1.0), (3.0, 1.0))], [], [])
    bp = BeamPattern(1, 0.0, 0.1)  # a single beam along +x
    none = as_circles([])
    assert _one_scan(rc, bp, none, -1, 0.62)[0, 0] == pytest.approx(0.615)
    # The same caster with a longer range, then a shorter one again.
    assert _one_scan(rc, bp, none, -1, 5.0)[0, 0] == pytest.approx(0.615)
    far = caster([((3.5, -1.0), (3.5, 1.0))], [], [])
    assert np.isinf(_one_scan(far, bp, none, -1, 2.0)[0, 0])
    assert _one_scan(far, bp, none, -1, 5.0)[0, 0] == pytest.approx(3.5)
    assert np.isinf(_one_scan(far, bp, none, -1, 2.0)[0, 0])


def test_result_types_and_pattern_limits() -> None:
    rc = caster([((2.0, -1.0), (2.0, 1.0))], [], [])
    none = as_circles([])
    empty = rc.scan(
        np.zeros((0, 2)), np.zeros(0), BeamPattern(3, 0.0, 0.1), none, np.zeros(0, np.int64), 5.0
    )
    assert empty.shape == (0, 3) and empty.dtype == np.float64
    lines = rc.blocked(np.zeros((0, 2)), np.zeros((0, 2)), none, np.zeros(0, np.int64))
    assert lines.shape == (0,) and lines.dtype == np.bool_
    for beams, inc in ((0, 0.1), (3, 0.0), (3, -0.1)):
        with pytest.raises(
            ValueError, match=r"^a lidar needs at least one beam and a positive increment$"
        ):
            BeamPattern(beams, 0.0, inc)


def test_short_sight_lines_past_a_robot() -> None:
    # Lines shorter than a metre: a robot between the ends blocks, one beyond them does not.
    disc = Circles(np.array([[0.3, 0.05]]), np.array([0.1]), np.array([1.0]))
    rc = caster([], [], [])
    origins = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    targets = np.array([[0.6, 0.0], [0.15, 0.0], [0.3, 0.4]])
    assert rc.blocked(origins, targets, disc, np.full(3, -1)).tolist() == [True, False, False]
