"""Compiled collision geometry: link frames from the packed chain, signed distances between
capsules (a sphere is a capsule whose two end points coincide) and between a capsule and a box or
a half-space, and the penetration penalty the objective adds.

Every robot shape is a capsule in the frame of the link it moves with: frame k (0 <= k < n) is the
frame after joint k's motion, pre[0] M_0(q_0) ... pre[k] M_k(q_k) (see fk.py); shapes fixed to the
base are stored in the world frame already (link -1). Shapes are sorted by link; ``start`` (n + 2,)
holds where each link's shapes begin (entry k + 1 for link k).

The segment-segment distance is Ericson's closest-point algorithm (Real-Time Collision Detection,
5.1.9), hand-written because it must run allocation-free inside the solvers' loops (coal and
Pinocchio give the same distances, tests/test_collision.py, but cost a Python call per pair). The
segment-box distance is exact in closed form (see _segment_box): the minimum of the convex signed
distance along the segment.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np
from numba import types
from numba.extending import intrinsic, overload

from .fk import PRISMATIC, affine_of, affine_product, joint_motion



class Collision(NamedTuple):
    """The collision terms of one problem (beekin.problem builds it).

    link (m,) int64: each robot capsule's link (-1 base, k for the frame after joint k), sorted;
    start (n + 2,) int64: capsules of link k are start[k + 1]:start[k + 2];
    local (m, 7) [m]: end points a, b and radius of each capsule in its link's frame (world for -1);
    pairs (p, 2) int64: the robot capsule pairs checked for self-collision;
    obstacles (o, 7) [m]: world capsules and spheres (a, b, radius);
    boxes (nb, 15): centre (3) [m], rotation (9, row-major, box -> world), half extents (3) [m];
    planes (np, 4): unit normal (3) and offset [m]; the solid side is normal . x < offset;
    margin [m]: clearance required; weight [-]: penalty per metre of clearance missing.
    """

    link: np.ndarray
    start: np.ndarray
    local: np.ndarray
    pairs: np.ndarray
    obstacles: np.ndarray
    boxes: np.ndarray
    planes: np.ndarray
    margin: float
    weight: float


@intrinsic
def _stack_doubles(typingctx, count):
    """A pointer to `count` float64 on the calling function's stack, freed when it returns (LLVM
    brackets an inlined copy with stacksave / stackrestore). Why: penetration is evaluated inside
    the population loops compiled without reference counting (_nrt=False), where no array may be
    created, and an allocation per evaluation would cost time anyway."""
    def codegen(context, builder, signature, args):
        return builder.alloca(context.get_value_type(types.float64), size=args[0])
    return types.CPointer(types.float64)(types.intp), codegen


def _put(out, i, c, value):
    """out[i, c] = value for an (m, 6) array, out[6 i + c] for a _stack_doubles pointer (compiled use only)."""
    raise NotImplementedError("_put is only callable from compiled code")


@overload(_put, inline="always")
def _put_impl(out, i, c, value):
    if isinstance(out, types.CPointer):
        def put_pointer(out, i, c, value):
            out[6 * i + c] = value
        return put_pointer

    def put_array(out, i, c, value):
        out[i, c] = value
    return put_array


@nb.njit(cache=True, nogil=True)
def world_capsules(col, pre, joint_types, q, out):
    """out (m, 6) [m]: the world end points a, b of every robot capsule at joint vector q (n,)."""
    _place(col, pre, joint_types, q, out, _NO_AXES, False)


_NO_AXES = np.zeros((0, 6))


@nb.njit(cache=True, nogil=True)
def world_capsules_and_axes(col, pre, joint_types, q, out, axes):
    """world_capsules, and axes (n, 6): each joint's world axis z_k (unit) and a point o_k on it [m]
    (rows past the last link with shapes are left as they were)."""
    _place(col, pre, joint_types, q, out, axes, True)


@nb.njit(cache=True, nogil=True, inline="always")
def _place(col, pre, joint_types, q, out, axes, with_axes):
    local = col.local
    start = col.start
    for i in range(start[0], start[1]):
        for c in range(6):
            _put(out, i, c, local[i, c])
    n = q.shape[0]
    last = n
    while last > 0 and start[last] == start[last + 1]:
        last -= 1  # links past the last one with shapes need no frame
    a = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)  # the world frame
    for k in range(last):
        b = affine_product(a, affine_of(pre, k))  # frame k before its joint's motion (fk.py)
        if with_axes:  # the joint moves about (or along) the z axis of this frame, through its origin
            axes[k, 0] = b[2]
            axes[k, 1] = b[6]
            axes[k, 2] = b[10]
            axes[k, 3] = b[3]
            axes[k, 4] = b[7]
            axes[k, 5] = b[11]
        a = joint_motion(b, joint_types[k], q[k])
        a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23 = a
        for i in range(start[k + 1], start[k + 2]):
            for e in range(2):
                x = local[i, 3 * e]
                y = local[i, 3 * e + 1]
                z = local[i, 3 * e + 2]
                _put(out, i, 3 * e, a00 * x + a01 * y + a02 * z + a03)
                _put(out, i, 3 * e + 1, a10 * x + a11 * y + a12 * z + a13)
                _put(out, i, 3 * e + 2, a20 * x + a21 * y + a22 * z + a23)


@nb.njit(cache=True, nogil=True, inline="always")
def _clamp01(x):
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@nb.njit(cache=True, nogil=True, inline="always")
def _segment_params(p1x, p1y, p1z, q1x, q1y, q1z, p2x, p2y, p2z, q2x, q2y, q2z):
    """(s, t) in [0, 1]: the closest points p1 + s (q1 - p1) and p2 + t (q2 - p2) of two segments."""
    d1x = q1x - p1x
    d1y = q1y - p1y
    d1z = q1z - p1z
    d2x = q2x - p2x
    d2y = q2y - p2y
    d2z = q2z - p2z
    rx = p1x - p2x
    ry = p1y - p2y
    rz = p1z - p2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-18
    if a <= eps and e <= eps:
        s = 0.0
        t = 0.0
    elif a <= eps:
        s = 0.0
        t = _clamp01(f / e)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= eps:
            t = 0.0
            s = _clamp01(-c / a)
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            denom = a * e - b * b
            s = _clamp01((b * f - c * e) / denom) if denom > 1e-18 * a * e else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = _clamp01(-c / a)
            elif t > 1.0:
                t = 1.0
                s = _clamp01((b - c) / a)
    return s, t


@nb.njit(cache=True, nogil=True, inline="always")
def segment_distance(p1x, p1y, p1z, q1x, q1y, q1z, p2x, p2y, p2z, q2x, q2y, q2z):
    """Distance [m] between segments p1-q1 and p2-q2 (points may coincide: spheres)."""
    s, t = _segment_params(p1x, p1y, p1z, q1x, q1y, q1z, p2x, p2y, p2z, q2x, q2y, q2z)
    dx = p1x + (q1x - p1x) * s - p2x - (q2x - p2x) * t
    dy = p1y + (q1y - p1y) * s - p2y - (q2y - p2y) * t
    dz = p1z + (q1z - p1z) * s - p2z - (q2z - p2z) * t
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@nb.njit(cache=True, nogil=True, inline="always")
def _box_point(x, y, z, hx, hy, hz):
    """Signed distance [m] of point (x, y, z), in the box frame, to the box of half extents h."""
    ex = abs(x) - hx
    ey = abs(y) - hy
    ez = abs(z) - hz
    ox = max(ex, 0.0)
    oy = max(ey, 0.0)
    oz = max(ez, 0.0)
    outside = math.sqrt(ox * ox + oy * oy + oz * oz)
    return outside + min(max(ex, max(ey, ez)), 0.0)


@nb.njit(cache=True, nogil=True, inline="always")
def _slope(ux, uy, uz, vx, vy, vz, hx, hy, hz, t):
    """Derivative in t of the squared outside distance sum_a max(|u_a + v_a t| - h_a, 0)^2 (/ 2)."""
    g = 0.0
    x = ux + vx * t
    if x > hx:
        g += vx * (x - hx)
    elif x < -hx:
        g += vx * (x + hx)
    x = uy + vy * t
    if x > hy:
        g += vy * (x - hy)
    elif x < -hy:
        g += vy * (x + hy)
    x = uz + vz * t
    if x > hz:
        g += vz * (x - hz)
    elif x < -hz:
        g += vz * (x + hz)
    return g


@nb.njit(cache=True, nogil=True, inline="always")
def _bracket(u, v, h, ux, uy, uz, vx, vy, vz, hx, hy, hz, lo, glo, hi, ghi):
    """Narrow [lo, hi] (slopes glo <= 0 < ghi) with the two breakpoints u + v t = +-h of one axis."""
    if v != 0.0:
        for side in (h, -h):
            t = (side - u) / v
            if lo < t < hi:
                g = _slope(ux, uy, uz, vx, vy, vz, hx, hy, hz, t)
                if g <= 0.0:
                    lo = t
                    glo = g
                else:
                    hi = t
                    ghi = g
    return lo, glo, hi, ghi


@nb.njit(cache=True, nogil=True, inline="always")
def _deepest(ux, uy, uz, vx, vy, vz, hx, hy, hz):
    """(min over t in [0, 1] of max_a |u_a + v_a t| - h_a, its t): the convex piecewise-linear
    function's minimum lies at an end or where two of its six lines cross (15 candidates)."""
    best = max(abs(ux) - hx, max(abs(uy) - hy, abs(uz) - hz))
    best_t = 0.0
    f1 = max(abs(ux + vx) - hx, max(abs(uy + vy) - hy, abs(uz + vz) - hz))
    if f1 < best:
        best = f1
        best_t = 1.0
    for c in range(15):
        # lines s_a (u_a + v_a t) - h_a; candidate c crosses line (a, sa) with (b, sb)
        if c < 3:  # the kink of |x_a| (both signs of one axis)
            a = c
            b = c
            sa = 1.0
            sb = -1.0
        else:
            k = c - 3
            pair = k // 4
            a = 0 if pair < 2 else 1
            b = 1 if pair == 0 else 2
            sa = 1.0 if (k & 1) == 0 else -1.0
            sb = 1.0 if (k & 2) == 0 else -1.0
        ua = ux if a == 0 else (uy if a == 1 else uz)
        va = vx if a == 0 else (vy if a == 1 else vz)
        ha = hx if a == 0 else (hy if a == 1 else hz)
        ub = ux if b == 0 else (uy if b == 1 else uz)
        vb = vx if b == 0 else (vy if b == 1 else vz)
        hb = hx if b == 0 else (hy if b == 1 else hz)
        den = sa * va - sb * vb
        if den == 0.0:
            continue
        t = (sb * ub - hb - sa * ua + ha) / den
        if 0.0 < t < 1.0:
            f = max(abs(ux + vx * t) - hx, max(abs(uy + vy * t) - hy, abs(uz + vz * t) - hz))
            if f < best:
                best = f
                best_t = t
    return best, best_t


