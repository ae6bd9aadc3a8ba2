"""Headless runs: simulator, strategies and gating wired in one process, tick by tick, one run or a batch.

Pure core (numpy, pybullet through :mod:`navstrat_sim.simulator`; no rospy,
no messages, no matplotlib). It runs the very objects the nodes run:
:class:`~navstrat_sim.simulator.Simulator` (what ``simu_fastsim`` steps),
:class:`~navigation_strategies.core.strategies.WallFollower` and
:class:`~navigation_strategies.core.strategies.RadarGuidance` (what
``wall_follower`` / ``radar_guidance`` call), and
:class:`~navigation_strategies.core.trials.TrialRunner` fed through
:class:`~navigation_strategies.core.sensing.SensorLatch` (what
``strategy_gating`` does), with the same generator seeding as the gating
node (``np.random.default_rng(seed)``), so the gating's draws are the same
sequence.

Timeline
========

Steps are numbered 1, 2, ...; one step is 1/30 s of simulated time. The
*boundary* k is the moment after step k (boundary 0: the start). After each
step the simulator publishes what it senses at its new pose (laser, radar,
odometry) and the bumpers of that step. A tick at boundary k has the sim time
``now = k / 30``; the wheel speeds it decides are applied from step k + 1
until the next tick's speeds take over. A node that *reads step s* uses the
laser, radar and pose published after step s, and the bumpers OR-ed over every
step since its previous read (one latch for the gating, one for the two
strategies, as each node has its own subscribers).

Timing models (``timing``; docs/timing.md): :mod:`navigation_strategies.engine.timing`
(``lockstep``: 3 steps per tick, fresh data; ``ros``: the graph's seeded asynchrony). All three
nodes share the tick's draws (the sim publishes every sensor at once, and the nodes' grids
coincide), so one laser scan serves a tick.

Trial ends and resets (both models mirror ``gating_node``): at the tick where
the trial ends, the speeds become 0 and the robot is teleported at that
boundary (b). The gating then waits for the first post-teleport sensors and
ticks again at once, outside the grid, with the goal reward: in ``ros`` that
*reset tick* reads step b + 1 and happens at boundary b + age (age drawn as
above), and applies the strategies' latest channel values (computed before the
teleport: the strategies do not tick there); in ``lockstep`` it is at
boundary b itself, reading the post-teleport pose, and the strategies compute
afresh. The grid goes on afterwards (the next grid tick is never before the
boundary after the reset tick). The first tick of a run (boundary 0) reads
step 0 after the start teleport; there the strategies' "previous" values are
those of the same data (the robot has not moved since the teleport).

Values cross the process as they cross the graph: the laser ranges, the
wheel speeds (Channel, Float32) and the teleported pose (Teleport's fields)
as float32, the odometry's pose as float64.

Laser scans are taken only at the steps a node reads (one 200-ray batch per
10 Hz decision, two at a reset); the other steps only move the robot and
latch the bumpers. A scan no decision can need is skipped: when the robot
centre is farther than ``SCAN_SKIP_DISTANCE`` from every wall (the longest
range a strategy or the gating's state tells from the max range, plus a
margin), every range is beyond what any decision compares, so the decisions
get a scan of nothing but ``LASER_MAX_RANGE`` and decide exactly as on the
real one. A scan that is cast looks along each beam only as far as a decision
reads it (``SCAN_REACH``: 13.5 to 58 units, where the real beam goes to 3000);
a beam that meets no wall that near reads ``LASER_MAX_RANGE``, which no
decision tells from its real range. ``skip_far_scans=False`` casts every scan
in full; a run writing a bag always does, the bag holds real scans.

Batches
=======

:class:`HeadlessBatch` advances K runs together, tick by tick (:func:`tick_together`): each run steps its own
robot to the step its tick reads, the round's scans are aimed together and cast in one
``rayTestBatch`` (the robots share one pybullet client: :class:`~navstrat_sim.simulator.Simulator`'s ``shares``),
then each run finishes its tick. The runs share the walls only: each has its generators, timing model, latches,
proximity query and trial bookkeeping, and a ray's hit does not depend on the other rays of its batch, so every
run gives exactly what it gives alone (tests/navigation_strategies/test_batch.py). A run that ends leaves the
batch. One run is a batch of one: :meth:`HeadlessRun.run` and :meth:`HeadlessRun.tick` go through the same code.

Usage::

    run = HeadlessRun(RunInfo('qlearning-s0', 'qlearning', nb_trials=50, seed=0), timing='ros')
    result = run.run()            # a RunResult: trials, Q-values, sim time, wall time
    with HeadlessBatch.of([RunInfo(f'qlearning-s{s}', 'qlearning', nb_trials=50, seed=s) for s in range(8)]) as batch:
        results = batch.run()     # one RunResult per run, each as that run alone
    results_csv.write_run_outputs('results', run.info, result.trials, result.q_values)  # (io, above this layer)
"""

