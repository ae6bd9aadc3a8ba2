"""Sensor latching shared by the ROS nodes (pure: no rospy here).

The sim publishes at 30 Hz; strategies and gating decide at 10 Hz. A bumper
reads true at a decision if any simulation step since the previous decision
set it, so the latch ORs bumper messages until it is read.
"""

from __future__ import annotations

import numpy as np

from navigation_strategies.core.strategies import Perception

SENSOR_TIMEOUT = 1.0  # s of (sim) time after which the last scan is stale


class SensorLatch:
    """The newest laser and radar, and the bumpers OR-ed since the last read."""

    def __init__(self) -> None:
        self.laser: np.ndarray | None = None
        self.radar: int | None = None
        self.laser_time: float | None = None
        self._left = self._right = False

    def on_laser(self, ranges, stamp: float) -> None:
        self.laser = np.asarray(ranges, dtype=float)
        self.laser_time = stamp

    def on_radar(self, slices) -> None:
        if len(slices):
            self.radar = int(slices[0])

    def on_bumpers(self, left: bool | None = None, right: bool | None = None) -> None:
        self._left |= bool(left)
        self._right |= bool(right)

    def ready(self) -> bool:
        """True once a scan and a radar reading have arrived (never use them before)."""
        return self.laser is not None and self.radar is not None

    def stale(self, now: float) -> bool:
        return self.laser_time is None or now - self.laser_time > SENSOR_TIMEOUT

    def read(self) -> Perception:
        """The perception for this decision; clears the bumper latch."""
        perception = Perception(self.laser, self.radar, self._left, self._right)
        self._left = self._right = False
        return perception
