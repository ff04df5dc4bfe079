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
    """Per-segment constants of the scan, computed once per static geometry."""

    def __init__(self, st: StaticGeometry) -> None:
        self.dx = st.b[:, 0] - st.a[:, 0]
        self.dy = st.b[:, 1] - st.a[:, 1]
        self.len2 = self.dx * self.dx + self.dy * self.dy
        self.inv_len2 = 1.0 / np.maximum(self.len2, 1e-12)
        self.length = np.sqrt(self.len2)
        self.angle = np.arctan2(self.dy, self.dx)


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
        k = np.arange(beams, dtype=np.float64)
        self.cos = np.cos(angle_min + k * increment)
        self.sin = np.sin(angle_min + k * increment)


def _beam_ranges(
    lo: FloatArray, span: FloatArray, pattern: BeamPattern
) -> tuple[IntArray, IntArray, IntArray]:
    """Beam index intervals [k0, k1] covered by angular intervals [lo, lo + span] measured from
    the first beam (lo in [0, 2 pi)). Returns (source index, k0, count) per interval, splitting
    intervals that wrap past 2 pi."""
    inc = pattern.increment
    hi = lo + span
    src = np.arange(lo.shape[0], dtype=np.int64)
    wrap = hi >= _TWO_PI
    # First part: [lo, min(hi, 2 pi)); second part for wrapping intervals: [0, hi - 2 pi].
    hi1 = np.where(wrap, _TWO_PI - 1e-12, hi)
    k0 = np.ceil(lo / inc).astype(np.int64)
    k1 = np.floor(hi1 / inc).astype(np.int64)
    if np.any(wrap):
        w = np.nonzero(wrap)[0]
        src = np.concatenate([src, w])
        k0 = np.concatenate([k0, np.zeros(w.shape[0], dtype=np.int64)])
        k1 = np.concatenate([k1, np.floor((hi[w] - _TWO_PI) / inc).astype(np.int64)])
    k1 = np.minimum(k1, pattern.beams - 1)
    count = np.maximum(k1 - k0 + 1, 0)
    return src, k0, count


def _expand(count: IntArray) -> tuple[IntArray, IntArray]:
    """For intervals with ``count`` members: the interval index and the offset of each member."""
    total = int(count.sum())
    which = np.repeat(np.arange(count.shape[0], dtype=np.int64), count)
    starts = np.cumsum(count) - count
    offset = np.arange(total, dtype=np.int64) - starts[which]
    return which, offset


