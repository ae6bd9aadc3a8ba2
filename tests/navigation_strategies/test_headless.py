"""The headless runner: determinism, the node wiring's decisions under lockstep, the ros timing model, bags."""

from __future__ import annotations

import math
from collections import Counter
from types import SimpleNamespace

import numpy as np
import pytest

from navigation_strategies.io import results_csv as results
from navigation_strategies.nodes.gating_node import GatingNode
from navigation_strategies.experiments.headless import P_LATE, P_OLD, STEPS_PER_TICK, HeadlessError, HeadlessRun, TimingModel, import_simulator
from navigation_strategies.experiments.specs import RunSpec, run_spec
from navigation_strategies.core.sensing import SensorLatch
from navigation_strategies.core.strategies import RadarGuidance, WallFollower
from navigation_strategies.core.trials import TrialRunner

TINY = dict(trials=3, max_trial_duration=20.0)


def csv_files(directory):
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir()) if p.suffix == '.csv'}


@pytest.mark.parametrize('timing', ['ros', 'lockstep'])
def test_same_seed_gives_identical_csvs_and_another_seed_other_ones(tmp_path, timing):
    spec = RunSpec(gating='qlearning', seed=5, timing=timing, **TINY)
    run_spec(spec, out_dir=tmp_path / 'a')
    run_spec(spec, out_dir=tmp_path / 'b')
    run_spec(spec.with_(seed=6), out_dir=tmp_path / 'c')
    a, b, c = (csv_files(tmp_path / d) for d in 'abc')
    assert len(a) == 5  # Trials, Stats, Bumps, Q-values, TrialDetails
    assert a == b
    assert [n.replace('-s6', '-s5') for n in c] == list(a)
    assert list(c.values()) != list(a.values())


def test_run_ids_name_the_variants():
    assert RunSpec(gating='qlearning', seed=3).run_id == 'qlearning-s3'
    assert RunSpec(gating='randomPersist', seed=0, timing='lockstep', wall_follower='fixed',
                   goal_radius=50).run_id == 'randomPersist-lockstep-fixed-r50-s0'


# --------------------------------------------------------------------------- the node wiring, under lockstep


class NodeWiring:
    """The three nodes as gating_node / strategy_nodes wire them, on one Simulator, ticking in lockstep.

    Every simulation step "publishes" to the subscribers of each node (one
    SensorLatch each, fed as ``subscribe_sensors`` feeds it); every 3 steps
    the two strategy nodes run their loop body and publish a channel, then the
    gating node runs ``GatingNode.run``'s loop body (``channel_speeds`` is the
    node's own method). A trial end teleports and ticks again at once on the
    post-teleport sensors (``do_teleport`` then ``continue``); in lockstep every
    node acts on that fresh data.
    """

    def __init__(self, info):
        from navstrat_sim.world import load_world

        simulator = import_simulator()
        world = load_world()
        self.sim = simulator.Simulator(world, laser_threads=1)
        self.info = info
        self.runner = TrialRunner(info, world.goal, world.start, np.random.default_rng(info.seed))
        self.latches = {'gating': SensorLatch(), 'wall_follower': SensorLatch(), 'radar_guidance': SensorLatch()}
        self.strategies = {'wall_follower': WallFollower(info.wall_follower), 'radar_guidance': RadarGuidance()}
        self.pose = None
        self.last_step = (False, False)
        self.speeds = (0.0, 0.0)
        self.decisions = []
        self.q_record = results.QTable()
        # the bits of GatingNode that channel_speeds uses
        self.gating = SimpleNamespace(channels=[None, None], _stale_warned=[False, False],
                                      rospy=SimpleNamespace(logwarn=lambda *a: None))

    def publish(self):
        laser, radar = self.sim.laser(), self.sim.radar()
        for latch in self.latches.values():
            latch.on_laser(np.asarray(laser, dtype=np.float32), self.sim.time)
            latch.on_radar(radar)
            latch.on_bumpers(left=self.last_step[0])
            latch.on_bumpers(right=self.last_step[1])
        self.pose = self.sim.pose[:2]

    def step(self):
        result = self.sim.step(*self.speeds)
        self.last_step = (result.left_bumper, result.right_bumper)
        self.publish()

    def strategy_tick(self, now):
        for index, name in enumerate(('wall_follower', 'radar_guidance')):
            latch = self.latches[name]
            if latch.ready() and not latch.stale(now):
                left, right = self.strategies[name].command(latch.read())
                msg = SimpleNamespace(activated=True, speed_left=float(np.float32(left)),
                                      speed_right=float(np.float32(right)))  # Channel's float32 fields
            else:
                msg = SimpleNamespace(activated=False, speed_left=0.0, speed_right=0.0)
            self.gating.channels[index] = (msg, now)

    def teleport(self, pose):
        assert self.sim.teleport(pose.x, pose.y, pose.theta)
        self.last_step = (False, False)
        self.publish()
        self.latches['gating'].read()

    def run(self):
        self.teleport(self.runner.begin(0.0))
        while True:
            now = self.sim.time
            self.strategy_tick(now)
            outcome = self.runner.tick(now, *self.pose, self.latches['gating'].read())
            for update in outcome.updates:
                self.q_record.record_update(update.state, update.action, update.next_state, update.value)
            if outcome.choice is not None:
                self.q_record.record_choice(outcome.choice.state)
            if outcome.done:
                self.decisions.append((round(now, 9), outcome, None))
                break
            if outcome.reset_pose is not None:
                self.speeds = (0.0, 0.0)
                self.decisions.append((round(now, 9), outcome, self.speeds))
                self.teleport(outcome.reset_pose)
                continue
            self.speeds = GatingNode.channel_speeds(self.gating, outcome.action, now)
            self.decisions.append((round(now, 9), outcome, self.speeds))
            for _ in range(STEPS_PER_TICK):
                self.step()
        self.sim.close()
        return self


