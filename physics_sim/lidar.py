"""Vectorised ray casting for the lidar and for line-of-sight checks.

One pymunk query per beam is far too slow (CONVENTIONS.md: about 15x real time for six robots
on lidar alone), and intersecting every beam with every segment wastes most of the work. Here
each (scanner, segment) pair first computes the interval of beam indices the segment subtends;
only those (scanner, segment, beam) triples are intersected, and a scatter-minimum merges them.
Machines are one-sided rectangles (back faces culled), walls two-sided segments, robots exact
circles. Everything is numpy on cached arrays; the static cache is rebuilt only when a machine
moves.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from physics_sim.geometry import Segment

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]
_TWO_PI = 2 * math.pi


@dataclass(frozen=True, slots=True)
class StaticGeometry:
    """Segments the rays hit: ``a``/``b`` endpoints (N, 2), ``one_sided`` (N,) for faces whose
    outward normal is (dy, -dx) of a->b and which are invisible from behind, ``height`` (N,)
    for 3-D occlusion tests, ``owner`` (N,) the machine index or -1 for walls."""

    a: FloatArray
    b: FloatArray
    one_sided: BoolArray
    height: FloatArray
    owner: IntArray

    @staticmethod
    def build(
        walls: Sequence[Segment],
        wall_height: float,
        faces: Sequence[tuple[Segment, int]],
        face_height: float,
    ) -> StaticGeometry:
        segs = [s for s in walls] + [s for s, _ in faces]
        n_walls = len(walls)
        a = np.array([s[0] for s in segs], dtype=np.float64).reshape(-1, 2)
        b = np.array([s[1] for s in segs], dtype=np.float64).reshape(-1, 2)
        one_sided = np.zeros(len(segs), dtype=np.bool_)
        one_sided[n_walls:] = True
        height = np.full(len(segs), wall_height)
        height[n_walls:] = face_height
        owner = np.full(len(segs), -1, dtype=np.int64)
        owner[n_walls:] = [m for _, m in faces]
        return StaticGeometry(a, b, one_sided, height, owner)


class _SegmentCache:
    """Per-segment constants of the scan, computed once per static geometry, as (N,) rows."""

    def __init__(self, st: StaticGeometry) -> None:
        self.ax = st.a[:, 0].copy()
        self.ay = st.a[:, 1].copy()
        self.bx = st.b[:, 0].copy()
        self.by = st.b[:, 1].copy()
        self.dx = self.bx - self.ax
        self.dy = self.by - self.ay
        length = np.hypot(self.dx, self.dy)
        self.inv_length = 1.0 / np.maximum(length, 1e-12)
        self.angle = np.arctan2(self.dy, self.dx)
        self.two_sided = ~st.one_sided
        # Bounding circles for the range cull: centre and (range + half length) squared.
        self.mx = 0.5 * (self.ax + self.bx)
        self.my = 0.5 * (self.ay + self.by)
        self.half = 0.5 * length
        self.reach2: tuple[float, FloatArray] | None = None

    def reach(self, range_max: float) -> FloatArray:
        if self.reach2 is None or self.reach2[0] != range_max:
            self.reach2 = (range_max, (range_max + self.half) ** 2)
        return self.reach2[1]


@dataclass(frozen=True, slots=True)
class Circles:
    """Round obstacles (robots): centres (M, 2), radii (M,), heights (M,)."""

    centers: FloatArray
    radii: FloatArray
    heights: FloatArray


class BeamPattern:
    """Beam directions of a scanner model, relative to its heading."""

    def __init__(self, beams: int, angle_min: float, increment: float) -> None:
        if beams < 1 or increment <= 0:
            raise ValueError("a lidar needs at least one beam and a positive increment")
        self.beams = beams
        self.angle_min = angle_min
        self.increment = increment
        # A full circle wraps: beam B would coincide with beam 0.
        self.wraps = beams * increment >= _TWO_PI - 1e-9
        # Columns of the scatter buffer: a wrapping interval runs on past beam B - 1 into a
        # second copy of the circle that is folded back afterwards (no modulo per sample).
        self.columns = 2 * beams if self.wraps else beams
        self._rotations = (np.empty(0), np.empty(0))

    def rotations(self, scanners: int) -> tuple[FloatArray, FloatArray]:
        """cos and sin of k * increment for each column k of the scatter buffer, repeated
        for ``scanners`` rows and flattened, so that a sample's buffer index selects them."""
        size = scanners * self.columns
        if self._rotations[0].shape[0] < size:
            k = np.arange(self.columns, dtype=np.float64) * self.increment
            rows = max(scanners, 8)
            self._rotations = (np.tile(np.cos(k), rows), np.tile(np.sin(k), rows))
        return self._rotations


