"""What a run is and what it produced: :class:`RunInfo` (the RunInfo message) and :class:`TrialRecord` (Trial).

Pure (standard library only); the defaults come from :data:`~navigation_strategies.core.contract.RUN_DEFAULTS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from navigation_strategies.core.contract import RUN_DEFAULTS


def params_tag(alpha: float, beta: float, gamma: float) -> str:
    """``a_<alpha>_b_<beta>_g_<gamma>`` with the numbers as Python prints floats: ``a_0.4_b_8.0_g_0.9``."""
    return f'a_{float(alpha)}_b_{float(beta)}_g_{float(gamma)}'


@dataclass(frozen=True)
class TrialRecord:
    """One finished trial (the Trial message)."""

    trial: int  # 1-based
    duration: float  # s of (sim) time
    bumps: int  # ticks at which a bumper read true
    timed_out: bool = False  # ended by max_trial_duration, not by the goal
    stalls: int = 0  # stall episodes
    channel_gap: bool = False  # a strategy's channel fell silent for more than CHANNEL_GAP s during the trial (graph)
    # When it happened (s of sim time; None: not known, e.g. read from a CSV): not what the trial was, so two records
    # of the same trial compare equal whatever their clocks.
    start: float | None = field(default=None, compare=False)
    end: float | None = field(default=None, compare=False)  # its last tick


@dataclass(frozen=True)
class RunInfo:
    """What the RunInfo message says about a run; every setting defaults to the tutorial's choice."""

    run_id: str
    gating_type: str
    alpha: float = RUN_DEFAULTS.alpha
    beta: float = RUN_DEFAULTS.beta
    gamma: float = RUN_DEFAULTS.gamma
    nb_trials: int = RUN_DEFAULTS.nb_trials
    seed: int = RUN_DEFAULTS.seed
    bump_reward: str = RUN_DEFAULTS.bump_reward
    wall_follower: str = RUN_DEFAULTS.wall_follower
    start_heading: str = RUN_DEFAULTS.start_heading
    terminal: str = RUN_DEFAULTS.terminal
    reward: str = RUN_DEFAULTS.reward
    bumper_reading: str = RUN_DEFAULTS.bumper_reading
    choice_timer: str = RUN_DEFAULTS.choice_timer
    side_beams: str = RUN_DEFAULTS.side_beams
    wall_rules: str = RUN_DEFAULTS.wall_rules
    guidance_rules: str = RUN_DEFAULTS.guidance_rules
    goal_radius: float = RUN_DEFAULTS.goal_radius
    start: str = RUN_DEFAULTS.start  # 'X,Y': the trials after the first start there ('': where the world says)
    max_trial_duration: float = RUN_DEFAULTS.max_trial_duration
    world: str = ''
    timing: str = RUN_DEFAULTS.timing  # ros | lockstep: how the run's ticks were timed

    @property
    def params_tag(self) -> str:
        return params_tag(self.alpha, self.beta, self.gamma)