@nb.njit(cache=True, nogil=True, inline="always")
def _box_frame(ax, ay, az, bx, by, bz, box):
    """Segment a-b (world [m]) in the frame of the box (15,) of Collision.boxes: its start u = R^T (a - c)
    and its run v = R^T (b - c) - u [m], as six scalars (ux, uy, uz, vx, vy, vz)."""
    px = ax - box[0]
    py = ay - box[1]
    pz = az - box[2]
    ux = box[3] * px + box[6] * py + box[9] * pz
    uy = box[4] * px + box[7] * py + box[10] * pz
    uz = box[5] * px + box[8] * py + box[11] * pz
    px = bx - box[0]
    py = by - box[1]
    pz = bz - box[2]
    vx = box[3] * px + box[6] * py + box[9] * pz - ux
    vy = box[4] * px + box[7] * py + box[10] * pz - uy
    vz = box[5] * px + box[8] * py + box[11] * pz - uz
    return ux, uy, uz, vx, vy, vz


@nb.njit(cache=True, nogil=True, inline="always")
def _segment_box(ax, ay, az, bx, by, bz, box):
    """(signed distance [m], t of the closest (or deepest) point a + t (b - a)) between segment a-b
    (world) and the box (15,) of Collision.boxes, exactly: outside, the squared distance of the
    point at t is a convex piecewise quadratic whose slope is linear between the six breakpoints
    where a coordinate crosses a face; inside, the depth is the minimum of a convex piecewise-linear
    function (see _deepest)."""
    ux, uy, uz, vx, vy, vz = _box_frame(ax, ay, az, bx, by, bz, box)
    hx = box[12]
    hy = box[13]
    hz = box[14]
    g0 = _slope(ux, uy, uz, vx, vy, vz, hx, hy, hz, 0.0)
    if g0 >= 0.0:
        t = 0.0
    else:
        g1 = _slope(ux, uy, uz, vx, vy, vz, hx, hy, hz, 1.0)
        if g1 <= 0.0:
            t = 1.0
        else:
            lo, glo, hi, ghi = _bracket(ux, vx, hx, ux, uy, uz, vx, vy, vz, hx, hy, hz, 0.0, g0, 1.0, g1)
            lo, glo, hi, ghi = _bracket(uy, vy, hy, ux, uy, uz, vx, vy, vz, hx, hy, hz, lo, glo, hi, ghi)
            lo, glo, hi, ghi = _bracket(uz, vz, hz, ux, uy, uz, vx, vy, vz, hx, hy, hz, lo, glo, hi, ghi)
            t = lo - glo * (hi - lo) / (ghi - glo)  # the slope is linear on [lo, hi]
    x = abs(ux + vx * t) - hx
    y = abs(uy + vy * t) - hy
    z = abs(uz + vz * t) - hz
    if x > 0.0 or y > 0.0 or z > 0.0:
        x = max(x, 0.0)
        y = max(y, 0.0)
        z = max(z, 0.0)
        return math.sqrt(x * x + y * y + z * z), t
    return _deepest(ux, uy, uz, vx, vy, vz, hx, hy, hz)


