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

from navigation_strategies.core.contract import (
    GATING_TYPES,
    PROFILES,
    RUN_DEFAULTS,
    TIMING_MODELS,
    VARIANTS,
    WORLD_GOAL_RADIUS,
    WORLD_START,
)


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


def _bounded(name: str, kind: Callable[[str, object], float | int], within: Callable[[float], bool],
             bounds: str) -> Callable[[object], float | int]:
    """The check of a number setting: of ``kind`` (``_finite`` / ``_integer``), ``within`` its ``bounds``."""
    def check(value: object) -> float | int:
        number = kind(name, value)
        if not within(number):
            msg = f'{name} must be {bounds}, got {number}'
            raise RunConfigError(msg)
        return number

    return check


def _one_of(name: str, valid: tuple[str, ...], what: str | None = None, valid_word: str = 'valid') -> Callable:
    def check(value: object) -> str:
        if value not in valid:
            msg = f'unknown {what or name} {value!r}; {valid_word}: {", ".join(valid)}'
            raise RunConfigError(msg)
        return str(value)

    return check


def parse_start(text: str) -> tuple[float, float] | None:
    """The ``start`` setting's point: ``'X,Y'`` -> (X, Y); ``WORLD_START`` ('') -> None (the world's)."""
    return None if text == WORLD_START else tuple(float(part) for part in text.split(','))


def _start(value: object) -> str:
    """``start``: '' or two finite numbers ``X,Y`` (world units), normalised to ``'X,Y'`` as Python prints them."""
    text = value.strip() if isinstance(value, str) else None
    if text == WORLD_START:
        return text
    parts = text.split(',') if text is not None else []
    try:
        point = [float(part) for part in parts]
    except ValueError:
        point = []
    if len(point) != 2 or not all(math.isfinite(v) for v in point):
        msg = f"start must be X,Y (two numbers, world units) or '' (the world's), got {value!r}"
        raise RunConfigError(msg)
    return f'{point[0]:.15g},{point[1]:.15g}'


#: Every run setting's check: the value in, the value normalised out (floats as float, counts as int).
CHECKS: dict[str, Callable[[object], object]] = {
    'gating_type': _one_of('gating_type', GATING_TYPES, 'gating type', 'valid types'),
    'alpha': _bounded('alpha', _finite, lambda a: 0.0 < a <= 1.0, 'in (0, 1]'),
    'beta': _bounded('beta', _finite, lambda b: b >= 0.0, '>= 0'),
    'gamma': _bounded('gamma', _finite, lambda g: 0.0 <= g < 1.0, 'in [0, 1)'),
    'nb_trials': _bounded('nb_trials', _integer, lambda n: n >= 1, '>= 1'),
    'seed': _bounded('seed', _integer, lambda n: n >= 0, 'an integer >= 0'),
    'max_trial_duration': _bounded('max_trial_duration', _finite, lambda t: t > 0, 'a number > 0'),
    # 0 (WORLD_GOAL_RADIUS) is "the world file's goal.radius"
    'goal_radius': _bounded('goal_radius', _finite, lambda r: r >= 0,
                            f"a number > 0 (or {WORLD_GOAL_RADIUS:g}: the world file's)"),
    'terminal': _one_of('terminal', VARIANTS['terminal'], 'terminal variant', 'valid variants'),
    **{name: _one_of(name, values) for name, values in VARIANTS.items() if name != 'terminal'},
    'start': _start,
    'timing': _one_of('timing', TIMING_MODELS, 'timing model'),
    'profile': _one_of('profile', tuple(PROFILES)),
}


def check_setting(name: str, value: object, error: type[Exception] = RunConfigError) -> object:
    """``value`` checked (and normalised) as the run setting ``name``; ``error`` with the shared message."""
    try:
        return CHECKS[name](value)
    except RunConfigError as err:
        if error is RunConfigError:
            raise
        raise error(str(err)) from None


def with_profile(values: dict[str, object], profile: str, error: type[Exception] = RunConfigError) -> dict[str, object]:
    """``values`` (run setting -> value) with ``profile``'s variant values wherever a value is left at its default.

    What ``--profile`` (the CLIs) and ``~profile`` (the nodes, so ``profile:=`` of the launch files) do: a variant
    set to anything but its default keeps that value; to pair a profile with a variant's default value, leave the
    profile out and name the variants one by one.
    """
    profile = check_setting('profile', profile, error)
    out = dict(values)
    for name, value in PROFILES[profile].items():
        if out.get(name, getattr(RUN_DEFAULTS, name)) == getattr(RUN_DEFAULTS, name):
            out[name] = value
    return out