def _beam_ranges(
    lo: FloatArray, span: FloatArray, pattern: BeamPattern
) -> tuple[IntArray | None, FloatArray, IntArray]:
    """Beam index intervals [k0, k0 + count) covered by angular intervals [lo, lo + span]
    measured from the first beam (lo in [0, 2 pi), span < pi). Returns (source index or None
    for the identity, k0, count). A full-circle pattern lets an interval run past the last
    beam (see ``BeamPattern.columns``); a partial one splits intervals that wrap past 2 pi."""
    inc = pattern.increment
    hi = lo + span
    if pattern.wraps:
        k0 = np.ceil(lo / inc)
        count = (np.floor(hi / inc) - k0).astype(np.int64) + 1
        return None, k0, count
    src = np.arange(lo.shape[0], dtype=np.int64)
    wrap = hi >= _TWO_PI
    # First part: [lo, min(hi, 2 pi)); second part for wrapping intervals: [0, hi - 2 pi].
    hi1 = np.where(wrap, _TWO_PI - 1e-12, hi)
    k0 = np.ceil(lo / inc)
    k1 = np.floor(hi1 / inc)
    if np.any(wrap):
        w = np.nonzero(wrap)[0]
        src = np.concatenate([src, w])
        k0 = np.concatenate([k0, np.zeros(w.shape[0])])
        k1 = np.concatenate([k1, np.floor((hi[w] - _TWO_PI) / inc)])
    k1 = np.minimum(k1, pattern.beams - 1)
    count = np.maximum(k1 - k0 + 1, 0).astype(np.int64)
    return src, k0, count


class _Pairs:
    """Scanner-obstacle pairs of one kind that a scan must sample: scanner ``r``, angular
    interval [lo, lo + span] from beam 0, the obstacle's angle ``ang`` from beam 0 with a
    weight ``w`` (1 for segments, the distance for circles), and ``q`` (segments: the line's
    signed distance; circles: radius squared)."""

    __slots__ = ("ang", "lo", "q", "r", "span", "w")

    def __init__(
        self,
        r: IntArray,
        lo: FloatArray,
        span: FloatArray,
        ang: FloatArray,
        w: FloatArray | float,
        q: FloatArray,
    ) -> None:
        self.r, self.lo, self.span, self.ang, self.w, self.q = r, lo, span, ang, w, q


