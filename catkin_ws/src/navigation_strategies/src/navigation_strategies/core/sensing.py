"""Sensor latching shared by the ROS nodes (pure: no rospy here).

The sim publishes at 30 Hz; strategies and gating decide at 10 Hz. A bumper
reads true at a decision if any simulation step since the previous decision
set it, so the latch ORs bumper messages until it is read (``bumper_reading`` ``latched``, the default). With
``latest`` it keeps the latest message of each bumper, as the original nodes' callbacks did
(strategy_gating.py 44-53, radarGuidance.py 16-24): a contact that ended before the tick is not seen.
"""

from __future__ import annotations

import numpy as np

from navigation_strategies.core.contract import RUN_DEFAULTS, TICK_HZ
from navigation_strategies.core.settings import check_setting
from navigation_strategies.core.strategies import Perception

SENSOR_TIMEOUT = 1.0  # s of (sim) time after which the last scan is stale
#: s of sim time without a message on a strategy's channel (10 Hz) that mark the trial: the node died or hangs.
CHANNEL_GAP = 0.5


class SensorLatch:
    """The newest laser and radar, and the bumpers OR-ed since the last read (``latest``: the latest messages)."""

    def __init__(self, bumper_reading: str = RUN_DEFAULTS.bumper_reading) -> None:
        self.latest = check_setting('bumper_reading', bumper_reading) == 'latest'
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
        """A bumper message (a lockstep tick gives both); ``None``: no message of that bumper."""
        if self.latest:
            if left is not None:
                self._left = bool(left)
            if right is not None:
                self._right = bool(right)
            return
        self._left |= bool(left)
        self._right |= bool(right)

    def ready(self) -> bool:
        """True once a scan and a radar reading have arrived (never use them before)."""
        return self.laser is not None and self.radar is not None

    def stale(self, now: float) -> bool:
        return self.laser_time is None or now - self.laser_time > SENSOR_TIMEOUT

    def read(self) -> Perception:
        """The perception for this decision; clears the bumper latch (``latest``: the messages stay the latest)."""
        perception = Perception(self.laser, self.radar, self._left, self._right)
        if not self.latest:
            self._left = self._right = False
        return perception


class ChannelWatch:
    """Which strategy channels fell silent: more than ``gap`` s of sim time and ``gap`` x TICK_HZ ticks unheard.

    The gating node feeds it every channel message (:meth:`heard`, any
    thread) and calls :meth:`tick` at each of its ticks. Counting the
    gating's own ticks too keeps a jump of the gating's clock (its threads
    held back a moment on a busy machine, at high real-time factors) from
    looking like a silence of every channel. :meth:`newly_silent` gives each
    silence once (for the log), however long it lasts. Silences count from
    :meth:`start` at the latest.
    """

    def __init__(self, channels: int, gap: float = CHANNEL_GAP) -> None:
        self.gap = gap
        self.quiet_ticks = round(gap * TICK_HZ)
        self.last: list[float | None] = [None] * channels
        self._fresh = [False] * channels
        self._quiet = [0] * channels
        self._reported = [False] * channels

    def start(self, now: float) -> None:
        """The run starts at ``now`` (a node that was slow to start before the run is not a fault)."""
        self.last = [now if t is None else max(t, now) for t in self.last]
        self._quiet = [0] * len(self.last)

    def heard(self, channel: int, now: float) -> None:
        self.last[channel] = now
        self._fresh[channel] = True
        self._reported[channel] = False

    def tick(self, now: float) -> list[int]:
        """One gating tick at ``now``: the channels silent now."""
        silent = []
        for i, last in enumerate(self.last):
            if self._fresh[i]:
                self._fresh[i] = False
                self._quiet[i] = 0
            else:
                self._quiet[i] += 1
            if last is not None and self._quiet[i] >= self.quiet_ticks and now - last > self.gap:
                silent.append(i)
        return silent

    def newly_silent(self, silent: list[int]) -> list[int]:
        """Those of ``silent`` (from :meth:`tick`) reported for the first time in their silence."""
        new = [i for i in silent if not self._reported[i]]
        for i in new:
            self._reported[i] = True
        return new
