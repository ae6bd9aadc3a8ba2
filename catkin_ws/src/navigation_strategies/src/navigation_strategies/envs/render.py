"""``rgb_array`` frames: the field, the goal, the episode's trail and the robot, drawn from the World.

The walls are the World's outlines (boxes, thick segments, convex polygons), the strategy
colours the analysis pictures' (wall follower orange, guidance blue); drawn with Pillow,
a frame costs well under a millisecond. Imported only when a frame is asked for.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

from navstrat_sim.contract import ROBOT_RADIUS
from navigation_strategies.analysis.scene import (
    GOAL_COLOUR,
    GOAL_EDGE_COLOUR,
    START_COLOUR,
    STRATEGY_RGBA,
    WALL_COLOUR,
    Colour,
)


def _rgb(colour: Colour) -> tuple[int, int, int]:
    return tuple(round(255 * c) for c in colour[:3])


FRAME_SIZE = 600  # pixels along the field's longer side
_BACKGROUND = (255, 255, 255)
_WALL = _rgb(WALL_COLOUR)
_GOAL = _rgb(GOAL_COLOUR)
_GOAL_EDGE = _rgb(GOAL_EDGE_COLOUR)
_START = _rgb(START_COLOUR)
_ROBOT = (40, 40, 40)


def _scale(world) -> float:
    return FRAME_SIZE / max(world.width, world.height)


def frame_shape(world) -> tuple[int, int, int]:
    """(height, width, 3) of the frames of ``world``."""
    scale = _scale(world)
    return round(world.height * scale), round(world.width * scale), 3


class FieldRenderer:
    """Draws frames of one world (the background once, the moving parts per frame)."""

    def __init__(self, world, goal_radius: float) -> None:
        self.scale = _scale(world)
        self.height, self.width, _ = frame_shape(world)
        self.colours = {strategy: _rgb(colour) for strategy, colour in STRATEGY_RGBA.items()}
        image = Image.new('RGB', (self.width, self.height), _BACKGROUND)
        draw = ImageDraw.Draw(image)
        for outline in world.outlines():
            draw.polygon([self._pixel(x, y) for x, y in outline], fill=_WALL)
        self._disc(draw, world.goal, goal_radius, fill=_GOAL, outline=_GOAL_EDGE)
        sx, sy = self._pixel(*world.start)
        draw.regular_polygon((sx, sy, 6), 3, fill=_START)
        self.background = image

    def _pixel(self, x: float, y: float) -> tuple[float, float]:
        """Image coordinates of a field point (y up in the field, down in the image)."""
        return x * self.scale, self.height - y * self.scale

    def _disc(self, draw, centre, radius: float, **style) -> None:
        cx, cy = self._pixel(*centre)
        r = radius * self.scale
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), **style)

    def frame(self, pose, trail) -> np.ndarray:
        """An RGB frame (uint8, ``frame_shape``): the robot at ``pose``, ``trail`` = [(x, y, strategy), ...]."""
        image = self.background.copy()
        draw = ImageDraw.Draw(image)
        for (x0, y0, _), (x1, y1, strategy) in zip(trail, trail[1:]):
            draw.line((self._pixel(x0, y0), self._pixel(x1, y1)), fill=self.colours.get(strategy, _ROBOT), width=2)
        x, y, theta = pose
        strategy = trail[-1][2] if trail else -1
        self._disc(draw, (x, y), ROBOT_RADIUS, fill=self.colours.get(strategy, _ROBOT), outline=_ROBOT)
        tip = (x + ROBOT_RADIUS * math.cos(theta), y + ROBOT_RADIUS * math.sin(theta))
        draw.line((self._pixel(x, y), self._pixel(*tip)), fill=_ROBOT, width=2)
        return np.asarray(image, dtype=np.uint8)