class RayCaster:
    """Casts scans and line-of-sight queries against static segments and circles.

    A scan costs a fixed few dozen numpy calls on small arrays (pairs of scanner and obstacle,
    then a few thousand beam samples), so all scanners that fire in one step share one call;
    the per-call overhead, not the arithmetic, is what the code economises. A sample's angle
    to its obstacle is the pair's angle rotated by k increments, taken from a table, so no
    sample needs a sine.
    """

    def __init__(self, static: StaticGeometry) -> None:
        self.static = static
        self._seg = _SegmentCache(static)
        self._arange = np.arange(0, dtype=np.int64)

    def _ramp(self, total: int) -> IntArray:
        """0, 1, ..., total - 1 (a view of a cached array)."""
        if self._arange.shape[0] < total:
            self._arange = np.arange(max(total, 2 * self._arange.shape[0], 4096), dtype=np.int64)
        return self._arange[:total]

    def scan(
        self,
        origins: FloatArray,
        headings: FloatArray,
        pattern: BeamPattern,
        circles: Circles,
        circle_of_scanner: IntArray,
        range_max: float,
    ) -> FloatArray:
        """True ranges (R, B) for R scanners; +inf where nothing is within ``range_max``.

        ``circle_of_scanner[r]`` is the circle index of scanner r's own body (or -1); a scanner
        never sees itself.
        """
        n_scan = origins.shape[0]
        beams = pattern.beams
        if n_scan == 0:
            return np.full((0, beams), np.inf)
        cols = pattern.columns
        out = np.full(n_scan * cols, np.inf)
        base = headings + pattern.angle_min  # world angle of beam 0
        ox = origins[:, 0:1]
        oy = origins[:, 1:2]
        seg = self._segment_pairs(ox, oy, base, range_max)
        circ = self._circle_pairs(ox, oy, base, circles, circle_of_scanner)
        if seg is not None or circ is not None:
            self._sample(seg, circ, pattern, n_scan, out)
        grid = out.reshape(n_scan, cols)
        if cols != beams:
            grid = np.minimum(grid[:, :beams], grid[:, beams:])
        grid[grid > range_max] = np.inf
        return grid

    def _sample(
        self,
        seg: _Pairs | None,
        circ: _Pairs | None,
        pattern: BeamPattern,
        n_scan: int,
        out: FloatArray,
    ) -> None:
        """One sample per (pair, beam in its interval); scatter the minimum into ``out``."""
        kinds = [p for p in (seg, circ) if p is not None]
        if len(kinds) == 1:
            p = kinds[0]
            r, lo, span, ang, q = p.r, p.lo, p.span, p.ang, p.q
            w: FloatArray | float = p.w
        else:
            r = np.concatenate([p.r for p in kinds])
            lo = np.concatenate([p.lo for p in kinds])
            span = np.concatenate([p.span for p in kinds])
            ang = np.concatenate([p.ang for p in kinds])
            q = np.concatenate([p.q for p in kinds])
            w = np.concatenate([np.broadcast_to(p.w, p.r.shape) for p in kinds])
        n_seg = seg.r.shape[0] if seg is not None else 0
        src, k0, count = _beam_ranges(lo, span, pattern)
        if src is not None:
            # Split intervals: keep segment intervals first.
            order = np.argsort(src >= n_seg, kind="stable")
            src, k0, count = src[order], k0[order], count[order]
            n_seg = int(np.count_nonzero(src < n_seg))
            r, ang, q = r[src], ang[src], q[src]
            w = w[src] if isinstance(w, np.ndarray) else w
        cs = np.cumsum(count)
        total = int(cs[-1]) if cs.shape[0] else 0
        if total == 0:
            return
        n_int = count.shape[0]
        ramp = self._ramp(max(total, n_int))
        which = np.repeat(ramp[:n_int], count)
        ramp = ramp[:total]
        # Sample i of interval m is beam k0[m] + i - start[m]: its index into ``out``.
        flat = (r * pattern.columns + k0.astype(np.int64) - (cs - count)).take(which) + ramp
        rot_cos, rot_sin = pattern.rotations(n_scan)
        ck = rot_cos.take(flat)
        sk = rot_sin.take(flat)
        sin_a = np.sin(ang)
        cos_a = np.cos(ang)
        if isinstance(w, np.ndarray):
            sin_a *= w
            cos_a *= w
        ps = sin_a.take(which)
        pc = cos_a.take(which)
        pq = q.take(which)
        # sin(ang - k inc): across the beam (times the distance for circles).
        across = ps * ck - pc * sk
        dist = np.empty(total)
        n_seg_samples = int(cs[n_seg - 1]) if n_seg else 0
        if n_seg_samples:
            d = dist[:n_seg_samples]
            np.divide(pq[:n_seg_samples], across[:n_seg_samples], out=d)
            # Only a scanner on the segment's own line could give a non-positive distance.
            d[d <= 0.0] = np.inf
        if n_seg_samples < total:
            c = slice(n_seg_samples, total)
            a = across[c]
            along = pc[c] * ck[c] + ps[c] * sk[c]
            # A beam that only grazes the circle (rounding at the tangent) touches it.
            dist[c] = along - np.sqrt(np.maximum(pq[c] - a * a, 0.0))
        np.minimum.at(out, flat, dist)

    def _segment_pairs(
        self, ox: FloatArray, oy: FloatArray, base: FloatArray, range_max: float
    ) -> _Pairs | None:
        sc = self._seg
        n_seg = sc.ax.shape[0]
        if n_seg == 0:
            return None
        # Pairs (scanner, segment) as (R, N) arrays.
        ax = sc.ax - ox
        ay = sc.ay - oy
        cross = ax * sc.dy - ay * sc.dx  # < 0: the scanner is on the outward-normal side
        ccw = cross > 0.0  # seen from the scanner, b lies counter-clockwise of a
        visible = (cross < 0.0) | (ccw & sc.two_sided)
        # Cull segments whose bounding circle lies beyond range.
        mx = sc.mx - ox
        my = sc.my - oy
        visible &= mx * mx + my * my <= sc.reach(range_max)
        idx = np.flatnonzero(visible)
        if idx.shape[0] == 0:
            return None
        r, s = np.divmod(idx, n_seg)
        ox_r = ox.ravel()[r]
        oy_r = oy.ravel()[r]
        ta = np.arctan2(ay.ravel()[idx], ax.ravel()[idx])
        tb = np.arctan2(sc.by[s] - oy_r, sc.bx[s] - ox_r)
        ccw_v = ccw.ravel()[idx]
        first = np.where(ccw_v, ta, tb)  # the interval sweeps counter-clockwise from here
        span = np.where(ccw_v, tb, ta) - first
        span %= _TWO_PI
        base_r = base[r]
        lo = first - base_r
        lo %= _TWO_PI
        # Along beam theta the hit distance is cross(a, d) / (|d| sin(phi - theta)), with phi
        # the segment's direction.
        height = cross.ravel()[idx] * sc.inv_length[s]
        return _Pairs(r, lo, span, sc.angle[s] - base_r, 1.0, height)

    def _circle_pairs(
        self,
        ox: FloatArray,
        oy: FloatArray,
        base: FloatArray,
        circles: Circles,
        circle_of_scanner: IntArray,
    ) -> _Pairs | None:
        m = circles.centers.shape[0]
        if m == 0:
            return None
        cx = circles.centers[:, 0] - ox
        cy = circles.centers[:, 1] - oy
        rho = np.hypot(cx, cy)
        visible = rho > circles.radii
        visible &= circle_of_scanner[:, None] != self._ramp(m)
        idx = np.flatnonzero(visible)
        if idx.shape[0] == 0:
            return None
        r, c = np.divmod(idx, m)
        rho_v = rho.ravel()[idx]
        rad = circles.radii[c]
        half = np.arcsin(rad / rho_v)
        centre = np.arctan2(cy.ravel()[idx], cx.ravel()[idx]) - base[r]
        lo = centre - half
        lo %= _TWO_PI
        return _Pairs(r, lo, 2 * half, centre, rho_v, rad * rad)

    def blocked(
        self,
        origins: FloatArray,
        targets: FloatArray,
        circles: Circles,
        skip_circle: IntArray,
        skip_owner: IntArray | None = None,
        ray_heights: tuple[FloatArray, FloatArray] | None = None,
    ) -> BoolArray:
        """For each sight line origins[q] -> targets[q] (Q, 2): does anything lie on it?

        ``skip_circle[q]`` is the viewer's own body (or -1); ``skip_owner[q]`` excludes the
        faces of one machine (the one carrying the target). With ``ray_heights = (h_origin,
        h_target)`` (Q,) each the line rises linearly and an obstacle blocks only where it is
        taller than the line there.
        """
        q = targets.shape[0]
        if q == 0:
            return np.zeros(0, dtype=np.bool_)
        ox = origins[:, 0:1]
        oy = origins[:, 1:2]
        ex = targets[:, 0:1] - ox
        ey = targets[:, 1:2] - oy
        st = self.static
        result = np.zeros(q, dtype=np.bool_)
        if st.a.shape[0]:
            sc = self._seg
            wx = sc.ax - ox
            wy = sc.ay - oy
            dx = sc.dx
            dy = sc.dy
            denom = ex * dy - ey * dx
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (wx * dy - wy * dx) / denom  # along the sight line, 0..1
                s = (wx * ey - wy * ex) / denom  # along the segment
            hit = (t > 1e-6) & (t < 1.0 - 1e-6) & (s >= 0.0) & (s <= 1.0)
            if skip_owner is not None:
                hit &= st.owner[None, :] != skip_owner[:, None]
            if ray_heights is not None:
                h0, ht = ray_heights
                line_h = h0[:, None] + (ht - h0)[:, None] * t
                hit &= st.height[None, :] > line_h
            result |= hit.any(axis=1)
        m = circles.centers.shape[0]
        if m:
            px = circles.centers[None, :, 0] - ox
            py = circles.centers[None, :, 1] - oy
            len2 = np.maximum(ex * ex + ey * ey, 1e-12)
            t = np.clip((px * ex + py * ey) / len2, 0.0, 1.0)
            qx = ex * t - px
            qy = ey * t - py
            hit = (qx * qx + qy * qy) < circles.radii[None, :] ** 2
            hit &= (t > 0.0) & (t < 1.0)
            hit &= skip_circle[:, None] != np.arange(m)[None, :]
            if ray_heights is not None:
                h0, ht = ray_heights
                line_h = h0[:, None] + (ht - h0)[:, None] * t
                hit &= circles.heights[None, :] > line_h
            result |= hit.any(axis=1)
        return result