class RayCaster:
    """Casts scans and line-of-sight queries against static segments and circles."""

    def __init__(self, static: StaticGeometry) -> None:
        self.static = static
        self._seg = _SegmentCache(static)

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
        out = np.full(n_scan * beams, np.inf)
        if n_scan == 0:
            return out.reshape(0, beams)
        base = headings + pattern.angle_min  # world angle of beam 0
        flat_parts: list[IntArray] = []
        dist_parts: list[FloatArray] = []
        self._scan_segments(origins, base, pattern, range_max, flat_parts, dist_parts)
        self._scan_circles(
            origins, base, pattern, circles, circle_of_scanner, flat_parts, dist_parts
        )
        if flat_parts:
            flat = np.concatenate(flat_parts)
            dist = np.concatenate(dist_parts)
            np.minimum.at(out, flat, dist)
        out[out > range_max] = np.inf
        return out.reshape(n_scan, beams)

    def _scan_segments(
        self,
        origins: FloatArray,
        base: FloatArray,
        pattern: BeamPattern,
        range_max: float,
        flat_parts: list[IntArray],
        dist_parts: list[FloatArray],
    ) -> None:
        st = self.static
        if st.a.shape[0] == 0:
            return
        # Pairs (scanner, segment) as (R, N) arrays.
        ax = st.a[None, :, 0] - origins[:, None, 0]
        ay = st.a[None, :, 1] - origins[:, None, 1]
        bx = st.b[None, :, 0] - origins[:, None, 0]
        by = st.b[None, :, 1] - origins[:, None, 1]
        sc = self._seg
        dx, dy = sc.dx, sc.dy
        cross_ad = ax * dy - ay * dx  # < 0: the scanner is on the outward-normal side
        visible = ~st.one_sided[None, :] | (cross_ad < 0.0)
        # Cull segments entirely beyond range (closest point further away).
        t = np.clip(-(ax * dx + ay * dy) * sc.inv_len2, 0.0, 1.0)
        cx, cy = ax + t * dx, ay + t * dy
        visible &= (cx * cx + cy * cy) <= range_max * range_max
        ta = np.arctan2(ay, ax) - base[:, None]
        tb = np.arctan2(by, bx) - base[:, None]
        delta = (tb - ta + math.pi) % _TWO_PI - math.pi
        lo = np.where(delta >= 0, ta, tb) % _TWO_PI
        span = np.abs(delta)
        visible &= span > 1e-12
        scan_idx, seg_idx = np.nonzero(visible)
        if scan_idx.shape[0] == 0:
            return
        src, k0, count = _beam_ranges(lo[scan_idx, seg_idx], span[scan_idx, seg_idx], pattern)
        # Per interval: along beam theta the hit distance is cross(a, d) / (|d| sin(phi - theta))
        # with phi the segment's direction, both relative to the first beam of the interval.
        r = scan_idx[src]
        s = seg_idx[src]
        num = cross_ad[r, s]
        length = sc.length[s]
        phi = sc.angle[s] - base[r] - k0 * pattern.increment
        which, offset = _expand(count)
        ang = phi[which] - offset * pattern.increment
        with np.errstate(divide="ignore", invalid="ignore"):
            dist = num[which] / (length[which] * np.sin(ang))
        ok = dist > 0.0
        flat = (r * pattern.beams + k0)[which] + offset
        flat_parts.append(flat[ok])
        dist_parts.append(dist[ok])

    def _scan_circles(
        self,
        origins: FloatArray,
        base: FloatArray,
        pattern: BeamPattern,
        circles: Circles,
        circle_of_scanner: IntArray,
        flat_parts: list[IntArray],
        dist_parts: list[FloatArray],
    ) -> None:
        m = circles.centers.shape[0]
        if m == 0:
            return
        cx = circles.centers[None, :, 0] - origins[:, None, 0]
        cy = circles.centers[None, :, 1] - origins[:, None, 1]
        rho = np.hypot(cx, cy)
        rad = circles.radii[None, :]
        own = circle_of_scanner[:, None] == np.arange(m)[None, :]
        visible = (~own) & (rho > rad)
        scan_idx, circ_idx = np.nonzero(visible)
        if scan_idx.shape[0] == 0:
            return
        rho_v = rho[scan_idx, circ_idx]
        half = np.arcsin(np.minimum(rad[0, circ_idx] / rho_v, 1.0))
        centre = np.arctan2(cy[scan_idx, circ_idx], cx[scan_idx, circ_idx]) - base[scan_idx]
        lo = (centre - half) % _TWO_PI
        src, k0, count = _beam_ranges(lo, 2 * half, pattern)
        r = scan_idx[src]
        rho_i = rho_v[src]
        rad2 = circles.radii[circ_idx[src]] ** 2
        # Angle between the beam and the direction to the centre, from the interval's first beam.
        alpha = centre[src] - k0 * pattern.increment
        which, offset = _expand(count)
        ang = alpha[which] - offset * pattern.increment
        rw = rho_i[which]
        proj = rw * np.cos(ang)
        disc = rad2[which] - (rw * np.sin(ang)) ** 2
        ok = (disc >= 0.0) & (proj > 0.0)
        dist = proj[ok] - np.sqrt(disc[ok])
        flat = (r * pattern.beams + k0)[which] + offset
        flat_parts.append(flat[ok])
        dist_parts.append(dist)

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
            wx = st.a[None, :, 0] - ox
            wy = st.a[None, :, 1] - oy
            dx = (st.b[:, 0] - st.a[:, 0])[None, :]
            dy = (st.b[:, 1] - st.a[:, 1])[None, :]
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