@nb.njit(cache=True, nogil=True)
def segment_box_distance(ax, ay, az, bx, by, bz, box):
    """Signed distance [m] between segment a-b (world) and the box (15,) of Collision.boxes
    (negative: the depth of the deepest point of the segment inside)."""
    return _segment_box(ax, ay, az, bx, by, bz, box)[0]


@nb.njit(cache=True, nogil=True)
def segment_box_distance_sampled(ax, ay, az, bx, by, bz, box, steps):
    """The same distance by golden-section search over t (steps steps; a check of the exact one)."""
    ux, uy, uz, vx, vy, vz = _box_frame(ax, ay, az, bx, by, bz, box)
    hx = box[12]
    hy = box[13]
    hz = box[14]
    lo = 0.0
    hi = 1.0
    g = 0.6180339887498949
    t1 = hi - g * (hi - lo)
    t2 = lo + g * (hi - lo)
    f1 = _box_point(ux + vx * t1, uy + vy * t1, uz + vz * t1, hx, hy, hz)
    f2 = _box_point(ux + vx * t2, uy + vy * t2, uz + vz * t2, hx, hy, hz)
    best = min(_box_point(ux, uy, uz, hx, hy, hz), _box_point(ux + vx, uy + vy, uz + vz, hx, hy, hz))
    for _ in range(steps):
        if f1 < f2:
            hi = t2
            t2 = t1
            f2 = f1
            t1 = hi - g * (hi - lo)
            f1 = _box_point(ux + vx * t1, uy + vy * t1, uz + vz * t1, hx, hy, hz)
        else:
            lo = t1
            t1 = t2
            f1 = f2
            t2 = lo + g * (hi - lo)
            f2 = _box_point(ux + vx * t2, uy + vy * t2, uz + vz * t2, hx, hy, hz)
    return min(best, min(f1, f2))


