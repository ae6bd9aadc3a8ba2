"""Independent 2D geometry for the tests (no pybullet): rays and discs against wall outlines.

Rectangles (boxes, thick segments) come from their oriented rectangles,
polygons from their vertices: nothing here goes through the simulator's
own outline or mesh code.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from navstrat_sim.world import Polygon


def corners(wall) -> list[tuple[float, float]]:
    return list(wall.vertices) if isinstance(wall, Polygon) else wall.rectangle().corners()


def edges(wall) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    points = corners(wall)
    return [(points[i], points[(i + 1) % len(points)]) for i in range(len(points))]


def edge_arrays(world) -> tuple[np.ndarray, np.ndarray]:
    """Every wall edge of the world as [n, 2] start points and [n, 2] end points."""
    pairs = [edge for wall in world.walls for edge in edges(wall)]
    return np.array([a for a, _ in pairs], float), np.array([b for _, b in pairs], float)


def ray_ranges(world, x: float, y: float, angles: np.ndarray, max_range: float = 3000.0) -> np.ndarray:
    """Distance along each ray to the first wall edge, by ray/segment intersection (every ray x every edge at once)."""
    starts, ends = edge_arrays(world)
    ax, ay = starts[:, 0] - x, starts[:, 1] - y
    ex, ey = ends[:, 0] - starts[:, 0], ends[:, 1] - starts[:, 1]
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    denom = dx * ey - dy * ex
    parallel = np.abs(denom) < 1e-12
    with np.errstate(divide='ignore', invalid='ignore'):
        t = (ax * ey - ay * ex) / denom
        u = (ax * dy - ay * dx) / denom
    hit = ~parallel & (0 <= u) & (u <= 1) & (0 <= t) & (t < max_range)
    return np.where(hit, t, max_range).min(axis=1)


def _segment_distance(x, y, a, b) -> float:
    (ax, ay), (bx, by) = a, b
    ex, ey = bx - ax, by - ay
    t = max(0.0, min(1.0, ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)))
    return math.hypot(x - ax - t * ex, y - ay - t * ey)


def signed_distance(wall, x: float, y: float) -> float:
    """Distance from (x, y) to the convex wall: positive outside, negative inside (depth)."""
    nearest = min(_segment_distance(x, y, a, b) for a, b in edges(wall))
    points = corners(wall)
    area2 = sum(points[i - 1][0] * points[i][1] - points[i][0] * points[i - 1][1] for i in range(len(points)))
    orientation = 1.0 if area2 > 0 else -1.0  # +1: counter-clockwise
    inside = all(orientation * ((bx - ax) * (y - ay) - (by - ay) * (x - ax)) >= 0 for (ax, ay), (bx, by) in edges(wall))
    return -nearest if inside else nearest


@functools.cache
def bounds(wall) -> tuple[float, float, float, float]:
    """xmin, ymin, xmax, ymax of the wall's outline (walls are frozen dataclasses: computed once per wall)."""
    xs, ys = zip(*corners(wall))
    return min(xs), min(ys), max(xs), max(ys)


def disc_penetration(world, x: float, y: float, radius: float) -> float:
    """How deep the disc at (x, y) overlaps the walls (0 if it does not). A wall whose bounding box is farther than
    ``radius`` from (x, y) is farther than that itself, so it cannot overlap the disc: only the others are measured."""
    near = [wall for wall in world.walls if _box_distance(bounds(wall), x, y) <= radius]
    return max([0.0] + [radius - signed_distance(wall, x, y) for wall in near])


def _box_distance(box: tuple[float, float, float, float], x: float, y: float) -> float:
    xmin, ymin, xmax, ymax = box
    return math.hypot(max(xmin - x, 0.0, x - xmax), max(ymin - y, 0.0, y - ymax))


def laser_by_hand(world, x: float, y: float, theta: float) -> np.ndarray:
    return ray_ranges(world, x, y, theta + np.radians(np.arange(200) - 100))


def inside_any(walls, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Boolean grid [row, column]: the points (xs[column], ys[row]) inside or on a wall (sorted 1-D xs and ys)."""
    inside = np.zeros((len(ys), len(xs)), bool)
    for wall in walls:
        points = corners(wall)
        area2 = sum(points[i - 1][0] * points[i][1] - points[i][0] * points[i - 1][1] for i in range(len(points)))
        orientation = 1.0 if area2 > 0 else -1.0
        # only the grid points in the wall's bounding box can be inside it
        c0, c1 = np.searchsorted(xs, min(p[0] for p in points)), np.searchsorted(xs, max(p[0] for p in points), 'right')
        r0, r1 = np.searchsorted(ys, min(p[1] for p in points)), np.searchsorted(ys, max(p[1] for p in points), 'right')
        gx, gy = xs[None, c0:c1], ys[r0:r1, None]
        here = np.ones((r1 - r0, c1 - c0), bool)
        for (ax, ay), (bx, by) in edges(wall):
            here &= orientation * ((bx - ax) * (gy - ay) - (by - ay) * (gx - ax)) >= 0
        inside[r0:r1, c0:c1] |= here
    return inside


def boxes_array(walls) -> np.ndarray:
    """[n, 4] xmin, ymin, xmax, ymax of axis-aligned boxes (bitmap worlds), for the vectorised helpers below."""
    return np.array([(w.xmin, w.ymin, w.xmax, w.ymax) for w in walls], float)


def box_penetration(boxes: np.ndarray, x: float, y: float, radius: float) -> float:
    """disc_penetration for axis-aligned boxes only, vectorised."""
    dx = np.maximum(boxes[:, 0] - x, x - boxes[:, 2])
    dy = np.maximum(boxes[:, 1] - y, y - boxes[:, 3])
    outside = np.hypot(np.maximum(dx, 0), np.maximum(dy, 0))
    signed = np.where((dx > 0) | (dy > 0), outside, np.maximum(dx, dy))
    return max(0.0, float(radius - signed.min()))


def box_laser(boxes: np.ndarray, x: float, y: float, theta: float, max_range: float = 3000.0) -> np.ndarray:
    """laser_by_hand for axis-aligned boxes only: the slab method, vectorised over beams and boxes."""
    angles = theta + np.radians(np.arange(200) - 100)[:, None]
    dx, dy = np.cos(angles), np.sin(angles)
    with np.errstate(divide='ignore', invalid='ignore'):
        tx1, tx2 = (boxes[:, 0] - x) / dx, (boxes[:, 2] - x) / dx
        ty1, ty2 = (boxes[:, 1] - y) / dy, (boxes[:, 3] - y) / dy
    # a beam parallel to a slab's faces is inside it for every t, or never
    inside_x = (boxes[:, 0] <= x) & (x <= boxes[:, 2])
    inside_y = (boxes[:, 1] <= y) & (y <= boxes[:, 3])
    lo_x = np.where(dx == 0, np.where(inside_x, -np.inf, np.inf), np.minimum(tx1, tx2))
    hi_x = np.where(dx == 0, np.where(inside_x, np.inf, -np.inf), np.maximum(tx1, tx2))
    lo_y = np.where(dy == 0, np.where(inside_y, -np.inf, np.inf), np.minimum(ty1, ty2))
    hi_y = np.where(dy == 0, np.where(inside_y, np.inf, -np.inf), np.maximum(ty1, ty2))
    enter, leave = np.maximum(lo_x, lo_y), np.minimum(hi_x, hi_y)
    hit = (enter <= leave) & (leave >= 0)
    return np.minimum(np.where(hit, np.maximum(enter, 0), max_range), max_range).min(axis=1)