from __future__ import annotations

import functools
import math
import struct
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from navstrat_sim import STEP_DT
from navstrat_sim.contract import LASER_BEAMS, LASER_MAX_RANGE
from navigation_strategies.core.contract import GUIDANCE, STATE_FRONT_SECTOR, STATE_LEFT_SECTOR, STATE_RIGHT_SECTOR, \
    STATE_WALL_THRESHOLD, WALL_FOLLOWER
from navigation_strategies.core.gating import QTable
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.core.sensing import SensorLatch
from navigation_strategies.core.strategies import DECISIVE_RANGES, RadarGuidance, WallFollower
from navigation_strategies.core.trials import TickOutcome, TrialRunner, later_start_refused, validate_run
from navigation_strategies.engine.timing import P_LATE, P_OLD, TickSlot, TimingModel, check_timing

STOP_CHECK_TICKS = 50  # ticks between two polls of the stop request (worker processes)
# Farther than this from every wall, no range of the scan can change a decision (float32 ranges and the two
# geometry queries, rays on a mesh and closest points on boxes, agree far better than the margin).
SCAN_SKIP_MARGIN = 0.5


def scan_reach(decisive: np.ndarray = DECISIVE_RANGES) -> np.ndarray:
    """How far each beam looks for strategies whose decisions compare ranges up to ``decisive`` (per beam)."""
    reach = np.array(decisive, dtype=float)
    for sector in (STATE_RIGHT_SECTOR, STATE_FRONT_SECTOR, STATE_LEFT_SECTOR):
        reach[sector.beams] = np.maximum(reach[sector.beams], STATE_WALL_THRESHOLD)
    reach += SCAN_SKIP_MARGIN
    reach.setflags(write=False)
    return reach


#: How far each beam of a scan looks: the longest range any decision reads on that beam (a strategy's or the
#: gating's state), plus the margin; beyond it the beam reads the max range, which no decision tells apart.
SCAN_REACH = scan_reach()
SCAN_SKIP_DISTANCE = float(SCAN_REACH.max())
FAR_SCAN = np.full(LASER_BEAMS, LASER_MAX_RANGE)  # what the decisions read when the scan is skipped
FAR_SCAN.setflags(write=False)

#: An immobile contact episode: at least this many consecutive ticks in which the simulator rejected every step.
CONTACT_EPISODE_TICKS = 5


def import_simulator():
    """:mod:`navstrat_sim.simulator`, imported at first use (it loads pybullet, silencing its build banner)."""
    import navstrat_sim.simulator as simulator  # noqa: PLC0415

    return simulator


_FLOAT32 = struct.Struct('f')


def _float32(value: float) -> float:
    """The value as a float32 message field carries it."""
    return _FLOAT32.unpack(_FLOAT32.pack(value))[0]


_CHANNEL_SPEEDS: dict[tuple[float, float], tuple[float, float]] = {}  # the strategies' few speed pairs, as float32
_CHANNEL_SPEEDS_MAX = 4096  # (a bound: the pairs of the rules are a handful, but the Wheels env's are any)