@nb.njit(cache=True, nogil=True)
def pair_distances(col, w, out):
    """Signed distances [m] of every checked pair for world capsules w (m, 6), into out (k,):
    self pairs first, then each moving robot capsule (links >= 0) against the obstacles, boxes and planes (capsule-major).
    Returns k."""
    local = col.local
    pairs = col.pairs
    obstacles = col.obstacles
    boxes = col.boxes
    planes = col.planes
    k = 0
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        j = pairs[p, 1]
        out[k] = segment_distance(w[i, 0], w[i, 1], w[i, 2], w[i, 3], w[i, 4], w[i, 5],
                                  w[j, 0], w[j, 1], w[j, 2], w[j, 3], w[j, 4], w[j, 5]) - local[i, 6] - local[j, 6]
        k += 1
    for i in range(col.start[1], w.shape[0]):  # shapes fixed to the base cannot move clear: not checked
        r = local[i, 6]
        for o in range(obstacles.shape[0]):
            out[k] = segment_distance(w[i, 0], w[i, 1], w[i, 2], w[i, 3], w[i, 4], w[i, 5],
                                      obstacles[o, 0], obstacles[o, 1], obstacles[o, 2], obstacles[o, 3],
                                      obstacles[o, 4], obstacles[o, 5]) - r - obstacles[o, 6]
            k += 1
        for o in range(boxes.shape[0]):
            out[k] = segment_box_distance(w[i, 0], w[i, 1], w[i, 2], w[i, 3], w[i, 4], w[i, 5], boxes[o]) - r
            k += 1
        for o in range(planes.shape[0]):
            da = planes[o, 0] * w[i, 0] + planes[o, 1] * w[i, 1] + planes[o, 2] * w[i, 2]
            db = planes[o, 0] * w[i, 3] + planes[o, 1] * w[i, 4] + planes[o, 2] * w[i, 5]
            out[k] = min(da, db) - planes[o, 3] - r
            k += 1
    return k


@nb.njit(cache=True, nogil=True, inline="always")
def pair_count(col):
    """How many distances pair_distances writes."""
    return col.pairs.shape[0] + (col.local.shape[0] - col.start[1]) * (col.obstacles.shape[0] + col.boxes.shape[0]
                                                      + col.planes.shape[0])