@pytest.mark.parametrize('gating', ['qlearning', 'randomPersist'])
def test_headless_lockstep_takes_the_node_wirings_decisions(gating):
    # A large goal radius so that goals, resets and the goal reward happen in a few seconds.
    spec = RunSpec(gating=gating, seed=2, timing='lockstep', trials=4, max_trial_duration=12.0, goal_radius=280.0)
    info = spec.run_info()
    nodes = NodeWiring(info).run()

    traces = []
    run = HeadlessRun(info, 'lockstep', trace=traces.append)
    result = run.run()
    run.close()
    headless = [(round(t.now, 9), t.outcome, None if t.outcome.done else t.speeds) for t in traces]

    assert len(headless) == len(nodes.decisions) > 100
    for mine, theirs in zip(headless, nodes.decisions):
        assert mine == theirs
    assert result.trials == nodes.runner.trials
    assert any(not t.timed_out for t in result.trials) and any(t.timed_out for t in result.trials)
    assert result.q_values == (nodes.q_record.q_values() if gating == 'qlearning' else None)


# --------------------------------------------------------------------------- the ros timing model


def test_ros_model_tick_lengths_and_data_ages():
    model = TimingModel('ros', np.random.default_rng([7, 1]))
    slots = [model.first()] + [model.grid() for _ in range(20000)]
    lengths = Counter(b.boundary - a.boundary for a, b in zip(slots, slots[1:]))
    ages = Counter(s.age for s in slots[1:])
    assert set(lengths) == {2, 3, 4}
    total = sum(lengths.values())
    late = P_LATE * (1 - P_LATE)  # late then on time: 2 steps; on time then late: 4
    assert abs(lengths[2] / total - late) < 0.01 and abs(lengths[4] / total - late) < 0.01
    mean = sum(k * v for k, v in lengths.items()) / total
    assert abs(mean - 3.0) < 0.001  # no drift: a fixed grid with jitter
    assert set(ages) == {1, 2} and abs(ages[2] / total - P_OLD) < 0.015
    assert all(b.read_step >= a.read_step for a, b in zip(slots, slots[1:]))


def test_lockstep_model_is_exactly_three_steps_on_fresh_data():
    model = TimingModel('lockstep')
    slots = [model.first()] + [model.grid() for _ in range(100)]
    assert {b.boundary - a.boundary for a, b in zip(slots, slots[1:])} == {3}
    assert {s.age for s in slots} == {1}
    reset = model.reset(30)
    assert (reset.boundary, reset.read_step) == (30, 30)
    assert model.grid().boundary == 3 * 101


def test_ros_model_reset_tick_reads_the_first_post_teleport_step():
    model = TimingModel('ros', np.random.default_rng(0))
    model.first()
    for _ in range(5):
        model.grid()
    reset = model.reset(17)
    assert reset.read_step == 18 and reset.boundary in (18, 19)
    after = model.grid()
    assert after.boundary > reset.boundary and after.read_step >= reset.read_step


def test_headless_ros_run_follows_the_model():
    traces = []
    run = HeadlessRun(RunSpec(gating='qlearning', seed=1, trials=2, max_trial_duration=15.0).run_info(), 'ros',
                      trace=traces.append)
    result = run.run()
    run.close()
    grid = [t for t in traces if t.slot.kind == 'grid']
    assert {t.slot.age for t in grid} == {1, 2}
    lengths = Counter(b.slot.boundary - a.slot.boundary for a, b in zip(traces, traces[1:])
                      if a.slot.kind == b.slot.kind == 'grid')
    assert set(lengths) == {2, 3, 4}
    # The gating applies the strategies' values of the previous tick.
    for previous, tick in zip(traces, traces[1:]):
        if tick.slot.kind == 'grid' and previous.channels is not None and tick.outcome.trial_end is None \
                and not tick.outcome.done:
            assert tick.speeds == previous.channels[tick.outcome.action]
    assert result.scans <= result.ticks + len(result.trials)  # one scan per decision (+ resets)
    assert math.isclose(result.sim_time, run.sim.steps / 30)


# --------------------------------------------------------------------------- errors, interrupts, bags


