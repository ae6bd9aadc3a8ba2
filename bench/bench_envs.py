"""Benchmark: the Gymnasium environments against the headless runner, as ratios measured in one run.

* ``Gating-v0`` under a random policy (uniform strategy per step): env steps per wall
  second, simulated seconds per wall second, and its wall cost per simulated second
  against the headless runner's (a ``qlearning`` run of the same seed and timing model);
  target: at most 1.2x.
* The same work both ways: the tutorial's Q-learning agent through ``Gating-v0`` (the
  runner's trials for the seed, see ``examples/qlearning_gym.py``) against the runner.
* ``Wheels-v0`` under the wall-follower policy: steps and simulated seconds per wall second.

The measurements alternate over ``--rounds`` rounds (the machine is shared: other
processes only ever add time, so each figure is the best of the rounds); each ratio is
that of the seconds per simulated second, of wall time and of the process's CPU time.
The tutorial agent's runs are the runner's runs, tick for tick: their ratio is the
environment's own overhead.

Usage: ``bench/bench_envs.py [--seconds S] [--trials N] [--seed K] [--timing ros|lockstep] [--rounds R]``
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium

import navigation_strategies.envs  # noqa: F401 - registers
from navigation_strategies.core.contract import TIMING_MODELS
from navigation_strategies.core.records import RunInfo
from navigation_strategies.envs import GATING_ENV_ID, WHEELS_ENV_ID
from navigation_strategies.envs.agents import TutorialQLearning
from navigation_strategies.envs.wheels import StrategyPolicy
from navigation_strategies.engine.run import HeadlessRun

TARGET = 1.2


class Clock:
    """Wall and CPU seconds since it was made."""

    def __init__(self) -> None:
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def read(self) -> tuple[float, float]:
        return time.perf_counter() - self.wall, time.process_time() - self.cpu


def headless(seed: int, trials: int, timing: str) -> tuple[float, float, float, int]:
    """(simulated s, wall s, CPU s, ticks) of a qlearning run."""
    run = HeadlessRun(RunInfo(f'qlearning-s{seed}', 'qlearning', nb_trials=trials, seed=seed), timing=timing)
    clock = Clock()  # from the first tick, as the environments' (their reset(seed) builds the run)
    try:
        result = run.run()
    finally:
        run.close()
    return result.sim_time, *clock.read(), result.ticks


def random_policy(seed: int, seconds: float, timing: str) -> tuple[float, float, float, int]:
    """(simulated s, wall s, CPU s, steps) of Gating-v0 under a random policy for ``seconds`` of simulated time."""
    env = gymnasium.make(GATING_ENV_ID, timing=timing)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    unwrapped = env.unwrapped
    steps = 0
    clock = Clock()
    while unwrapped.sim.time < seconds:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        steps += 1
        if terminated or truncated:
            env.reset()
    wall, cpu = clock.read()
    sim_time = unwrapped.sim.time
    env.close()
    return sim_time, wall, cpu, steps


def tutorial_agent(seed: int, trials: int, timing: str) -> tuple[float, float, float, int]:
    """(simulated s, wall s, CPU s, steps) of the tutorial's agent through Gating-v0 for ``trials`` trials."""
    env = gymnasium.make(GATING_ENV_ID, timing=timing)
    clock = Clock()
    observation, _ = env.reset(seed=seed)
    agent = TutorialQLearning(env.unwrapped.np_random)
    steps = agent.run_trials(env, observation, trials)
    wall, cpu = clock.read()
    sim_time = env.unwrapped.sim.time
    env.close()
    return sim_time, wall, cpu, steps


def wheels(seed: int, seconds: float, timing: str) -> tuple[float, float, float, int]:
    env = gymnasium.make(WHEELS_ENV_ID, timing=timing)
    policy = StrategyPolicy.wall_follower()
    observation, _ = env.reset(seed=seed)
    unwrapped = env.unwrapped
    steps = 0
    clock = Clock()
    while unwrapped.sim.time < seconds:
        observation, _, terminated, truncated, _ = env.step(policy(observation))
        steps += 1
        if terminated or truncated:
            observation, _ = env.reset()
    wall, cpu = clock.read()
    sim_time = unwrapped.sim.time
    env.close()
    return sim_time, wall, cpu, steps


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description='Gymnasium environments against the headless runner')
    parser.add_argument('--seconds', type=float, default=400.0, help='simulated s of each random-policy run')
    parser.add_argument('--trials', type=int, default=4, help='trials of each headless / tutorial-agent run')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--timing', choices=TIMING_MODELS, default='ros')
    parser.add_argument('--rounds', type=int, default=5)
    args = parser.parse_args(argv)

    names = ('headless', 'random', 'agent', 'wheels')
    wall_costs = {k: [] for k in names}  # wall s per simulated s
    cpu_costs = {k: [] for k in names}  # CPU s per simulated s
    rates = {k: [] for k in names}  # env steps (runner: ticks) per wall s
    plan = (('headless', headless, args.trials), ('random', random_policy, args.seconds),
            ('agent', tutorial_agent, args.trials), ('wheels', wheels, args.seconds / 4))
    for round_index in range(args.rounds):
        seed = args.seed
        for name, measure, amount in plan:
            sim, wall, cpu, steps = measure(seed, amount, args.timing)
            wall_costs[name].append(wall / sim)
            cpu_costs[name].append(cpu / sim)
            rates[name].append(steps / wall)
        print(f'round {round_index + 1}: ' + ', '.join(f'{k} {1 / v[-1]:.0f}' for k, v in wall_costs.items())
              + ' simulated s per wall s', flush=True)

    wall = {k: min(v) for k, v in wall_costs.items()}
    cpu = {k: min(v) for k, v in cpu_costs.items()}
    print(f'\ntiming {args.timing}, best of {args.rounds} rounds (seed {args.seed})')
    print(f'{"":<28} {"steps/wall s":>12} {"sim s/wall s":>12} {"sim s/CPU s":>12} {"wall ratio":>10} {"CPU ratio":>10}')
    for name, label in (('headless', f'headless runner, {args.trials} trials'), ('random', 'Gating-v0, random policy'),
                        ('agent', 'Gating-v0, tutorial agent'), ('wheels', 'Wheels-v0, wall follower')):
        print(f'{label:<28} {max(rates[name]):12.0f} {1 / wall[name]:12.0f} {1 / cpu[name]:12.0f}'
              f' {wall[name] / wall["headless"]:10.2f} {cpu[name] / cpu["headless"]:10.2f}')
    ratio = cpu['random'] / cpu['headless']
    print(f'\nGating-v0 (random policy) / headless runner, CPU s per simulated s: {ratio:.2f}, wall: '
          f'{wall["random"] / wall["headless"]:.2f} (target <= {TARGET}: {"met" if ratio <= TARGET else "NOT met"})')
    print(f'Gating-v0 (tutorial agent, the runner\'s very ticks) / headless runner, CPU: '
          f'{cpu["agent"] / cpu["headless"]:.2f}, wall: {wall["agent"] / wall["headless"]:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
