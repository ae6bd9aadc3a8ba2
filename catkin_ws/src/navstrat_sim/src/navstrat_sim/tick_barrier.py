"""The simulator's tick barrier: sim time does not run ahead of the nodes that tick on it (no ROS here).

Why: the nodes run ``rospy.Rate(10)`` on sim time. At real time a node
answers a /clock within a few milliseconds, long before the next step 33 ms
later, so the commands it computes at a /clock drive the very next step. At
real_time_factor 20 a step lasts 1.7 ms of wall time, shorter than a node's
answer, and the commands would arrive one or more steps late: measured in the
headless runner, one extra step of command delay doubles randomPersist's
trial durations. The barrier keeps the graph's timing, in sim time, what it
is at real time, whatever the factor.

How: each node that loops on sim time (:class:`navstrat_sim.rosutil.TickRate`)
reports on ``/simu_fastsim/tick_done`` (``navstrat_sim/TickDone``), as it
goes to sleep, the /clock time of the tick it has just done, the time of its
next tick (it wakes at the first /clock at or after it), and the simulator's
input topics it published during the tick. Before each step the simulator
waits while a node is *pending*:

================================  ==================================================
pending when                      because
================================  ==================================================
``next_tick <= clock``            its next tick is due at the /clock just published
                                  (or earlier) and it has not reported it done yet
a reported topic not heard since  its messages to the simulator travel on other
``tick``                          connections than the report and may arrive later
================================  ==================================================

A node is forgotten when it reports ``next_tick`` 0 (it left its loop, e.g.
to wait for a teleport) and when the simulator gives up waiting for it; it
joins again with its next report. Times are integer nanoseconds, compared as
rospy compares them, so the barrier predicts the nodes' wake-ups exactly.
"""

from __future__ import annotations

import threading
import time
from typing import NamedTuple


class TickReport(NamedTuple):
    """What a node said about its last tick (times in ns of sim time)."""

    tick_ns: int
    next_tick_ns: int
    topics: tuple[str, ...]


class TickBarrier:
    """The nodes' last reports and when the simulator last heard each of its input topics (thread-safe)."""

    def __init__(self) -> None:
        # A condition, not a plain lock: the simulator sleeps in wait_until_clear until a report or a message
        # changes what is pending, instead of polling (polling at 10 kHz cost it CPU at every step it waited).
        self._lock = threading.Condition()
        self._reports: dict[str, TickReport] = {}
        self._heard: dict[str, int] = {}  # topic -> /clock time (ns) at which its last message arrived

    def report(self, node: str, tick_ns: int, next_tick_ns: int, topics=()) -> None:
        """A node's tick report; ``next_tick_ns`` <= 0 means it no longer ticks (is not waited for)."""
        with self._lock:
            if next_tick_ns <= 0:
                self._reports.pop(node, None)
            else:
                self._reports[node] = TickReport(int(tick_ns), int(next_tick_ns), tuple(topics))
            self._lock.notify_all()

    def heard(self, topic: str, clock_ns: int) -> None:
        """A message on ``topic`` arrived while the simulator's /clock was ``clock_ns``."""
        with self._lock:
            self._heard[topic] = int(clock_ns)
            self._lock.notify_all()

    def pending(self, clock_ns: int) -> list[str]:
        """The nodes the step after /clock ``clock_ns`` must wait for (see the module docstring)."""
        with self._lock:
            return self._pending(clock_ns)

    def _pending(self, clock_ns: int) -> list[str]:
        return [
            node
            for node, r in self._reports.items()
            if r.next_tick_ns <= clock_ns or any(self._heard.get(t, -1) < r.tick_ns for t in r.topics)
        ]

    def wait_until_clear(self, clock_ns: int, timeout: float) -> list[str]:
        """Waits at most ``timeout`` s of wall time until no node is pending at ``clock_ns``; returns the nodes
        still pending then (empty: clear). Wakes at each report or message, not by polling."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while (late := self._pending(clock_ns)) and (left := deadline - time.monotonic()) > 0:
                self._lock.wait(left)
            return late

    def forget(self, nodes) -> None:
        """Stops waiting for ``nodes`` until they report again."""
        with self._lock:
            for node in nodes:
                self._reports.pop(node, None)
            self._lock.notify_all()

    @property
    def nodes(self) -> list[str]:
        with self._lock:
            return sorted(self._reports)
