"""Where the immobile contact episodes happen: each one assigned to the wall nearest the robot, and to its lower end.

Pure (numpy; the world's convex pieces: a bitmap world's walls are hundreds of pixel boxes, its pieces the arms,
the bar and the borders). A wall is named from its outline: one touching the field's edge is a border
(left / right / bottom / top); of the others, one wider than tall is the bar, one taller than wide an arm (left or
right of the field's middle); anything else is "wall k". The *lower end* of an interior wall: the robot centre within
``TIP_REACH`` of the wall's lowest vertex (the U's arm tips, where the issue's episodes were found).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from navigation_strategies.engine.run import ContactEpisode
from navstrat_sim.contract import ROBOT_RADIUS

TIP_REACH = 2.5 * ROBOT_RADIUS  # robot centre to the wall's lowest vertex (world units)
EDGE_TOLERANCE = 1.0  # an outline this close to the field's edge touches it


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.hypot(*(points - (a + t[:, None] * ab)).T)


def outline_distance(outline: Sequence[tuple[float, float]], x: float, y: float) -> float:
    """Distance from (x, y) to the outline's boundary (0 on it)."""
    vertices = np.asarray(outline, dtype=float)
    point = np.array([[x, y]])
    return float(min(_segment_distance(point, vertices[i], vertices[(i + 1) % len(vertices)])[0]
                     for i in range(len(vertices))))


def wall_names(world) -> list[str]:
    """A name per convex piece of ``world`` (see the module docstring), in the order of its pieces."""
    names = []
    for index, outline in enumerate(world.convex_pieces()):
        xs, ys = zip(*outline)
        x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
        if x0 <= EDGE_TOLERANCE and y1 - y0 > world.height / 2:
            names.append('left border')
        elif x1 >= world.width - EDGE_TOLERANCE and y1 - y0 > world.height / 2:
            names.append('right border')
        elif y0 <= EDGE_TOLERANCE and x1 - x0 > world.width / 2:
            names.append('bottom border')
        elif y1 >= world.height - EDGE_TOLERANCE and x1 - x0 > world.width / 2:
            names.append('top border')
        elif x1 - x0 > 2 * (y1 - y0):
            names.append('bar')
        elif y1 - y0 >= 0.5 * (x1 - x0):
            names.append('left arm' if (x0 + x1) / 2 < world.width / 2 else 'right arm')
        else:
            names.append(f'wall {index + 1}')
    return names


@dataclass(frozen=True)
class Place:
    """Where an episode happened: the nearest wall's name, and whether it is at that wall's lower end."""

    wall: str
    lower_end: bool

    def __str__(self) -> str:
        return f'{self.wall}, lower end' if self.lower_end else self.wall


class Locator:
    """Assigns episodes to places of one world."""

    def __init__(self, world) -> None:
        self.outlines = world.convex_pieces()
        self.names = wall_names(world)
        self.lowest = [min(o, key=lambda p: (p[1], p[0])) for o in self.outlines]

    def place(self, episode: ContactEpisode) -> Place:
        distances = [outline_distance(o, episode.x, episode.y) for o in self.outlines]
        index = int(np.argmin(distances))
        name = self.names[index]
        low = self.lowest[index]
        lower_end = 'border' not in name and float(np.hypot(episode.x - low[0], episode.y - low[1])) <= TIP_REACH
        return Place(name, lower_end)

    def count(self, episodes: Iterable[ContactEpisode]) -> Counter:
        """(Place, strategy) -> number of episodes."""
        return Counter((self.place(e), e.strategy) for e in episodes)


def places_by_episodes(places: Counter) -> list[Place]:
    """The places of a (Place, strategy) count, most episodes first, places with as many in the order of their names
    (not of a set's hashes, which change from one process to the next)."""
    totals = Counter()
    for (place, _), n in places.items():
        totals[place] += n
    return sorted(totals, key=lambda p: (-totals[p], str(p)))