@nb.njit(cache=True, nogil=True, inline="always")
def _ball_gap(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz):
    """A lower bound [m] of the distance between segments a-b and c-d: the distance of their
    midpoints less their half lengths (a few flops against the exact distance's few dozen)."""
    ex = 0.5 * (ax + bx - cx - dx)
    ey = 0.5 * (ay + by - cy - dy)
    ez = 0.5 * (az + bz - cz - dz)
    ux = bx - ax
    uy = by - ay
    uz = bz - az
    vx = dx - cx
    vy = dy - cy
    vz = dz - cz
    return (math.sqrt(ex * ex + ey * ey + ez * ez) - 0.5 * math.sqrt(ux * ux + uy * uy + uz * uz)
            - 0.5 * math.sqrt(vx * vx + vy * vy + vz * vz))


@nb.njit(cache=True, nogil=True)
def penetration(q, col, pre, joint_types):
    """Sum over the checked pairs of max(0, margin - signed distance) [m] at joint vector q (n,):
    0 when every pair clears the margin. A pair whose bounding-sphere gap (_ball_gap; a box's
    circumscribed sphere) already clears the margin adds nothing and skips its exact distance."""
    local = col.local
    m = local.shape[0]
    w = _stack_doubles(6 * m)  # world end points a, b of capsule i at w[6 i:6 i + 6] (no array: see _stack_doubles)
    _place(col, pre, joint_types, q, w, _NO_AXES, False)
    margin = col.margin
    total = 0.0
    pairs = col.pairs
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        j = pairs[p, 1]
        reach = margin + local[i, 6] + local[j, 6]
        if _ball_gap(w[6 * i], w[6 * i + 1], w[6 * i + 2], w[6 * i + 3], w[6 * i + 4], w[6 * i + 5],
                     w[6 * j], w[6 * j + 1], w[6 * j + 2], w[6 * j + 3], w[6 * j + 4], w[6 * j + 5]) >= reach:
            continue
        d = segment_distance(w[6 * i], w[6 * i + 1], w[6 * i + 2], w[6 * i + 3], w[6 * i + 4], w[6 * i + 5],
                             w[6 * j], w[6 * j + 1], w[6 * j + 2], w[6 * j + 3], w[6 * j + 4], w[6 * j + 5])
        if d < reach:
            total += reach - d
    obstacles = col.obstacles
    boxes = col.boxes
    planes = col.planes
    for i in range(col.start[1], m):
        r = local[i, 6]
        ax = w[6 * i]
        ay = w[6 * i + 1]
        az = w[6 * i + 2]
        bx = w[6 * i + 3]
        by = w[6 * i + 4]
        bz = w[6 * i + 5]
        for o in range(obstacles.shape[0]):
            reach = margin + r + obstacles[o, 6]
            if _ball_gap(ax, ay, az, bx, by, bz, obstacles[o, 0], obstacles[o, 1], obstacles[o, 2],
                         obstacles[o, 3], obstacles[o, 4], obstacles[o, 5]) >= reach:
                continue
            d = segment_distance(ax, ay, az, bx, by, bz, obstacles[o, 0], obstacles[o, 1], obstacles[o, 2],
                                 obstacles[o, 3], obstacles[o, 4], obstacles[o, 5])
            if d < reach:
                total += reach - d
        for o in range(boxes.shape[0]):
            box = boxes[o]
            reach = margin + r
            corner = math.sqrt(box[12] * box[12] + box[13] * box[13] + box[14] * box[14])
            if _ball_gap(ax, ay, az, bx, by, bz, box[0], box[1], box[2], box[0], box[1], box[2]) - corner >= reach:
                continue
            d = segment_box_distance(ax, ay, az, bx, by, bz, box)
            if d < reach:
                total += reach - d
        for o in range(planes.shape[0]):
            da = planes[o, 0] * ax + planes[o, 1] * ay + planes[o, 2] * az
            db = planes[o, 0] * bx + planes[o, 1] * by + planes[o, 2] * bz
            d = min(da, db) - planes[o, 3] - r
            if d < margin:
                total += margin - d
    return total


@nb.njit(cache=True, nogil=True)
def penetration_exact(q, col, pre, joint_types):
    """penetration computed from every pair's exact distance (pair_distances; no bound skips any):
    the reference of the bounded one."""
    w = np.empty((col.local.shape[0], 6))
    d = np.empty(pair_count(col))
    world_capsules(col, pre, joint_types, q, w)
    k = pair_distances(col, w, d)
    total = 0.0
    margin = col.margin
    for i in range(k):
        if d[i] < margin:
            total += margin - d[i]
    return total