def _channel_speeds(speeds: tuple[float, float]) -> tuple[float, float]:
    """A strategy's wheel speeds as the Channel message's float32 fields carry them (the pairs seen kept)."""
    rounded = _CHANNEL_SPEEDS.get(speeds)
    if rounded is None:
        rounded = (_float32(speeds[0]), _float32(speeds[1]))
        if len(_CHANNEL_SPEEDS) < _CHANNEL_SPEEDS_MAX and speeds[0] and speeds[1]:  # (0.0 == -0.0: zeros not kept)
            _CHANNEL_SPEEDS[speeds] = rounded
    return rounded


class HeadlessError(ValueError):
    """A headless run that cannot be set up (bad timing model, world, start pose)."""


class BatchSetupError(HeadlessError):
    """Run ``index`` of a batch cannot be set up: ``error`` (also the ``__cause__``) says why."""

    def __init__(self, index: int, run_id: str, error: BaseException) -> None:
        super().__init__(f'run {run_id}: {error}')
        self.index, self.run_id, self.error = index, run_id, error

    def __reduce__(self):  # (from a worker process: an exception pickles its arguments)
        return type(self), (self.index, self.run_id, self.error)


def check_starts(world, later_start: tuple[float, float] | None = None) -> None:
    """HeadlessError unless a simulator of ``world`` places the robot at its start and, if given, at ``later_start``
    (a run refused at start, not after its first trial)."""
    simulator = import_simulator()
    try:
        sim = simulator.Simulator(world)
    except simulator.SimulatorError as err:
        raise HeadlessError(str(err)) from err
    with sim:
        if later_start is not None and not sim.pose_is_free(*later_start):
            raise HeadlessError(later_start_refused(later_start))


class TickTrace(NamedTuple):
    """One tick as the headless runner did it (for tests and debugging)."""

    slot: TickSlot
    now: float
    x: float
    y: float
    state: str
    bumpers: tuple[bool, bool]
    outcome: TickOutcome
    channels: tuple[tuple[float, float], tuple[float, float]] | None  # values computed at this tick (None: no strategy tick)
    speeds: tuple[float, float]  # applied from the next step


class ContactEpisode(NamedTuple):
    """Consecutive ticks (``CONTACT_EPISODE_TICKS`` or more) in which the simulator rejected every step.

    The robot stays at (x, y) meanwhile; ``strategy`` (WALL_FOLLOWER / GUIDANCE) is the one whose command was
    rejected at the episode's first tick; ``start`` is the run's sim time (s) of that tick.
    """

    trial: int
    start: float
    ticks: int
    x: float
    y: float
    strategy: int