def test_bad_world_and_timing_are_refused():
    with pytest.raises(HeadlessError, match='timing'):
        HeadlessRun(RunSpec(**TINY).run_info(), 'fast')
    with pytest.raises(HeadlessError, match='cannot read world file'):
        HeadlessRun(RunSpec(world='/nonexistent.yaml', **TINY).run_info(), 'ros')


def test_stop_request_keeps_the_completed_trials(tmp_path):
    calls = []

    def should_stop():
        calls.append(1)
        return len(calls) > 4

    spec = RunSpec(gating='qlearning', seed=0, trials=50, max_trial_duration=6.0)
    result = run_spec(spec, out_dir=tmp_path, should_stop=should_stop)
    assert result.interrupted and 0 < len(result.trials) < 50
    written = results.read_trials_csv(results.output_paths(tmp_path, spec.run_info(), len(result.trials)).trials)
    assert len(written) == len(result.trials)


def test_bag_of_a_headless_run_analyses_to_the_same_csvs(tmp_path):
    from navigation_strategies.io.run_assembly import analyse_bags

    spec = RunSpec(gating='qlearning', seed=3, **TINY)
    bag = tmp_path / f'{spec.run_id}_qlearning.bag'
    result = run_spec(spec, out_dir=tmp_path / 'run', bag_path=bag)
    analysis = analyse_bags([bag])
    assert not [p for p in analysis.problems if p.severity == 'error']
    (run,) = analysis.runs
    assert run.info.run_id == spec.run_id and run.info.seed == 3
    assert [(t.trial, results.truncate(t.duration), t.bumps, t.timed_out) for t in run.trials] == \
        [(t.trial, results.truncate(t.duration), t.bumps, t.timed_out) for t in result.trials]
    results.write_run_outputs(tmp_path / 'bag', run.info, run.trials, run.q_values)
    mine = csv_files(tmp_path / 'run')
    theirs = csv_files(tmp_path / 'bag')
    assert theirs == {name: data for name, data in mine.items() if 'TrialDetails' not in name}


def _contact_episodes_from(steps: list[bool], boundaries: list[tuple[int, int]], min_ticks: int) -> list[tuple]:
    """Independent reading of the episodes: (trial, first tick's boundary, ticks) of every stretch of
    ``min_ticks`` or more consecutive ticks whose steps since the previous tick were all rejected."""
    found, stretch, previous = [], [], 0
    for trial, boundary in boundaries:
        moved = steps[previous:boundary]
        if moved and not any(moved):
            stretch.append((trial, boundary))
        else:
            if len(stretch) >= min_ticks:
                found.append((stretch[0][0], stretch[0][1], len(stretch)))
            stretch = []
        previous = max(previous, boundary)
    return found


def test_immobile_contact_episodes_are_the_stretches_of_ticks_with_every_step_rejected(tmp_path):
    from navigation_strategies.experiments.headless import CONTACT_EPISODE_TICKS
    from navigation_strategies.experiments.sweep import load_record, save_record
    from navstrat_sim.world import load_world

    simulator = import_simulator()
    steps: list[bool] = []

    class LoggedSimulator(simulator.Simulator):  # the real simulator; it only notes whether each step moved
        def step(self, left, right):
            result = super().step(left, right)
            steps.append(bool(result.moved))
            return result

    ticks: list = []
    spec = RunSpec(gating='randomPersist', trials=10, seed=0, max_trial_duration=300.0)
    sim = LoggedSimulator(load_world('entonnoir'), laser_threads=1)
    run = HeadlessRun(spec.run_info(), timing='ros', _sim=sim, trace=ticks.append)
    result = run.run()
    sim.close()
    # the trial of each tick: ticks after a trial's end belong to the next trial
    boundaries, trial = [], 1
    for tick in ticks:
        boundaries.append((trial, tick.slot.boundary))
        if tick.outcome.trial_end is not None:
            trial += 1
    expected = _contact_episodes_from(steps, boundaries, CONTACT_EPISODE_TICKS)
    assert expected, 'this run (randomPersist, seed 0) has an immobile episode'
    assert [(e.trial, round(e.start * 30), e.ticks) for e in result.contact_episodes] == expected
    for episode in result.contact_episodes:
        assert episode.strategy in (0, 1)
    # and a sweep record keeps them
    path = tmp_path / 'run.json'
    save_record(path, result)
    assert load_record(path).contact_episodes == result.contact_episodes


def test_a_sweep_record_without_contact_episodes_loads_with_none(tmp_path):
    import json

    from navigation_strategies.experiments.sweep import load_record, save_record

    result = run_spec(RunSpec(gating='wallFollower', trials=1, seed=0, max_trial_duration=2.0))
    path = tmp_path / 'run.json'
    save_record(path, result)
    record = json.loads(path.read_text())
    del record['contact_episodes']  # a record written before the field existed
    path.write_text(json.dumps(record))
    loaded = load_record(path)
    assert loaded is not None and loaded.trials == result.trials
    assert loaded.contact_episodes is None
