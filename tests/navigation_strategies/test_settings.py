"""Every run setting: one default (RUN_DEFAULTS) and one check, whichever entry point the value came through."""

from __future__ import annotations

import argparse
import dataclasses

import pytest

from navigation_strategies.cli import experiment as experiment_cli
from navigation_strategies.cli import run_options
from navigation_strategies.cli.program import build_parser
from navigation_strategies.core.contract import RUN_DEFAULTS, VARIANTS, WORLD_GOAL_RADIUS
from navigation_strategies.core.gating import GatingConfig, GatingError
from navigation_strategies.core.records import RunInfo
from navigation_strategies.core.settings import CHECKS, RunConfigError, check_setting
from navigation_strategies.core.trials import validate_run
from navigation_strategies.experiments.specs import RunSpec
from navigation_strategies.nodes.conversions import RUN_PARAMS

#: RunSpec's names for the settings RunInfo names otherwise.
SPEC_NAMES = {'gating_type': 'gating', 'nb_trials': 'trials'}


def test_run_info_gating_config_and_run_spec_default_to_the_run_defaults():
    info = RunInfo('r', RUN_DEFAULTS.gating_type)
    spec = RunSpec()
    config = GatingConfig()
    for name, default in RUN_DEFAULTS.as_dict().items():
        if name == 'real_time_factor':  # the graph's only (launch files)
            continue
        if hasattr(info, name):
            assert getattr(info, name) == default, f'RunInfo.{name}'
        assert getattr(spec, SPEC_NAMES.get(name, name)) == default, f'RunSpec.{name}'
        if hasattr(config, name):
            assert getattr(config, name) == default, f'GatingConfig.{name}'
    assert config.nb_trials == RUN_DEFAULTS.nb_trials == 50


def test_the_gating_node_reads_every_run_setting_with_the_defaults_type():
    run_settings = {f.name for f in dataclasses.fields(RunInfo)} - {'run_id', 'world'}
    assert set(RUN_PARAMS) == run_settings
    for name, kind in RUN_PARAMS.items():
        assert isinstance(getattr(RUN_DEFAULTS, name), kind), name
    assert set(CHECKS) >= run_settings | {'timing'}  # each is checked


def test_the_cli_help_states_the_run_defaults():
    text = build_parser(experiment_cli.COMMAND, 'experiment').format_help()
    normalised = ' '.join(text.split())
    for phrase in (f'(default {RUN_DEFAULTS.gating_type})', f'(default {RUN_DEFAULTS.alpha:g})',
                   f'(default {RUN_DEFAULTS.beta:g})', f'(default {RUN_DEFAULTS.gamma:g})',
                   f'(default {RUN_DEFAULTS.nb_trials})', f'(default {RUN_DEFAULTS.max_trial_duration:g})',
                   f'(default {RUN_DEFAULTS.timing})', "(default: the world file's goal.radius)",
                   *(f'(default {getattr(RUN_DEFAULTS, name)})' for name in VARIANTS)):
        assert phrase in normalised, phrase
    for name, values in VARIANTS.items():
        assert '{' + ','.join(values) + '}' in text, name  # the allowed values, from the same tuples


BAD = [
    ('gating_type', 'bogus', "unknown gating type 'bogus'; valid types: random, randomPersist, wallFollower, "
                             'guidance, qlearning'),
    ('alpha', 1.5, 'alpha must be in (0, 1], got 1.5'),
    ('beta', -2.0, 'beta must be >= 0, got -2.0'),
    ('gamma', 1.0, 'gamma must be in [0, 1), got 1.0'),
    ('nb_trials', 0, 'nb_trials must be >= 1, got 0'),
    ('seed', -1, 'seed must be an integer >= 0, got -1'),
    ('max_trial_duration', -5.0, 'max_trial_duration must be a number > 0, got -5.0'),
    ('goal_radius', -3.0, "goal_radius must be a number > 0 (or 0: the world file's), got -3.0"),
    ('terminal', 'episodic', "unknown terminal variant 'episodic'; valid variants: tutorial, textbook, original"),
    ('bump_reward', 'always', "unknown bump_reward 'always'; valid: tick, onset"),
    ('wall_follower', 'clever', "unknown wall_follower 'clever'; valid: original, fixed"),
    ('start', '300;40', "start must be X,Y (two numbers, world units) or '' (the world's), got '300;40'"),
    ('start', '300,nan', "start must be X,Y (two numbers, world units) or '' (the world's), got '300,nan'"),
]


@pytest.mark.parametrize(('name', 'value', 'message'), BAD)
def test_a_bad_setting_gives_the_same_message_from_the_node_the_runner_and_the_cli(name, value, message):
    with pytest.raises(RunConfigError) as err:
        check_setting(name, value)
    assert str(err.value) == message
    # the gating node and the headless runner: validate_run of the RunInfo built from the params / the spec
    with pytest.raises(RunConfigError) as err:
        validate_run(RunInfo('r', **{'gating_type': 'qlearning', name: value}))
    assert str(err.value) == message
    with pytest.raises(RunConfigError) as err:
        RunSpec(**{SPEC_NAMES.get(name, name): value}).validate()
    assert str(err.value) == message
    if name in ('gating_type', 'alpha', 'beta', 'gamma', 'terminal', 'nb_trials'):
        with pytest.raises(GatingError) as err:
            GatingConfig(**{'gating_type': 'qlearning', name: value})
        assert str(err.value) == message
    # the CLI: argparse names the flag, then the same sentence
    option = next((o for o in run_options.RUN_OPTIONS if o.setting == name), None)
    if option is not None:
        for sweep in (False, True):
            with pytest.raises(argparse.ArgumentTypeError) as err:
                run_options.setting_type(option, sweep)(str(value))
            assert str(err.value) == message


def test_goal_radius_zero_means_the_worlds():
    assert WORLD_GOAL_RADIUS == RUN_DEFAULTS.goal_radius == 0
    assert check_setting('goal_radius', 0) == 0.0