@dataclass
class RunResult:
    """What a headless run produced.

    ``info``: the run's settings as asked (what names it and keys its sweep record); ``used_info``: as run,
    with the goal radius actually used (the world file's when ``info`` left it unset).
    """

    info: RunInfo
    timing: str
    trials: list[TrialRecord]
    q_values: dict[str, tuple[float, float]] | None
    sim_time: float  # s simulated
    wall_time: float  # s of wall time
    ticks: int
    scans: int  # laser batches cast
    interrupted: bool = False
    used_info: RunInfo | None = None
    skipped_scans: int = 0  # scans no decision needed (robot far from every wall), not cast

    def __post_init__(self) -> None:
        if self.used_info is None:
            self.used_info = self.info
    #: the run's immobile contact episodes (None: not recorded, e.g. a sweep record written before they were)
    contact_episodes: list[ContactEpisode] | None = None

    @property
    def complete(self) -> bool:
        return len(self.trials) >= self.info.nb_trials and not self.interrupted

    @property
    def speed(self) -> float:
        """Simulated seconds per wall second."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float('inf')


@dataclass
class HeadlessRun:
    """One run of ``info`` under a timing model; :meth:`run` runs it to the end (or until stopped).

    ``trace``: called with a :class:`TickTrace` after every tick. ``bag``: a
    :class:`~navigation_strategies.io.bag_writer.RunBagWriter` (opened) that
    receives the live topics (every scan is then cast). ``on_trial``: called
    with each finished :class:`TrialRecord`. ``should_stop``: polled every
    ``STOP_CHECK_TICKS`` ticks; True ends the run early (``interrupted``).
    ``skip_far_scans``: False casts every scan, every beam to the max range (same results, slower).
    """

    info: RunInfo
    timing: str = 'ros'
    trace: Callable[[TickTrace], None] | None = None
    bag: object | None = None
    on_trial: Callable[[TrialRecord], None] | None = None
    should_stop: Callable[[], bool] | None = None
    world: object | None = None
    p_late: float = P_LATE
    p_old: float = P_OLD
    skip_far_scans: bool = True
    _sim: object | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        from navstrat_sim.world import WorldError, load_world  # noqa: PLC0415

        simulator = import_simulator()
        Simulator, SimulatorError = simulator.Simulator, simulator.SimulatorError  # noqa: N806

        check_timing(self.timing, HeadlessError)  # before the world is loaded and the simulator started
        if self.info.timing != self.timing:  # the run info (and a --bag's run_info) says how the run was timed
            self.info = replace(self.info, timing=self.timing)
        validate_run(self.info)
        if self.world is None:
            try:
                self.world = load_world(self.info.world)
            except WorldError as err:
                raise HeadlessError(str(err)) from err
        seed = int(self.info.seed)
        self.runner = TrialRunner(self.info, self.world.goal, self.world.start, np.random.default_rng(seed),
                                  world_goal_radius=self.world.goal_radius, world_later_start=self.world.later_start)
        self.model = TimingModel(self.timing, np.random.default_rng([seed, 1]) if self.timing == 'ros' else None,
                                 self.p_late, self.p_old)
        try:
            self.sim = self._sim or Simulator(self.world, laser_threads=1)
        except SimulatorError as err:
            raise HeadlessError(str(err)) from err
        if not self.sim.pose_is_free(*self.runner.later_start):
            if self._sim is None:
                self.sim.close()
            raise HeadlessError(later_start_refused(self.runner.later_start))
        self.wall_follower = WallFollower(self.info.wall_follower, side_beams=self.info.side_beams,
                                          rules=self.info.wall_rules)
        self.guidance = RadarGuidance(self.info.guidance_rules)
        self.gating_latch = SensorLatch(self.info.bumper_reading)
        self.strategy_latch = SensorLatch(self.info.bumper_reading)
        self._latest_bumpers = self.gating_latch.latest
        self._step_bumpers = (False, False)  # bumper_reading latest: the bumpers of the last step
        self.q_record = QTable()
        self.speeds = (0.0, 0.0)
        self.channels: tuple[tuple[float, float], tuple[float, float]] | None = None
        self.ticks = 0
        self.scans = 0
        self.applied: list | None = None  # the channel values the last tick's gating applied
        self.perception = None  # what the last tick's gating read
        self.skipped_scans = 0
        self.busy_time = 0.0  # s of wall time of this run's ticks in :meth:`run` (its share of a batch's rounds)
        reach = scan_reach(self.wall_follower.decisive_ranges)  # SCAN_REACH with the default rules and side beams
        self._skip_distance = float(reach.max()) if self.skip_far_scans and self.bag is None else None
        self._reach = reach if self._skip_distance is not None else None
        self._sensed_step = -1
        self._pending: tuple[int, list[int]] | None = None  # the step and radar of the scan aimed, not delivered
        self._sensed_pose = (math.nan, math.nan)
        self._sensed_theta = 0.0
        self.contact_episodes: list[ContactEpisode] = []
        self._moved = True  # some step since the previous tick moved the robot
        self._tick_step = 0  # the simulator's step count at the previous tick
        self._action = WALL_FOLLOWER  # the strategy applied since the previous tick
        self._stuck: list = [0, 0, 0.0, 0.0, 0.0, 0]  # ticks, trial, start, x, y, strategy of the immobile stretch

    def close(self) -> None:
        self.sim.close()

    # -- the simulator side ----------------------------------------------------------

    def _advance(self, to_step: int) -> None:
        """Steps the simulator with the current speeds up to step ``to_step``, latching the bumpers."""
        sim = self.sim
        left, right = self.speeds
        bag = self.bag
        # bumper_reading latest: nothing is OR-ed; the tick gives the latches the bumpers of the step it reads.
        latches = () if self._latest_bumpers else (self.gating_latch, self.strategy_latch)
        if bag is None:  # (the steps in one call: the latches OR the bumpers, so they take them OR-ed once)
            moved, left_bumper, right_bumper, result = sim.drive(left, right, to_step - sim.steps)
            if result is not None:
                self._moved |= moved
                if left_bumper or right_bumper:
                    for latch in latches:
                        latch.on_bumpers(left_bumper, right_bumper)
                self._step_bumpers = (bool(result[1]), bool(result[2]))
            return
        result = None
        while sim.steps < to_step:  # (a bag records every step's odometry and bumpers)
            result = sim.step(left, right)
            if result[0]:
                self._moved = True
            if result[1] or result[2]:
                for latch in latches:
                    latch.on_bumpers(result[1], result[2])
            t = sim.steps * STEP_DT
            bag.odom(t, *sim.pose)
            bag.bumpers(t, result[1], result[2])
        if result is not None:
            self._step_bumpers = (bool(result[1]), bool(result[2]))

    def _aim(self, step: int) -> bool:
        """The scan of the sensor messages published after ``step`` (the simulator is there): True if its rays are
        to be cast (with the batch's, :func:`tick_together`), False if there is no scan or it is skipped;
        :meth:`_sense` delivers it."""
        if step == self._sensed_step:
            self._pending = None
            return False
        sim = self.sim
        cast = True
        if self._skip_distance is not None and sim.clear_of_walls(self._skip_distance):
            self.skipped_scans += 1
            cast = False
        else:
            self.scans += 1
        x, y, theta = sim.pose
        self._pending = (step, sim.radar())
        self._sensed_step, self._sensed_pose, self._sensed_theta = step, (x, y), theta
        return cast

    def _sense(self, laser: np.ndarray | None) -> None:
        """The aimed scan's messages into both latches (``laser``: its cast ranges as the LaserScan carries them;
        None: the far scan)."""
        if self._pending is None:
            return
        step, radar = self._pending
        if laser is None:
            laser = FAR_SCAN
        stamp = step * STEP_DT
        for latch in (self.gating_latch, self.strategy_latch):
            latch.on_laser(laser, stamp)
            latch.on_radar(radar)
        if self.bag is not None:
            self.bag.laser(stamp, laser)
            self.bag.radars(stamp, radar)

    def _teleport(self, pose) -> None:
        # The Teleport service's fields are float32: the graph's simulator gets the pose rounded so.
        pose = type(pose)(*(_float32(value) for value in pose))
        if not self.sim.teleport(pose.x, pose.y, pose.theta):
            msg = f'the simulator refused the start pose ({pose.x:g}, {pose.y:g})'
            raise HeadlessError(msg)
        self._sensed_step = -1  # (the simulator publishes the new pose after its next step, as simu_fastsim does)
        self._step_bumpers = (False, False)  # a teleport is no contact

    # -- the nodes' side -------------------------------------------------------------------

    def _strategies_tick(self, now: float) -> list:
        """The strategy nodes' tick: both read their latch; returns [wall follower speeds, guidance speeds or None].

        The wall follower has a memory, so it computes at every tick; the
        guidance is a pure function of the perception, so without a bag its
        values are computed only if the gating applies them (``_channel``).
        """
        perception = self.strategy_latch.read()
        values = [self.wall_follower.command(perception), None, perception]
        if self.bag is not None:
            values[GUIDANCE] = self.guidance.command(perception)
            for index in (WALL_FOLLOWER, GUIDANCE):
                self.bag.channel(now, index, True, *values[index])
        return values

    def _channel(self, values: list, action: int) -> tuple[float, float]:
        """The speeds of channel ``action`` as the gating receives them (Channel's fields are float32)."""
        speeds = values[action]
        if speeds is None:
            speeds = values[action] = self.guidance.command(values[2])
        return _channel_speeds(speeds)

    def _track_contact(self, now: float) -> None:
        """Extends or ends the current immobile stretch with the steps since the previous tick."""
        stuck = self._stuck
        if not self._moved and self.sim.steps > self._tick_step:
            if stuck[0] == 0:
                x, y, _ = self.sim.pose
                stuck[1:] = [len(self.runner.trials) + 1, now, x, y, self._action]
            stuck[0] += 1
        else:
            self._end_contact()
        self._moved = False
        self._tick_step = self.sim.steps

    def _end_contact(self) -> None:
        stuck = self._stuck
        if stuck[0] >= CONTACT_EPISODE_TICKS:
            ticks, trial, start, x, y, strategy = stuck
            self.contact_episodes.append(ContactEpisode(trial, start, ticks, x, y, strategy))
        stuck[0] = 0

    def _begin_tick(self, slot: TickSlot) -> bool:
        """A tick's first half: the simulator up to the step it reads; True if that step's scan is to be cast (see
        :meth:`_aim`)."""
        self._advance(slot.read_step)
        return self._aim(slot.read_step)

    def _end_tick(self, slot: TickSlot, laser: np.ndarray | None) -> TickOutcome:
        """A tick's second half, with its scan's ranges (float32 values, as :func:`tick_together` gives them): the
        sensors, the simulator up to the boundary, the strategies and the gating."""
        boundary, read_step, kind = slot
        self._sense(laser)
        read_bumpers = self._step_bumpers  # bumper_reading latest: the messages of the step the nodes read
        x, y = self._sensed_pose
        self._advance(boundary)
        if self._latest_bumpers:
            for latch in (self.gating_latch, self.strategy_latch):
                latch.on_bumpers(*read_bumpers)
        now = boundary * STEP_DT
        self._track_contact(now)
        stale = self.model.stale_channels
        if kind == 'reset':
            self.gating_latch.read()  # bumpers from before the reset belong to the old trial (gating_node)
        fresh = None
        if kind != 'reset' or not stale:
            fresh = self._strategies_tick(now)
            if self.channels is None or not stale:
                self.channels = fresh
        applied = self.channels
        perception = self.gating_latch.read()
        outcome = self.runner.tick(now, x, y, perception)
        self.ticks += 1
        bag = self.bag
        if outcome.updates:
            for update in outcome.updates:
                self.q_record.record_update(update.state, update.action, update.next_state, update.value)
                if bag is not None:
                    bag.q_update(now, update.state, update.action, update.value, next_state=update.next_state,
                                 reward=update.reward, delta=update.delta)
        if outcome.choice is not None:
            self.q_record.record_choice(outcome.choice.state)
            if bag is not None:
                bag.choice(now, outcome.choice.strategy, outcome.choice.state)
        if outcome.trial_end is not None or outcome.done:
            self._end_contact()  # an episode ends with its trial
        if outcome.trial_end is not None:
            if bag is not None:
                bag.trial(now, outcome.trial_end)
            if self.on_trial is not None:
                self.on_trial(outcome.trial_end)
            self.speeds = (0.0, 0.0)
        elif outcome.done:
            self.speeds = (0.0, 0.0)
        else:
            self.speeds = self._channel(applied, outcome.action)
            self._action = outcome.action
        self.applied, self.perception = applied, perception  # for steer() and the envs' observations
        if stale and fresh is not None:
            self.channels = fresh  # what the gating will apply at its next tick
        if bag is not None:
            bag.speeds(now, *self.speeds)
        if self.trace is not None:
            computed = None
            if fresh is not None:
                computed = (self._channel(fresh, WALL_FOLLOWER), self._channel(fresh, GUIDANCE))
            self.trace(TickTrace(slot, now, x, y, outcome.state, (perception.left_bumper, perception.right_bumper),
                                 outcome, computed, self.speeds))
        return outcome

    # -- one tick at a time (run() below, and the Gymnasium environments) ---------------------

    def start(self) -> TickSlot:
        """Teleports the robot to the first trial's start; returns the slot of the run's first tick."""
        self._teleport(self.runner.begin(0.0))
        return self.model.first()

    def tick(self, slot: TickSlot) -> TickOutcome:
        """Runs the tick of ``slot``: the simulator up to it, the sensors, the strategies and the gating (a batch
        of one: :func:`tick_together`)."""
        return tick_together([self], [slot])[0]

    def next_slot(self, outcome: TickOutcome) -> TickSlot | None:
        """The slot of the tick after the one that gave ``outcome`` (None: the run is done).

        After a trial's last tick, this is where the robot is teleported to
        the next trial's start.
        """
        if outcome.done:
            return None
        if outcome.reset_pose is not None:
            self._teleport(outcome.reset_pose)
            return self.model.reset(self.sim.steps)
        return self.model.grid()

    def steer(self, action: int) -> None:
        """Makes strategy ``action`` drive from the last tick on, instead of the one its gating chose."""
        self.speeds = self._channel(self.applied, action)

    def _prepare(self) -> None:
        """Before the first tick of :meth:`run`: a bag records real scans at every step (it may be set after
        __init__), and its run info first."""
        if self.bag is not None:
            self._skip_distance = self._reach = None
            self.bag.run_info(0.0, self.runner.info)  # the settings used (the world's goal radius if unset)

    def result(self, interrupted: bool = False) -> RunResult:
        """What the run produced so far."""
        q_values = self.q_record.q_values() if self.info.gating_type == 'qlearning' else None
        return RunResult(self.info, self.timing, list(self.runner.trials), q_values, self.sim.time, self.busy_time,
                         self.ticks, self.scans, interrupted, self.runner.info, self.skipped_scans,
                         list(self.contact_episodes))

    def run(self) -> RunResult:
        """Runs the trials; Ctrl-C (KeyboardInterrupt) or ``should_stop`` end it early, trials so far kept (a batch
        of one: :class:`HeadlessBatch`)."""
        return HeadlessBatch([self]).run()[0]


def tick_together(runs: Sequence[HeadlessRun], slots: Sequence[TickSlot]) -> list[TickOutcome]:
    """One tick of each run at its slot (runs sharing one pybullet client); their outcomes.

    Each run first steps its simulator up to the step its tick reads; the scans of that step that are to be cast
    are aimed together (:func:`~navstrat_sim.simulator.aim_scans`) and cast in one ray batch
    (:func:`~navstrat_sim.simulator.cast_scans`); then each run finishes its tick. A run's tick does exactly what it
    does alone: the runs share the geometry only, a ray's hit does not depend on the other rays of its batch, and
    each robot's rays are computed as its own scan's would be.
    """
    casting = [run._begin_tick(slot) for run, slot in zip(runs, slots)]
    scanned = [run for run, cast in zip(runs, casting) if cast]
    lasers = iter(())
    if scanned:
        simulator = import_simulator()
        ranges = simulator.cast_scans(simulator.aim_scans([run.sim for run in scanned], [run._reach for run in scanned]))
        lasers = iter(ranges.astype(np.float32).astype(float))  # LaserScan.ranges is float32[]; the latch holds float
    return [run._end_tick(slot, next(lasers) if cast else None) for run, slot, cast in zip(runs, slots, casting)]


class HeadlessBatch:
    """K runs advancing tick by tick together in one process: one ray batch per tick for every run's scans.

    The runs (:class:`HeadlessRun`) must share one simulator client: build them with :meth:`of`, or each with
    ``_sim=Simulator(world, shares=...)``. Each keeps its own generators, timing model, trial bookkeeping and
    outputs (its ``on_trial``, ``should_stop``, ``bag``); a run that ends (or is stopped) leaves the batch, and
    :meth:`run` returns every run's :class:`RunResult`, in order, as each alone would have (a batch of one is
    :meth:`HeadlessRun.run`). Closing the batch closes every run's simulator.
    """

    def __init__(self, runs: Sequence[HeadlessRun]) -> None:
        if not runs:
            msg = 'a batch needs at least one run'
            raise HeadlessError(msg)
        client = runs[0].sim._client
        for run in runs[1:]:
            if run.sim._client != client:
                msg = f'run {run.info.run_id} does not share the simulator of {runs[0].info.run_id} (build the batch with HeadlessBatch.of)'
                raise HeadlessError(msg)
        self.runs = list(runs)

    @classmethod
    def of(cls, infos: Sequence[RunInfo], timing: str | Sequence[str] = 'ros', *, worlds=None,
           on_trial: Callable[[int, TrialRecord], None] | None = None,
           should_stop: Callable[[], bool] | None = None, **options) -> HeadlessBatch:
        """A batch of runs of ``infos`` (one timing model, or one per run), their worlds loaded from the infos
        unless given (``worlds``: one per run), on one simulator client. ``on_trial(index, trial)``: each run's
        finished trials. :class:`BatchSetupError` (a HeadlessError naming the run, with the run's own error) if a
        run cannot be set up, or if its world differs from the first run's in geometry (walls, pieces, field size;
        goals and starts may differ)."""
        from navstrat_sim.world import WorldError, load_world  # noqa: PLC0415

        simulator = import_simulator()
        timings = [timing] * len(infos) if isinstance(timing, str) else list(timing)
        worlds = list(worlds) if worlds is not None else [None] * len(infos)
        if not (len(timings) == len(worlds) == len(infos)):
            msg = 'a batch needs one timing model and one world per run'
            raise HeadlessError(msg)
        runs: list[HeadlessRun] = []
        loaded: dict[str, object] = {}  # each world of the infos loaded once (a bitmap world takes a good part of a short run)
        index = 0
        try:
            for index, (info, run_timing, world) in enumerate(zip(infos, timings, worlds)):  # noqa: B007 - the except's
                check_timing(run_timing, HeadlessError)
                if world is None:
                    if info.world not in loaded:
                        try:
                            loaded[info.world] = load_world(info.world)
                        except WorldError as err:
                            raise HeadlessError(str(err)) from err
                    world = loaded[info.world]
                sim = None
                if runs:
                    first = runs[0]
                    if not world.same_geometry(first.world):
                        msg = (f'the runs of one batch share one world geometry: {info.run_id}\'s world '
                               f'{world.source or world.name} has other walls than {first.info.run_id}\'s '
                               f'{first.world.source or first.world.name}')
                        raise HeadlessError(msg)
                    try:
                        sim = simulator.Simulator(world, laser_threads=1, shares=first.sim)
                    except simulator.SimulatorError as err:
                        raise HeadlessError(str(err)) from err
                trial_hook = None if on_trial is None else functools.partial(on_trial, index)
                try:
                    run = HeadlessRun(info, run_timing, world=world, on_trial=trial_hook, should_stop=should_stop,
                                      _sim=sim, **options)
                except BaseException:
                    if sim is not None:
                        sim.close()
                    raise
                runs.append(run)
        except BaseException as err:  # the runs built so far let go of their clients; an error names its run
            for run in runs[::-1]:
                run.close()
            if isinstance(err, Exception):
                raise BatchSetupError(index, infos[index].run_id, err) from err
            raise
        return cls(runs)

    def close(self) -> None:
        for run in self.runs[::-1]:  # the runs sharing the first one's client first
            run.close()

    def __enter__(self) -> HeadlessBatch:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def run(self) -> list[RunResult]:
        """Runs every run to its end; Ctrl-C (KeyboardInterrupt) ends all, a run's ``should_stop`` that run, each
        with its trials so far."""
        runs = self.runs
        results: list[RunResult | None] = [None] * len(runs)
        active = list(range(len(runs)))
        slots: dict[int, TickSlot] = {}
        clock = time.perf_counter
        try:
            for index in active:
                run = runs[index]
                start = clock()
                run._prepare()
                slots[index] = run.start()
                run.busy_time += clock() - start
            while active:
                start = clock()
                going = [runs[i] for i in active]
                outcomes = tick_together(going, [slots[i] for i in active])
                still, ended = [], []
                for index, outcome in zip(active, outcomes):
                    run = runs[index]
                    slot = run.next_slot(outcome)
                    if slot is None:
                        ended.append((index, False))
                    elif (run.should_stop is not None and run.ticks % STOP_CHECK_TICKS == 0
                          and run.should_stop()):
                        ended.append((index, True))
                    else:
                        slots[index] = slot
                        still.append(index)
                share = (clock() - start) / len(going)  # (each run's wall time: its share of the rounds it was in)
                for run in going:
                    run.busy_time += share
                for index, interrupted in ended:
                    results[index] = runs[index].result(interrupted)
                active = still
        except KeyboardInterrupt:
            for index in active:
                if results[index] is None:
                    results[index] = runs[index].result(interrupted=True)
        return results
