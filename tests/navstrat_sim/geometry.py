"""Independent 2D geometry for the tests (no pybullet): rays and discs against wall rectangles."""

from __future__ import annotations

import math

import numpy as np


def rect_edges(rect) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    corners = rect.corners()
    return [(corners[i], corners[(i + 1) % 4]) for i in range(4)]


def ray_range(world, x: float, y: float, angle: float, max_range: float = 3000.0) -> float:
    """Distance along the ray to the first wall edge, by ray/segment intersection."""
    dx, dy = math.cos(angle), math.sin(angle)
    best = max_range
    for wall in world.walls:
        for (ax, ay), (bx, by) in rect_edges(wall.rectangle()):
            ex, ey = bx - ax, by - ay
            denom = dx * ey - dy * ex
            if abs(denom) < 1e-12:
                continue
            t = ((ax - x) * ey - (ay - y) * ex) / denom
            u = ((ax - x) * dy - (ay - y) * dx) / denom
            if 0 <= u <= 1 and 0 <= t < best:
                best = t
    return best


def disc_penetration(world, x: float, y: float, radius: float) -> float:
    """How deep the disc at (x, y) overlaps the walls (0 if it does not)."""
    worst = 0.0
    for wall in world.walls:
        r = wall.rectangle()
        c, s = math.cos(r.yaw), math.sin(r.yaw)
        u = c * (x - r.cx) + s * (y - r.cy)
        v = -s * (x - r.cx) + c * (y - r.cy)
        du, dv = abs(u) - r.half_length, abs(v) - r.half_width
        outside = math.hypot(max(du, 0.0), max(dv, 0.0))
        signed = outside if (du > 0 or dv > 0) else max(du, dv)
        worst = max(worst, radius - signed)
    return worst


def laser_by_hand(world, x: float, y: float, theta: float) -> np.ndarray:
    return np.array([ray_range(world, x, y, theta + math.radians(i - 100)) for i in range(200)])