def penalty_of(q, collision, pre, joint_types):
    """weight * penetration [m], 0 for a None collision (compiled use only)."""
    raise NotImplementedError("penalty_of is only callable from compiled code")


@overload(penalty_of)
def _penalty_of(q, collision, pre, joint_types):
    if isinstance(collision, types.NoneType):
        return lambda q, collision, pre, joint_types: 0.0
    return lambda q, collision, pre, joint_types: collision.weight * penetration(q, collision, pre, joint_types)


@nb.njit(cache=True, nogil=True)
def collision_penalty(q, prob):
    """weight * penetration [m] of record `prob` at q (n,); 0 without geometry."""
    return penalty_of(q, prob.collision, prob.pre, prob.joint_types)


@nb.njit(cache=True, nogil=True)
def clearances(q, col, pre, joint_types):
    """Signed distances (k,) [m] of every checked pair at q (n,), in pair_distances' order."""
    w = np.empty((col.local.shape[0], 6))
    d = np.empty(pair_count(col))
    world_capsules(col, pre, joint_types, q, w)
    pair_distances(col, w, d)
    return d


@nb.njit(cache=True, nogil=True)
def min_clearance(q, col, pre, joint_types):
    """(the smallest signed distance [m] over every checked pair at q (n,), the index of that pair in
    pair_distances' order): clearances(q, ...).min() and its argmin (the first on ties) in one
    compiled call (a NaN distance is returned as the minimum, as numpy does); (inf, -1) where nothing
    is checked."""
    w = np.empty((col.local.shape[0], 6))
    d = np.empty(pair_count(col))
    world_capsules(col, pre, joint_types, q, w)
    k = pair_distances(col, w, d)
    best = math.inf
    at = -1
    for i in range(k):
        if d[i] < best:
            best = d[i]
            at = i
        elif d[i] != d[i]:  # NaN (numpy's min and argmin give it too): never read as clear
            return d[i], i
    return best, at


@nb.njit(cache=True, nogil=True)
def penetrations_into(qs, col, pre, joint_types, out):
    """penetration at every row of qs (k, n) into out (k,) [m] (one compiled loop: clearance of
    many configurations, e.g. a sampled path, without a Python call per configuration)."""
    for i in range(qs.shape[0]):
        out[i] = penetration(qs[i], col, pre, joint_types)


@nb.njit(cache=True, nogil=True)
def min_clearances_into(qs, col, pre, joint_types, out):
    """The smallest signed distance [m] over every checked pair at every row of qs (k, n), into out
    (k,) (inf where nothing is checked)."""
    w = np.empty((col.local.shape[0], 6))
    d = np.empty(pair_count(col))
    for r in range(qs.shape[0]):
        world_capsules(col, pre, joint_types, qs[r], w)
        k = pair_distances(col, w, d)
        best = math.inf
        for i in range(k):
            if d[i] < best:
                best = d[i]
        out[r] = best


# --------------------------------------------------------------------------- the penalty's gradient

@nb.njit(cache=True, nogil=True, inline="always")
def _point_gradient(axes, joint_types, link, cx, cy, cz, nx, ny, nz, scale, g):
    """g[j] += scale * n . dc/dq_j for joints j <= link: the velocity of point c (world [m]) fixed to
    frame `link`, dotted with direction n (world): z_j x (c - o_j) for a revolute joint, z_j for a
    prismatic one (axes: world_capsules_and_axes)."""
    for j in range(link + 1):
        zx = axes[j, 0]
        zy = axes[j, 1]
        zz = axes[j, 2]
        if joint_types[j] == PRISMATIC:
            g[j] += scale * (nx * zx + ny * zy + nz * zz)
        else:
            rx = cx - axes[j, 3]
            ry = cy - axes[j, 4]
            rz = cz - axes[j, 5]
            g[j] += scale * (nx * (zy * rz - zz * ry) + ny * (zz * rx - zx * rz) + nz * (zx * ry - zy * rx))


