"""The timing models: where each 10 Hz tick of a run falls, and which step's data its nodes read.

Steps are numbered 1, 2, ...; one step is 1/30 s of simulated time. The
*boundary* k is the moment after step k (boundary 0: the start). A tick at
boundary k has the sim time ``now = k / 30``; the wheel speeds it decides
are applied from step k + 1 until the next tick's speeds take over. A node
that *reads step s* uses the sensor messages published after step s.

``lockstep``
    Tick n at boundary 3n; every node reads step 3n (fresh data: the data
    age, first applied step minus read step, is 1); the strategies compute
    first and the gating applies the values they computed at this very tick.

``ros`` (default)
    A seeded model of the graph's asynchrony, drawn from its own generator
    (the engine gives it ``np.random.default_rng([seed, 1])``, so the
    gating's generator gives the same sequence as in the node). The three
    nodes run ``rospy.Rate(10)`` on sim time: its sleep targets stay on a
    fixed 0.1 s grid, but a node wakes at the /clock message of its target
    step or one step later, and the sim's sensor messages of the latest step
    may not have reached it yet. So, for grid tick n >= 1 (draws in this
    order, one pair per grid tick):

    * ``late`` ~ Bernoulli(``P_LATE`` = 0.15): the tick is at boundary
      ``3n + late``, so consecutive ticks are 2, 3 or 4 steps apart
      (probabilities 0.1275, 0.745, 0.1275; 3 on average, no drift);
    * ``age`` = 1 + Bernoulli(``P_OLD`` = 0.4): every node reads step
      ``boundary + 1 - age``, i.e. data 1 or 2 steps old relative to the first
      step its command drives (never older than the previous tick's read);
    * the strategies compute from that data, but the gating applies the
      channel values the strategies published at their *previous* tick
      (:attr:`TimingModel.stale_channels`).

    Both probabilities were calibrated on bags recorded from the ROS graph
    (see ``P_LATE``).

After a trial ends the robot is teleported at that boundary (b); the *reset
tick* (:meth:`TimingModel.reset`) reads step b + 1 at boundary b + age in
``ros``, and is at boundary b itself, reading the post-teleport pose, in
``lockstep``. The grid goes on afterwards (the next grid tick is never
before the boundary after the reset tick).

Pure: numpy only (the contract's step count per tick, the settings' check).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from navigation_strategies.core.settings import check_setting
from navstrat_sim.contract import STEPS_PER_TICK

# ros model, calibrated on bags of the ROS graph (bench/bench_graph_vs_headless.py --record; real_time_factor 20,
# this 2-core machine): the gating's speed commands were 2 / 3 / 4 steps apart in 13 / 70 / 13 % of its ticks
# (1 and 5+ steps: 4 %), and the simulator first drove a command 1 step after the recorder saw it in 60 % of the
# cases, 2 steps in 40 %.
P_LATE = 0.15  # a node wakes one step after its grid target: tick lengths 2 / 3 / 4 with p(1-p) / 1-2p(1-p) / p(1-p)
P_OLD = 0.4  # the nodes' newest data is one step older (data 2 steps old instead of 1)
DRAW_BLOCK = 1024  # uniform draws of the timing generator fetched at once


class TimingError(ValueError):
    """A timing model that cannot be built (unknown name, no generator for ``ros``)."""


class TickSlot(NamedTuple):
    """Where a tick falls: its boundary (``now = boundary / 30``) and the step whose data it reads."""

    boundary: int
    read_step: int
    kind: str  # 'first', 'grid' or 'reset'

    @property
    def age(self) -> int:
        """Data age: the first step the tick's command drives minus the step read (1 = fresh)."""
        return self.boundary + 1 - self.read_step


def check_timing(name: str, error: type[ValueError]) -> None:
    """Raises ``error`` (with the shared message) unless ``name`` is one of TIMING_MODELS."""
    check_setting('timing', name, error)


class TimingModel:
    """Draws the tick slots of a run (see the module docstring)."""

    def __init__(self, name: str, rng: np.random.Generator | None = None,
                 p_late: float = P_LATE, p_old: float = P_OLD) -> None:
        check_timing(name, TimingError)
        if name == 'ros' and rng is None:
            msg = 'the ros timing model needs a generator'
            raise TimingError(msg)
        self.name = name
        self.rng = rng
        self.p_late = p_late
        self.p_old = p_old
        self.grid_index = 0
        self.last_boundary = -1
        self.last_read = 0
        self._block: list[float] = []
        self._next = 0

    @property
    def stale_channels(self) -> bool:
        """True when the gating applies the strategies' previous values (ros), False for fresh ones."""
        return self.name == 'ros'

    def _draw(self) -> float:
        """The next uniform draw of the model's generator (drawn in blocks: the same sequence, faster)."""
        if self._next >= len(self._block):
            self._block = self.rng.random(DRAW_BLOCK).tolist()
            self._next = 0
        self._next += 1
        return self._block[self._next - 1]

    def _age(self) -> int:
        return 2 if self._draw() < self.p_old else 1

    def first(self) -> TickSlot:
        self.last_boundary, self.last_read = 0, 0
        return TickSlot(0, 0, 'first')

    def grid(self) -> TickSlot:
        self.grid_index += 1
        boundary = STEPS_PER_TICK * self.grid_index
        read = boundary
        if self.name == 'ros':
            draw = self._draw
            boundary += 1 if draw() < self.p_late else 0
            read = boundary + 1 - (2 if draw() < self.p_old else 1)  # (_age, inline: every tick draws one)
        if boundary <= self.last_boundary:  # (max and min, unrolled: every tick)
            boundary = self.last_boundary + 1
        if read < self.last_read:
            read = self.last_read
        if read > boundary:
            read = boundary
        self.last_boundary, self.last_read = boundary, read
        return TickSlot(boundary, read, 'grid')

    def reset(self, teleport_boundary: int) -> TickSlot:
        if self.name == 'ros':
            slot = TickSlot(teleport_boundary + self._age(), teleport_boundary + 1, 'reset')
        else:
            slot = TickSlot(teleport_boundary, teleport_boundary, 'reset')
        self.last_boundary, self.last_read = slot.boundary, slot.read_step
        return slot
