#!/usr/bin/env python3
"""The tutorial's Q-learning agent through ``navstrat/Gating-v0``, optionally against ``experiment``.

    .venv/bin/python examples/qlearning_gym.py --seeds 3 --trials 20 --timing lockstep --compare

Runs ``--trials`` episodes (trials) per seed with
:class:`navigation_strategies.envs.agents.TutorialQLearning` drawing from the
environment's generator (``--own-generator``: from its own), and prints the trials'
durations and bumps. ``--compare`` also runs ``experiment``'s headless runner with the
same seeds and settings and prints, per seed, how many leading trials are identical,
then both sets' duration statistics and a Mann-Whitney U test of the per-trial durations.
"""

from __future__ import annotations

import argparse
import statistics
import sys

import gymnasium
import numpy as np

import navigation_strategies.envs  # noqa: F401 - registers the environments
from navigation_strategies.core.contract import RUN_DEFAULTS, TIMING_MODELS
from navigation_strategies.envs import GATING_ENV_ID
from navigation_strategies.envs.agents import TutorialQLearning


def run_agent(seed: int, trials: int, args) -> tuple[list, int]:
    """The trials of one seed through the environment, and how many kept an action across a reset."""
    env = gymnasium.make(GATING_ENV_ID, timing=args.timing, max_trial_duration=args.max_trial_duration)
    observation, _ = env.reset(seed=seed)
    rng = np.random.default_rng([seed, 2]) if args.own_generator else env.unwrapped.np_random
    agent = TutorialQLearning(rng, args.alpha, args.beta, args.gamma, args.terminal)
    agent.run_trials(env, observation, trials)
    records = list(env.unwrapped.run.runner.trials)
    env.close()
    return records, agent.kept_at_reset


def run_headless(seed: int, trials: int, args) -> list:
    from navigation_strategies.core.records import RunInfo  # noqa: PLC0415
    from navigation_strategies.engine.run import HeadlessRun  # noqa: PLC0415

    info = RunInfo(f'qlearning-s{seed}', 'qlearning', alpha=args.alpha, beta=args.beta, gamma=args.gamma,
                   nb_trials=trials, seed=seed, terminal=args.terminal, max_trial_duration=args.max_trial_duration)
    run = HeadlessRun(info, timing=args.timing)
    try:
        return run.run().trials
    finally:
        run.close()


def leading_identical(a: list, b: list) -> int:
    count = 0
    for x, y in zip(a, b):
        if x != y:
            break
        count += 1
    return count


def describe(name: str, durations: list[list[float]]) -> str:
    """Durations pooled over the seeds: mean, median, and the tutorial's first-10 / last-10 medians."""
    every = [d for run in durations for d in run]
    first = [d for run in durations for d in run[:10]]
    last = [d for run in durations for d in run[-10:]]
    return (f'{name}: {len(every)} trials, mean duration {statistics.fmean(every):.1f} s '
            f'(sd {statistics.stdev(every):.1f}), median {statistics.median(every):.1f} s, '
            f'median of trials 1-10 {statistics.median(first):.1f} s, of the last 10 {statistics.median(last):.1f} s')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seed', type=int, default=0, help='first seed (default 0)')
    parser.add_argument('--seeds', type=int, default=1, help='number of seeds (default 1)')
    parser.add_argument('--trials', type=int, default=RUN_DEFAULTS.nb_trials, help='trials per seed (default %(default)s)')
    parser.add_argument('--timing', choices=TIMING_MODELS, default=RUN_DEFAULTS.timing)
    parser.add_argument('--alpha', type=float, default=RUN_DEFAULTS.alpha)
    parser.add_argument('--beta', type=float, default=RUN_DEFAULTS.beta)
    parser.add_argument('--gamma', type=float, default=RUN_DEFAULTS.gamma)
    parser.add_argument('--terminal', choices=('tutorial', 'textbook'), default=RUN_DEFAULTS.terminal)
    parser.add_argument('--max-trial-duration', type=float, default=RUN_DEFAULTS.max_trial_duration)
    parser.add_argument('--compare', action='store_true', help='also run the headless runner and compare')
    parser.add_argument('--own-generator', action='store_true',
                        help="the agent draws from its own generator, not the environment's: other trials, "
                             'the same statistics')
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.trials < 2:
        parser.error('--seeds must be >= 1 and --trials >= 2')
    try:
        env_durations, headless_durations = [], []
        for seed in range(args.seed, args.seed + args.seeds):
            records, kept = run_agent(seed, args.trials, args)
            env_durations.append([r.duration for r in records])
            line = (f'seed {seed}: env mean duration {statistics.fmean(r.duration for r in records):.1f} s, '
                    f'bumps {sum(r.bumps for r in records)}, {kept} trial starts kept the previous action')
            if args.compare:
                reference = run_headless(seed, args.trials, args)
                headless_durations.append([r.duration for r in reference])
                line += (f'; headless mean {statistics.fmean(r.duration for r in reference):.1f} s, '
                         f'identical leading trials {leading_identical(records, reference)}/{args.trials}')
            print(line, flush=True)
    except ValueError as err:  # a setting the environment or the runner refuses
        print(f'qlearning_gym: {err}', file=sys.stderr)
        return 2
    print(describe('env', env_durations))
    if args.compare:
        from scipy.stats import mannwhitneyu  # noqa: PLC0415

        print(describe('headless', headless_durations))
        test = mannwhitneyu([d for run in env_durations for d in run], [d for run in headless_durations for d in run])
        print(f'Mann-Whitney U on the durations: U = {test.statistic:.0f}, p = {test.pvalue:.3f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