@nb.njit(cache=True, nogil=True, inline="always")
def _box_normal(box, cx, cy, cz):
    """World unit gradient of the box's signed distance at world point c (a subgradient on edges)."""
    px = cx - box[0]
    py = cy - box[1]
    pz = cz - box[2]
    x = box[3] * px + box[6] * py + box[9] * pz
    y = box[4] * px + box[7] * py + box[10] * pz
    z = box[5] * px + box[8] * py + box[11] * pz
    ex = abs(x) - box[12]
    ey = abs(y) - box[13]
    ez = abs(z) - box[14]
    if ex > 0.0 or ey > 0.0 or ez > 0.0:
        lx = math.copysign(max(ex, 0.0), x)
        ly = math.copysign(max(ey, 0.0), y)
        lz = math.copysign(max(ez, 0.0), z)
        norm = math.sqrt(lx * lx + ly * ly + lz * lz)
        lx /= norm
        ly /= norm
        lz /= norm
    elif ex >= ey and ex >= ez:
        lx, ly, lz = math.copysign(1.0, x), 0.0, 0.0
    elif ey >= ez:
        lx, ly, lz = 0.0, math.copysign(1.0, y), 0.0
    else:
        lx, ly, lz = 0.0, 0.0, math.copysign(1.0, z)
    return (box[3] * lx + box[4] * ly + box[5] * lz, box[6] * lx + box[7] * ly + box[8] * lz,
            box[9] * lx + box[10] * ly + box[11] * lz)


@nb.njit(cache=True, nogil=True, inline="always")
def _deep_normal(box, ax, ay, az, bx, by, bz, t):
    """World direction whose dot product with the velocity of the deepest point a + t (b - a) of a
    segment inside the box gives the derivative of its (negative) depth: at a kink of the depth
    along the segment, where two face lines of opposite slope in t cross, their weighted mean
    (the weights cancel the slopes, as the dual of the one-dimensional minimax), else the deepest face."""
    u0, u1, u2, v0, v1, v2 = _box_frame(ax, ay, az, bx, by, bz, box)
    top = -math.inf
    for a in range(3):
        x = (u0 + v0 * t) if a == 0 else ((u1 + v1 * t) if a == 1 else (u2 + v2 * t))
        top = max(top, abs(x) - box[12 + a])
    up_a = -1
    up_s = 0.0
    up_sign = 1.0
    down_a = -1
    down_s = 0.0
    down_sign = 1.0
    for a in range(3):
        x = (u0 + v0 * t) if a == 0 else ((u1 + v1 * t) if a == 1 else (u2 + v2 * t))
        v = v0 if a == 0 else (v1 if a == 1 else v2)
        for sign in (1.0, -1.0):
            if sign * x - box[12 + a] >= top - 1e-12:
                slope = sign * v
                if up_a < 0 or slope > up_s:
                    up_a, up_s, up_sign = a, slope, sign
                if down_a < 0 or slope < down_s:
                    down_a, down_s, down_sign = a, slope, sign
    lx = 0.0
    ly = 0.0
    lz = 0.0
    if 0.0 < t < 1.0 and up_s > 0.0 > down_s:
        lam = -down_s / (up_s - down_s)
        wu = lam * up_sign
        wd = (1.0 - lam) * down_sign
        lx += wu if up_a == 0 else 0.0
        ly += wu if up_a == 1 else 0.0
        lz += wu if up_a == 2 else 0.0
        lx += wd if down_a == 0 else 0.0
        ly += wd if down_a == 1 else 0.0
        lz += wd if down_a == 2 else 0.0
    else:
        a = up_a if t >= 1.0 or (t > 0.0 and up_s <= 0.0) else down_a
        sign = up_sign if a == up_a else down_sign
        lx = sign if a == 0 else 0.0
        ly = sign if a == 1 else 0.0
        lz = sign if a == 2 else 0.0
    return (box[3] * lx + box[4] * ly + box[5] * lz, box[6] * lx + box[7] * ly + box[8] * lz,
            box[9] * lx + box[10] * ly + box[11] * lz)


