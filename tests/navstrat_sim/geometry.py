"""Independent 2D geometry for the tests (no pybullet): rays and discs against wall outlines.

Rectangles (boxes, thick segments) come from their oriented rectangles,
polygons from their vertices: nothing here goes through the simulator's
own outline or mesh code.
"""

from __future__ import annotations

import math

import numpy as np

from navstrat_sim.world import Polygon


def corners(wall) -> list[tuple[float, float]]:
    return list(wall.vertices) if isinstance(wall, Polygon) else wall.rectangle().corners()


def edges(wall) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    points = corners(wall)
    return [(points[i], points[(i + 1) % len(points)]) for i in range(len(points))]


def ray_range(world, x: float, y: float, angle: float, max_range: float = 3000.0) -> float:
    """Distance along the ray to the first wall edge, by ray/segment intersection."""
    dx, dy = math.cos(angle), math.sin(angle)
    best = max_range
    for wall in world.walls:
        for (ax, ay), (bx, by) in edges(wall):
            ex, ey = bx - ax, by - ay
            denom = dx * ey - dy * ex
            if abs(denom) < 1e-12:
                continue
            t = ((ax - x) * ey - (ay - y) * ex) / denom
            u = ((ax - x) * dy - (ay - y) * dx) / denom
            if 0 <= u <= 1 and 0 <= t < best:
                best = t
    return best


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


def disc_penetration(world, x: float, y: float, radius: float) -> float:
    """How deep the disc at (x, y) overlaps the walls (0 if it does not)."""
    return max([0.0] + [radius - signed_distance(wall, x, y) for wall in world.walls])


def laser_by_hand(world, x: float, y: float, theta: float) -> np.ndarray:
    return np.array([ray_range(world, x, y, theta + math.radians(i - 100)) for i in range(200)])
