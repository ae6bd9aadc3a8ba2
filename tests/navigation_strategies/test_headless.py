"""The headless runner: determinism, the node wiring's decisions under lockstep, the ros timing model, bags."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from collections import Counter

import numpy as np
import pytest

from navigation_strategies.core.contract import PROFILES

from navigation_strategies.io import results_csv as results
from navigation_strategies.nodes.gating_node import ChannelMessage, GatingNode, Outputs
from navigation_strategies.nodes.strategy_nodes import strategy_tick
from navigation_strategies.engine.run import HeadlessError, HeadlessRun, import_simulator
from navigation_strategies.engine.timing import P_LATE, P_OLD, TimingModel
from navstrat_sim.contract import STEPS_PER_TICK
from navigation_strategies.experiments.specs import RunSpec, run_spec
from navigation_strategies.core.sensing import SensorLatch
from navigation_strategies.core.strategies import RadarGuidance, WallFollower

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


# --------------------------------------------------------------------------- the real nodes, under lockstep


class LockstepGraph:
    """The ROS graph around the real nodes' logic, on one Simulator, every node ticking in lockstep.

    What is faked is the transport only: every simulation step "publishes" the
    sensors to each node's subscribers (the gating node's latch and odometry
    callback, one latch per strategy node, fed as ``subscribe_sensors`` feeds
    them); every 3 steps the two strategy nodes do their tick
    (``strategy_nodes.strategy_tick``) and their Channel reaches the gating
    node (``GatingNode.on_channel``, float32 fields), then the gating node does
    its own tick (``GatingNode.tick``, the code the ROS node runs) and what it
    publishes is recorded. A trial end teleports and ticks again at once on the
    post-teleport sensors, as the node's loop does; in lockstep every node acts
    on that fresh data.
    """

    def __init__(self, info, world=None):
        from navstrat_sim.world import load_world

        simulator = import_simulator()
        world = world or load_world()
        self.sim = simulator.Simulator(world, laser_threads=1)
        self.sent = {'speeds': [], 'q_update': [], 'choice': [], 'trial': [], 'warn': []}
        outputs = Outputs(speeds=lambda left, right: self.sent['speeds'].append((left, right)),
                          q_update=self.sent['q_update'].append, choice=self.sent['choice'].append,
                          trial=self.sent['trial'].append, info=lambda text: None, warn=self.sent['warn'].append)
        self.gating = GatingNode(info, world, outputs)
        # wall_follower, radar_guidance, with the run's variants as the strategy nodes take them
        self.strategy_latches = (SensorLatch(info.bumper_reading), SensorLatch(info.bumper_reading))
        self.strategies = (WallFollower(info.wall_follower, side_beams=info.side_beams, rules=info.wall_rules),
                           RadarGuidance(info.guidance_rules))
        self.last_step = (False, False)
        self.speeds = (0.0, 0.0)
        self.decisions = []

    def publish(self):
        laser = np.asarray(self.sim.laser(), dtype=np.float32)  # LaserScan.ranges is float32[]
        radar = self.sim.radar()
        for latch in (self.gating.latch, *self.strategy_latches):
            latch.on_laser(laser, self.sim.time)
            latch.on_radar(radar)
            latch.on_bumpers(left=self.last_step[0])
            latch.on_bumpers(right=self.last_step[1])
        x, y, _ = self.sim.pose
        self.gating.on_odom(x, y, self.sim.time)

    def step(self):
        result = self.sim.step(*self.speeds)
        self.last_step = (result.left_bumper, result.right_bumper)
        self.publish()

    def strategy_ticks(self, now):
        for index, (latch, strategy) in enumerate(zip(self.strategy_latches, self.strategies)):
            activated, left, right = strategy_tick(latch, strategy, now)
            message = ChannelMessage(activated, float(np.float32(left)), float(np.float32(right)))
            self.gating.on_channel(index, message, now)

    def teleport(self, pose):
        assert self.sim.teleport(*(float(np.float32(value)) for value in pose))  # Teleport's fields are float32
        self.last_step = (False, False)
        self.publish()
        self.gating.latch.read()  # as the node's teleport does: bumpers before the reset belong to the old trial

    def run(self):
        self.teleport(self.gating.begin(0.0))
        while True:
            now = self.sim.time
            self.strategy_ticks(now)
            published = len(self.sent['speeds'])
            outcome = self.gating.tick(now)
            sent = self.sent['speeds'][published:]
            assert len(sent) == (0 if outcome.done else 1)
            self.decisions.append((round(now, 9), outcome, sent[0] if sent else None))
            if outcome.done:
                break
            self.speeds = sent[0]
            if outcome.reset_pose is not None:
                self.teleport(outcome.reset_pose)
                continue
            for _ in range(STEPS_PER_TICK):
                self.step()
        self.sim.close()
        return self


@pytest.mark.parametrize(('gating', 'profile'), [('qlearning', 'none'), ('randomPersist', 'none'),
                                               ('qlearning', 'original'), ('randomPersist', 'original')])
def test_headless_lockstep_takes_the_gating_nodes_decisions(gating, profile, tmp_path):
    # A large goal radius so that goals, resets and the goal reward happen in a few seconds. The original profile:
    # every mechanism of the original system, in the node's code and in the runner's.
    spec = RunSpec(gating=gating, seed=2, timing='lockstep', trials=4, max_trial_duration=12.0, goal_radius=280.0,
                   **PROFILES[profile])
    info = spec.run_info()
    graph = LockstepGraph(info).run()

    traces = []
    run = HeadlessRun(info, 'lockstep', trace=traces.append)
    result = run.run()
    run.close()
    headless = [(round(t.now, 9), t.outcome, None if t.outcome.done else t.speeds) for t in traces]

    assert len(headless) == len(graph.decisions) > 100
    for mine, theirs in zip(headless, graph.decisions):
        assert mine == theirs
    assert result.trials == graph.gating.runner.trials == graph.sent['trial']
    assert any(not t.timed_out for t in result.trials) and any(t.timed_out for t in result.trials)
    assert graph.sent['q_update'] == [u for t in traces for u in t.outcome.updates]
    assert graph.sent['choice'] == [t.outcome.choice for t in traces if t.outcome.choice is not None]
    # The node's CSVs (what it writes at the end of a run) are the headless runner's.
    node_files = graph.gating.write_outputs(tmp_path / 'node')
    results.write_run_outputs(tmp_path / 'headless', result.info, result.trials, result.q_values)
    results.write_trial_details(tmp_path / 'headless', result.info, result.trials)
    assert len(node_files) == (5 if gating == 'qlearning' else 4)  # the section 6 CSVs and TrialDetails
    assert csv_files(tmp_path / 'node') == csv_files(tmp_path / 'headless')


def test_the_gating_node_writes_nothing_before_its_run_began(tmp_path):
    info = RunSpec(gating='qlearning', trials=2).run_info()
    graph = LockstepGraph(info)
    graph.sim.close()
    assert graph.gating.write_outputs(tmp_path / 'out') == []
    assert not (tmp_path / 'out').exists()


def test_the_gating_node_reports_a_silent_strategy_once_and_drives_with_zero():
    info = RunSpec(gating='guidance', trials=1, max_trial_duration=5.0).run_info()
    graph = LockstepGraph(info)
    graph.teleport(graph.gating.begin(0.0))
    graph.gating.on_channel(1, ChannelMessage(True, 1.0, 1.0), 0.0)
    graph.gating.tick(0.5)
    graph.gating.tick(1.0)
    assert graph.sent['speeds'] == [(1.0, 1.0), (1.0, 1.0)] and graph.sent['warn'] == []
    graph.gating.tick(1.6)  # the last channel message is more than 1 s old
    graph.gating.tick(1.7)
    graph.sim.close()
    assert graph.sent['speeds'][2:] == [(0.0, 0.0), (0.0, 0.0)]
    assert graph.sent['warn'] == ['strategy_gating: no recent speeds from the guidance (channel1); using 0']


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


# --------------------------------------------------------------------------- the world's goal radius


@pytest.fixture
def wide_goal_world(tmp_path):
    """The default world with a goal radius of 280 (the start is 440 from the goal)."""
    from navstrat_sim.world import DEFAULT_WORLD

    text = Path(DEFAULT_WORLD).read_text()
    assert 'radius: 30}' in text
    path = tmp_path / 'wide_goal.yaml'
    path.write_text(text.replace('radius: 30}', 'radius: 280}'))
    return path


def test_the_world_files_goal_radius_is_the_default_and_an_explicit_one_overrides_it(wide_goal_world, tmp_path):
    from navigation_strategies.io.run_assembly import analyse_bags

    spec = RunSpec(gating='guidance', seed=1, timing='lockstep', trials=2, max_trial_duration=12.0,
                   world=str(wide_goal_world))
    bag = tmp_path / 'wide.bag'
    wide = run_spec(spec, bag_path=bag)
    assert [t.timed_out for t in wide.trials] == [False, False]  # guidance reaches a 280 radius within 12 s
    assert wide.used_info.goal_radius == 280.0 and wide.info.goal_radius == 0.0
    (recorded,) = analyse_bags([bag]).runs
    assert recorded.info.goal_radius == 280.0  # the bag's run_info: the radius used

    narrow = run_spec(spec.with_(goal_radius=30.0))
    assert [t.timed_out for t in narrow.trials] == [True, True]
    assert narrow.used_info.goal_radius == 30.0


def test_the_gating_node_takes_the_world_files_goal_radius_unless_given_one(wide_goal_world):
    from navstrat_sim.world import load_world

    world = load_world(wide_goal_world)
    info = RunSpec(gating='qlearning', trials=2).run_info()
    outputs = Outputs(*(lambda *a: None,) * 6)
    assert GatingNode(info, world, outputs).info.goal_radius == 280.0
    assert GatingNode(dataclasses.replace(info, goal_radius=45.0), world, outputs).info.goal_radius == 45.0


# --------------------------------------------------------------------------- a run refused at start writes nothing


@pytest.mark.parametrize('problem', [dict(world='/nonexistent.yaml'), dict(alpha=3.0), dict(timing='fast')])
def test_a_run_refused_at_start_writes_no_file(tmp_path, problem):
    spec = RunSpec(gating='qlearning', **TINY).with_(**problem)
    with pytest.raises(ValueError):
        run_spec(spec, out_dir=tmp_path / 'out', bag_path=tmp_path / 'run.bag')
    assert list(tmp_path.iterdir()) == []


def test_a_range_beyond_its_beams_reach_changes_no_decision():
    """Random scans around every threshold: the strategies (both wall follower variants, either followed side,
    bumpers or not) and the gating's state decide the same when each range at or beyond its beam's reach (without
    the margin) reads the max range instead."""
    from navigation_strategies.core.gating import state_string
    from navigation_strategies.core.strategies import Perception, Side
    from navigation_strategies.engine.run import SCAN_REACH, SCAN_SKIP_MARGIN
    from navstrat_sim.contract import LASER_MAX_RANGE

    cut = SCAN_REACH - SCAN_SKIP_MARGIN
    rng = np.random.default_rng(8)
    changed = 0
    for _ in range(3000):
        scan = rng.uniform(0.0, 90.0, 200) if rng.random() < 0.5 else np.where(
            rng.random(200) < 0.5, cut + rng.uniform(-3.0, 3.0, 200), LASER_MAX_RANGE)
        cut_scan = np.where(scan < cut, scan, LASER_MAX_RANGE)
        changed += not np.array_equal(scan, cut_scan)
        radar, bumpers = int(rng.integers(8)), tuple(rng.random(2) < 0.1)
        full, short = Perception(scan, radar, *bumpers), Perception(cut_scan, radar, *bumpers)
        assert state_string(scan, radar) == state_string(cut_scan, radar)
        assert RadarGuidance().command(full) == RadarGuidance().command(short)
        for variant in ('original', 'fixed'):
            for side in Side:
                a, b = WallFollower(variant, side), WallFollower(variant, side)
                assert (a.command(full), a.last_side, a.last_situation) == (b.command(short), b.last_side,
                                                                           b.last_situation)
    assert changed > 2000


@pytest.mark.parametrize(('timing', 'gating', 'changes', 'seeds'), [
    ('ros', 'qlearning', {}, 3), ('lockstep', 'qlearning', {}, 3),
    ('ros', 'randomPersist', {'wall_follower': 'fixed', 'max_trial_duration': 120.0}, 2)])
def test_skipping_far_scans_changes_no_decision(timing, gating, changes, seeds):
    """A few seeds x 10 trials: every tick (slot, pose, state, bumpers, outcome, speeds) as when every scan is cast
    in full (far scans skipped, short beams, the beams that cannot meet a wall left out)."""
    skipped = 0
    for seed in range(seeds):
        runs = {}
        for skip in (False, True):
            ticks = []
            spec = RunSpec(gating=gating, trials=10, seed=seed, timing=timing, **changes)
            run = HeadlessRun(spec.run_info(), timing, trace=ticks.append, skip_far_scans=skip)
            try:
                runs[skip] = (run.run(), ticks)
            finally:
                run.close()
        (cast, cast_ticks), (skipping, skipping_ticks) = runs[False], runs[True]
        assert skipping_ticks == cast_ticks
        assert (skipping.trials, skipping.q_values, skipping.ticks) == (cast.trials, cast.q_values, cast.ticks)
        assert cast.skipped_scans == 0 and skipping.scans + skipping.skipped_scans == cast.scans
        skipped += skipping.skipped_scans
    assert skipped > 0


def test_a_run_writing_a_bag_casts_every_scan(tmp_path):
    result = run_spec(RunSpec(gating='guidance', seed=1, **TINY), bag_path=tmp_path / 'run.bag')
    assert result.skipped_scans == 0 and result.scans > 0


def test_the_gating_node_logs_a_progress_line_every_30_s_of_sim_time_inside_a_trial():
    from navstrat_sim.world import load_world
    from navigation_strategies.core.records import RunInfo

    lines = []
    outputs = Outputs(speeds=lambda left, right: None, q_update=lambda u: None, choice=lambda c: None,
                      trial=lambda t: None, info=lines.append, warn=lambda text: None)
    node = GatingNode(RunInfo('p', 'wallFollower', nb_trials=2, max_trial_duration=70.0), load_world(), outputs)
    node.begin(0.0)
    for k in range(1011):  # 101 s of ticks; the robot stays at the start, so trial 1 times out at 70 s
        now = k / 10
        node.latch.on_laser(np.full(200, 3000.0), now)
        node.latch.on_radar([2])
        node.on_odom(300.0, 40.0, now)
        node.tick(now)
    progress = [line for line in lines if ': trial ' in line and 'bumps, ' in line and ' in ' not in line]
    assert progress == [
        'strategy_gating: trial 1/2: 30 s, 0 bumps, wall follower',
        'strategy_gating: trial 1/2: 60 s, 0 bumps, wall follower',
        'strategy_gating: trial 2/2: 30 s, 0 bumps, wall follower',
    ]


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
    from navigation_strategies.engine.run import CONTACT_EPISODE_TICKS
    from navigation_strategies.experiments.sweep import load_record, save_record
    from navstrat_sim.world import load_world

    simulator = import_simulator()
    steps: list[bool] = []

    class LoggedSimulator(simulator.Simulator):  # the real simulator; it only notes whether each step moved
        def drive(self, left, right, count):  # (the engine's steps: one at a time, each noted)
            drive = super().drive
            results = [drive(left, right, 1) for _ in range(count)]
            steps.extend(moved for moved, _, _, _ in results)
            if not results:
                return False, False, False, None
            return (any(r[0] for r in results), any(r[1] for r in results), any(r[2] for r in results),
                    results[-1][3])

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


def test_the_headless_runner_teleports_to_the_float32_pose_the_teleport_service_carries():
    """In the graph the start pose crosses navstrat_sim/Teleport (float32 x, y, theta): the runner rounds it alike."""
    import struct

    from navigation_strategies.core.records import RunInfo
    from navigation_strategies.core.trials import draw_start_heading

    run = HeadlessRun(RunInfo('f32', 'qlearning', nb_trials=1, seed=3), timing='lockstep')
    try:
        run.start()
        drawn = draw_start_heading(np.random.default_rng(3), 'uniform')
        as_float32 = struct.unpack('f', struct.pack('f', drawn))[0]
        assert as_float32 != drawn  # (the seed's heading is not a float32 already)
        assert run.sim.pose[2] == as_float32
    finally:
        run.close()


def test_the_last_trials_goal_reward_is_learned_as_every_other_trials(tmp_path):
    """Each goal gives the gating +1 at the tick after it, the last one too: as many +1 updates as goals."""
    updates = []
    run = HeadlessRun(RunSpec(trials=3, seed=1, max_trial_duration=300).run_info(),
                      timing='lockstep', trace=lambda t: updates.extend(t.outcome.updates))
    try:
        result = run.run()
    finally:
        run.close()
    goals = sum(not t.timed_out for t in result.trials)
    assert goals >= 1
    assert sum(u.reward >= 1.0 for u in updates) == goals
    assert result.q_values[updates[-1].state][updates[-1].action] == updates[-1].value  # in the CSV's values