@nb.njit(cache=True, nogil=True)
def penetration_gradient(q, col, pre, joint_types, g):
    """penetration(q, ...) [m], and its gradient with respect to q (n,) into g (n,) [m/rad or m/m]:
    for every pair closer than the margin, minus the derivative of its signed distance, which is the
    unit direction between the two closest points dotted with their velocities along the link
    Jacobians (the closest points' own motion along their segments does not enter, to first order).
    A pair exactly in contact at one point, or a segment ending on a box edge, takes a subgradient."""
    n = q.shape[0]
    for j in range(n):
        g[j] = 0.0
    local = col.local
    link = col.link
    w = np.empty((local.shape[0], 6))
    axes = np.empty((n, 6))
    world_capsules_and_axes(col, pre, joint_types, q, w, axes)
    margin = col.margin
    total = 0.0
    pairs = col.pairs
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        k = pairs[p, 1]
        s, t = _segment_params(w[i, 0], w[i, 1], w[i, 2], w[i, 3], w[i, 4], w[i, 5],
                               w[k, 0], w[k, 1], w[k, 2], w[k, 3], w[k, 4], w[k, 5])
        c1x = w[i, 0] + (w[i, 3] - w[i, 0]) * s
        c1y = w[i, 1] + (w[i, 4] - w[i, 1]) * s
        c1z = w[i, 2] + (w[i, 5] - w[i, 2]) * s
        c2x = w[k, 0] + (w[k, 3] - w[k, 0]) * t
        c2y = w[k, 1] + (w[k, 4] - w[k, 1]) * t
        c2z = w[k, 2] + (w[k, 5] - w[k, 2]) * t
        dx = c1x - c2x
        dy = c1y - c2y
        dz = c1z - c2z
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        d = dist - local[i, 6] - local[k, 6]
        if d < margin:
            total += margin - d
            if dist > 0.0:
                _point_gradient(axes, joint_types, link[i], c1x, c1y, c1z, dx / dist, dy / dist, dz / dist, -1.0, g)
                _point_gradient(axes, joint_types, link[k], c2x, c2y, c2z, dx / dist, dy / dist, dz / dist, 1.0, g)
    obstacles = col.obstacles
    boxes = col.boxes
    planes = col.planes
    for i in range(col.start[1], w.shape[0]):
        r = local[i, 6]
        li = link[i]
        ax = w[i, 0]
        ay = w[i, 1]
        az = w[i, 2]
        bx = w[i, 3]
        by = w[i, 4]
        bz = w[i, 5]
        for o in range(obstacles.shape[0]):
            s, t = _segment_params(ax, ay, az, bx, by, bz, obstacles[o, 0], obstacles[o, 1], obstacles[o, 2],
                                   obstacles[o, 3], obstacles[o, 4], obstacles[o, 5])
            c1x = ax + (bx - ax) * s
            c1y = ay + (by - ay) * s
            c1z = az + (bz - az) * s
            dx = c1x - obstacles[o, 0] - (obstacles[o, 3] - obstacles[o, 0]) * t
            dy = c1y - obstacles[o, 1] - (obstacles[o, 4] - obstacles[o, 1]) * t
            dz = c1z - obstacles[o, 2] - (obstacles[o, 5] - obstacles[o, 2]) * t
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            d = dist - r - obstacles[o, 6]
            if d < margin:
                total += margin - d
                if dist > 0.0:
                    _point_gradient(axes, joint_types, li, c1x, c1y, c1z, dx / dist, dy / dist, dz / dist, -1.0, g)
        for o in range(boxes.shape[0]):
            d, t = _segment_box(ax, ay, az, bx, by, bz, boxes[o])
            d -= r
            if d < margin:
                total += margin - d
                cx = ax + (bx - ax) * t
                cy = ay + (by - ay) * t
                cz = az + (bz - az) * t
                if d + r > 0.0:
                    nx, ny, nz = _box_normal(boxes[o], cx, cy, cz)
                else:
                    nx, ny, nz = _deep_normal(boxes[o], ax, ay, az, bx, by, bz, t)
                _point_gradient(axes, joint_types, li, cx, cy, cz, nx, ny, nz, -1.0, g)
        for o in range(planes.shape[0]):
            nx = planes[o, 0]
            ny = planes[o, 1]
            nz = planes[o, 2]
            da = nx * ax + ny * ay + nz * az
            db = nx * bx + ny * by + nz * bz
            d = min(da, db) - planes[o, 3] - r
            if d < margin:
                total += margin - d
                if da <= db:
                    _point_gradient(axes, joint_types, li, ax, ay, az, nx, ny, nz, -1.0, g)
                else:
                    _point_gradient(axes, joint_types, li, bx, by, bz, nx, ny, nz, -1.0, g)
    return total


def penalty_gradient_of(q, collision, pre, joint_types, g):
    """weight * penetration [m], its gradient into g (n,); 0 and zeros for a None collision
    (compiled use only)."""
    raise NotImplementedError("penalty_gradient_of is only callable from compiled code")


@overload(penalty_gradient_of)
def _penalty_gradient_of(q, collision, pre, joint_types, g):
    if isinstance(collision, types.NoneType):
        def none(q, collision, pre, joint_types, g):
            g[:] = 0.0
            return 0.0
        return none

    def given(q, collision, pre, joint_types, g):
        total = penetration_gradient(q, collision, pre, joint_types, g)
        w = collision.weight
        for j in range(g.shape[0]):
            g[j] *= w
        return w * total
    return given


@nb.njit(cache=True, nogil=True)
def collision_penalty_gradient(q, prob, g):
    """weight * penetration [m] of record `prob` at q (n,), its gradient into g (n,)."""
    return penalty_gradient_of(q, prob.collision, prob.pre, prob.joint_types, g)
