"""The one check of each run setting, with the message every entry point shows.

The gating node (its ``~params``, so also the launch files' arguments), the
headless runner, :class:`~navigation_strategies.core.gating.GatingConfig`,
:class:`~navigation_strategies.experiments.specs.RunSpec` and the CLIs'
argument types all call :func:`check_setting`, so a bad value gives the same
sentence wherever it was typed (``alpha must be in (0, 1], got 1.5``).

Pure (standard library only).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from numbers import Integral, Real

from navigation_strategies.core.contract import GATING_TYPES, TIMING_MODELS, VARIANTS, WORLD_GOAL_RADIUS


class RunConfigError(ValueError):
    """A run setting out of range or unknown."""


def _finite(name: str, value: object) -> float:
    # bool is a Real for Python but never a meaningful rate.
    if not isinstance(value, Real) or isinstance(value, bool) or not math.isfinite(value):
        msg = f'{name} must be a finite number, got {value!r}'
        raise RunConfigError(msg)
    return float(value)


def _integer(name: str, value: object) -> int:
    if not isinstance(value, Integral) or isinstance(value, bool):
        msg = f'{name} must be an integer, got {value!r}'
        raise RunConfigError(msg)
    return int(value)


def _alpha(value: object) -> float:
    alpha = _finite('alpha', value)
    if not 0.0 < alpha <= 1.0:
        msg = f'alpha must be in (0, 1], got {alpha}'
        raise RunConfigError(msg)
    return alpha


def _beta(value: object) -> float:
    beta = _finite('beta', value)
    if beta < 0.0:
        msg = f'beta must be >= 0, got {beta}'
        raise RunConfigError(msg)
    return beta


def _gamma(value: object) -> float:
    gamma = _finite('gamma', value)
    if not 0.0 <= gamma < 1.0:
        msg = f'gamma must be in [0, 1), got {gamma}'
        raise RunConfigError(msg)
    return gamma


def _nb_trials(value: object) -> int:
    nb_trials = _integer('nb_trials', value)
    if nb_trials < 1:
        msg = f'nb_trials must be >= 1, got {nb_trials}'
        raise RunConfigError(msg)
    return nb_trials


def _seed(value: object) -> int:
    seed = _integer('seed', value)
    if seed < 0:
        msg = f'seed must be an integer >= 0, got {seed}'
        raise RunConfigError(msg)
    return seed


def _positive(name: str) -> Callable[[object], float]:
    def check(value: object) -> float:
        number = _finite(name, value)
        if number <= 0:
            msg = f'{name} must be a number > 0, got {value!r}'
            raise RunConfigError(msg)
        return number

    return check


def _goal_radius(value: object) -> float:
    radius = _finite('goal_radius', value)
    if radius < 0:
        msg = f"goal_radius must be a number > 0 (or {WORLD_GOAL_RADIUS:g}: the world file's), got {value!r}"
        raise RunConfigError(msg)
    return radius


def _one_of(name: str, valid: tuple[str, ...], what: str | None = None, valid_word: str = 'valid') -> Callable:
    def check(value: object) -> str:
        if value not in valid:
            msg = f'unknown {what or name} {value!r}; {valid_word}: {", ".join(valid)}'
            raise RunConfigError(msg)
        return str(value)

    return check


#: Every run setting's check: the value in, the value normalised out (floats as float, counts as int).
CHECKS: dict[str, Callable[[object], object]] = {
    'gating_type': _one_of('gating_type', GATING_TYPES, 'gating type', 'valid types'),
    'alpha': _alpha,
    'beta': _beta,
    'gamma': _gamma,
    'nb_trials': _nb_trials,
    'seed': _seed,
    'max_trial_duration': _positive('max_trial_duration'),
    'goal_radius': _goal_radius,
    'terminal': _one_of('terminal', VARIANTS['terminal'], 'terminal variant', 'valid variants'),
    **{name: _one_of(name, values) for name, values in VARIANTS.items() if name != 'terminal'},
    'timing': _one_of('timing', TIMING_MODELS, 'timing model'),
}


def check_setting(name: str, value: object) -> object:
    """``value`` checked (and normalised) as the run setting ``name``; RunConfigError with the shared message."""
    return CHECKS[name](value)
