"""The facts of the practical that every layer shares, each defined once.

Pure (standard library and :mod:`navstrat_sim.contract` only). The nodes, the headless runner, the CLIs, the
bag analysis and the launch files take these from here; a test checks the
launch files' argument defaults against :data:`RUN_DEFAULTS`.

=====================  =======================================================
strategy ids           0 = wall follower, 1 = guidance (``Choice.strategy``,
                       ``QUpdate.action``, the Q-values CSV's columns)
state string           4 characters: wall closer than ``STATE_WALL_THRESHOLD``
                       (35) on the left, in front, on the right (``1`` / ``0``,
                       beam sectors below), then the radar slice ``0``-``7``;
                       e.g. ``1117``: walls left, front and right, goal
                       front-right
timing                 strategies and gating tick at ``TICK_HZ`` (10 Hz); the
                       gating chooses anew when the state changes or
                       ``CHOICE_PERIOD_TICKS`` (20 ticks, 2 s) have passed
run settings           :data:`RUN_DEFAULTS` (the tutorial's choices; the original
                       system's mechanisms as :data:`MECHANISMS` says) and the
                       allowed values of each variant, :data:`VARIANTS`
=====================  =======================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from enum import Enum
from typing import NamedTuple

from navstrat_sim.contract import TIMINGS

# --- strategies -------------------------------------------------------------

WALL_FOLLOWER, GUIDANCE = 0, 1
N_STRATEGIES = 2
STRATEGY_NAMES = ('wall follower', 'guidance')  # the tutorial's i2strat
NO_STRATEGY = -1  # before the first choice of a run (analysis pictures)
#: Each strategy's colour in every view (RViz, the pybullet window, the pictures), as ``#rrggbb``:
#: wall follower orange, guidance blue (matplotlib's tab:orange, tab:blue), grey before any choice.
STRATEGY_COLOURS = {WALL_FOLLOWER: '#ff7f0e', GUIDANCE: '#1f77b4', NO_STRATEGY: '#7f7f7f'}

TICK_HZ = 10
CHOICE_PERIOD_TICKS = 2 * TICK_HZ  # 2 s between timed choices

# --- topics (in the package's namespace; the simulator's are in navstrat_sim.contract) ---

PACKAGE = 'navigation_strategies'
NAMESPACE = f'/{PACKAGE}'
#: The strategies' channels by strategy id, relative to the package's namespace (where the launch files put the nodes).
CHANNELS = tuple(f'channel{strategy}' for strategy in range(N_STRATEGIES))
CHANNEL_TOPICS = tuple(f'{NAMESPACE}/{channel}' for channel in CHANNELS)
#: timing lockstep only: each strategy's answer to a lockstep tick (navstrat_sim/LockstepSpeeds), by strategy id.
LOCKSTEP_CHANNEL_TOPICS = tuple(f'{NAMESPACE}/lockstep/{channel}' for channel in CHANNELS)
TRIAL_TOPIC = f'{NAMESPACE}/trial'
Q_UPDATE_TOPIC = f'{NAMESPACE}/q_update'
CHOICE_TOPIC = f'{NAMESPACE}/choice'
RUN_INFO_TOPIC = f'{NAMESPACE}/run_info'
GATING_NODE = 'strategy_gating'
#: The ``rosbag record`` of the bag recorder node (``bag_recorder``), in the recorder's namespace.
ROSBAG_NODE = 'rosbag_record'
#: An environment variable naming a file where the gating node writes 0 if its run began, 1 if it was refused at
#: start (``make run`` sets it: roslaunch exits 0 whatever its nodes did).
RUN_STATUS_ENV = 'NAVSTRAT_RUN_STATUS'
#: The live view (node ``viz``): the field (latched), the robot, its trail and the status line, frame odom.
VIZ_NODE = 'viz'
VIZ_FIELD_TOPIC = f'{NAMESPACE}/viz/field'
VIZ_ROBOT_TOPIC = f'{NAMESPACE}/viz/robot'
VIZ_TRAIL_TOPIC = f'{NAMESPACE}/viz/trail'
VIZ_STATUS_TOPIC = f'{NAMESPACE}/viz/status'

# --- laser sectors ----------------------------------------------------------


@dataclass(frozen=True)
class BeamSector:
    """A contiguous range of laser beams, both bounds inclusive; ``beams`` is its slice of the 200 ranges."""

    first: int
    last: int
    beams: slice = field(init=False, repr=False, compare=False)  # made once: the decisions index with it every tick

    def __post_init__(self) -> None:
        object.__setattr__(self, 'beams', slice(self.first, self.last + 1))

    def __contains__(self, beam: object) -> bool:
        return isinstance(beam, int) and self.first <= beam <= self.last


# The gating's state (tutorial question 3): a wall closer than 35 in these sectors.
STATE_WALL_THRESHOLD = 35.0
STATE_LEFT_SECTOR = BeamSector(144, 198)
STATE_FRONT_SECTOR = BeamSector(56, 142)
STATE_RIGHT_SECTOR = BeamSector(0, 54)

#: The states the tutorial inspects, listed first in the Q-values CSV.
PINNED_STATES = ('1110', '1117', '0000', '0007')

# --- trials, statistics -----------------------------------------------------

#: Trials in the "first" and "last" statistics blocks (``1 to 10``, ``N-9 to N``).
TRIAL_BLOCK = 10
#: A jump of the odometry longer than this (world units) between two samples is a teleport.
TELEPORT_JUMP = 30.0

# --- run settings -------------------------------------------------------------

GATING_TYPES = ('random', 'randomPersist', 'wallFollower', 'guidance', 'qlearning')

#: Each variant's allowed values, the default first (the tutorial's choice; for the original system's mechanisms,
#: the value :data:`MECHANISMS` says the default takes, and why).
VARIANTS: dict[str, tuple[str, ...]] = {
    'bump_reward': ('tick', 'onset'),
    'wall_follower': ('original', 'fixed'),
    'start_heading': ('uniform', 'original'),
    'terminal': ('tutorial', 'textbook', 'original'),
    'reward': ('tutorial', 'distance'),
    # The original system's mechanisms, each on its own (MECHANISMS below says where each is in the practical's code).
    'bumper_reading': ('latched', 'latest'),
    'choice_timer': ('since_choice', 'grid'),
    'side_beams': ('symmetric', 'original'),
    'wall_rules': ('original', 'nearest_side'),
    'guidance_rules': ('original', 'slow_spin'),
}
#: Timing models of a run: the graph's asynchrony (``ros``) or ``lockstep`` (the simulator's timings).
TIMING_MODELS = TIMINGS
#: ``goal_radius`` 0 (the default) means: the world file's ``goal.radius``; another value overrides it.
WORLD_GOAL_RADIUS = 0.0
#: ``start`` '' (the default) means: the trials after the first start where the world says (a fastsim world's
#: sidecar, else the world's start); ``X,Y`` overrides it. The first trial always starts at the world's start.
WORLD_START = ''


@dataclass(frozen=True)
class RunDefaults:
    """The defaults of a run's settings: the tutorial's choices, and for each of the original system's mechanisms the
    value :data:`MECHANISMS` gives (the original's where nothing pins ours)."""

    gating_type: str = 'qlearning'
    nb_trials: int = 50
    alpha: float = 0.4
    beta: float = 8.0
    gamma: float = 0.9
    seed: int = 0
    max_trial_duration: float = 600.0  # s of sim time
    goal_radius: float = WORLD_GOAL_RADIUS  # world units; 0: the world file's goal.radius
    start: str = WORLD_START  # 'X,Y': where the trials after the first start; '': the world's
    bump_reward: str = VARIANTS['bump_reward'][0]
    wall_follower: str = VARIANTS['wall_follower'][0]
    start_heading: str = VARIANTS['start_heading'][0]
    terminal: str = VARIANTS['terminal'][0]
    reward: str = VARIANTS['reward'][0]
    bumper_reading: str = VARIANTS['bumper_reading'][0]
    choice_timer: str = VARIANTS['choice_timer'][0]
    side_beams: str = VARIANTS['side_beams'][0]
    wall_rules: str = VARIANTS['wall_rules'][0]
    guidance_rules: str = VARIANTS['guidance_rules'][0]
    timing: str = TIMING_MODELS[0]
    real_time_factor: float = 20.0  # graph runs: simulated s per wall s

    def as_dict(self) -> dict[str, object]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


RUN_DEFAULTS = RunDefaults()
#: Where a run writes its files unless told otherwise, relative to the current directory (the gating and recorder
#: nodes' ``~output_dir``, the launch files' ``output_dir``: from the directory roslaunch was started from;
#: ``experiment --out``).
OUTPUT_DIR = 'results'

# --- without ROS: the pip distribution and the Gymnasium ids ---------------------

#: The pip distribution (pyproject.toml) and its extras, each with the module it brings: what a missing import asks
#: the user to install (tests/test_packaging.py checks them against pyproject.toml).
DISTRIBUTION = 'navstrat'
EXTRAS = {'gym': 'gymnasium', 'dask': 'distributed', 'notebook': 'nbclient'}
#: The Gymnasium environments (``import navstrat`` or ``import navigation_strategies.envs`` registers them).
GATING_ENV_ID = 'navstrat/Gating-v0'
WHEELS_ENV_ID = 'navstrat/Wheels-v0'


def install_hint(extra: str) -> str:
    """``pip install 'navstrat[<extra>]'``: what brings the extra's module (:data:`EXTRAS`)."""
    return f"pip install '{DISTRIBUTION}[{extra}]'"


# --- the original system's mechanisms -------------------------------------------------------------------------


class DefaultReason(str, Enum):  # (enum.StrEnum is Python 3.11's; the pip install runs on 3.10 too)
    """Why the default of a mechanism's variant takes the value it takes (the study's ledger, docs/fidelity.md).

    A default follows the original system's mechanism wherever the original has it and nothing pins ours, whatever
    the figures do; never because a figure moves toward the original's runs.
    """

    ORIGINAL = 'the original has it and nothing pins ours'
    PINNED = 'the design pins ours'
    QUIRK = "a quirk of the original's to avoid"

    def __str__(self) -> str:
        return self.value


class Mechanism(NamedTuple):
    """A mechanism of the original system, as a variant's values (the study's ledger, docs/fidelity.md).

    ``value``: the variant's value that does what the original does (``original``: what that is, ``where``: the file
    and lines of the practical's code that show it); ``other``: the value it is measured against (``other_does``: what
    that does); ``default``: which of the two the default takes, and why (``why``: the details).
    """

    variant: str
    value: str
    other: str
    where: str
    original: str
    other_does: str
    default: DefaultReason
    why: str

    @property
    def default_value(self) -> str:
        """The value the default takes: the original's, unless something pins the other."""
        return self.value if self.default is DefaultReason.ORIGINAL else self.other

    @property
    def non_default_value(self) -> str:
        """The value the default does not take (the study's extra runs of this mechanism)."""
        return self.other if self.default is DefaultReason.ORIGINAL else self.value

    @property
    def default_why(self) -> str:
        """The reason and its details, in one line."""
        return f'{self.default}: {self.why}'


MECHANISMS = (
    Mechanism('bumper_reading', 'latest', 'latched', 'strategy_gating.py 44-53, 199; radarGuidance.py 16-24, 109-113',
              'each node keeps the latest bumper message (a callback storing the value) and reads it at its tick',
              'a bumper reads true at a tick if any step since the previous tick set it (the messages OR-ed)',
              DefaultReason.PINNED,
              "every contact reaches the graph and the headless runner alike, whatever the machine's scheduling "
              '(the latest message loses a contact that ends between two ticks)'),
    Mechanism('choice_timer', 'grid', 'since_choice', 'strategy_gating.py 241, 276-278 (and 253-254, randomPersist)',
              'a timed choice at every 20th tick of the run (ts % 20 == 0), ts counting across trials',
              'a timed choice when 20 ticks have passed since the last choice (of any kind)',
              DefaultReason.QUIRK,
              'ts % 20 can follow a choice forced by a state change with a timed one a tick later'),
    Mechanism('start_heading', 'original', 'uniform', 'strategy_gating.py 180',
              'randrange(360)/2*math.pi under Python 2 (integer division): heading 0 or pi, 50/50',
              'heading uniform in [0, 2 pi)',
              DefaultReason.QUIRK, 'the code meant a uniform heading'),
    Mechanism('side_beams', 'original', 'symmetric', 'wallFollower.py 108-125',
              'side ranges projected on beams 10 and 189 (cos((189 - i) deg) on beams 144-198)',
              'beams 10 and 190, the side normals (+/-90 deg)',
              DefaultReason.PINNED,
              'the side normals, 10 and 190 (189 is 89 deg: an asymmetry, not a choice of the practical)'),
    Mechanism('wall_rules', 'original', 'nearest_side', 'wallFollower.py 74, 101-125, 131-184',
              'per-beam bands (a side is "ok" if any projected range is in [20, 30), "too far" in [30, 40)); the '
              'side decided by the raw (unprojected) minimum ranges; turns (0.9, 1) / (1, 0.9); wall lost: curve '
              '(1, 0.5) toward the last side; the beams 0-54 side first, and followed first',
              'the nearer projected side distance decides side and band; turns (0.5, 0.9) / (0.9, 0.5); wall '
              'lost: straight (1, 1); beams 144-198 followed first',
              DefaultReason.ORIGINAL,
              "the wall follower behaves as the tutorial's original (the thresholds, speeds and rules of the "
              "practical's code)"),
    Mechanism('guidance_rules', 'original', 'slow_spin', 'radarGuidance.py 60-68, 85-94, 105-143',
              'spins at v_fwd (1.5) to avoid a wall or face a goal behind; beams 55, 143 and 199 in no sector; '
              'both bumpers: the beams 144-198 side\'s spin (its bumper is tested first)',
              'spins at v_turn (0.75); the sectors tile the scan; both bumpers back up',
              DefaultReason.ORIGINAL,
              "the radar guidance behaves as the tutorial's original (the thresholds, speeds and sectors of the "
              "practical's code)"),
    Mechanism('terminal', 'original', 'tutorial', 'strategy_gating.py 166-195, 207-237, 278-293',
              'the +1 is learned at the goal tick itself, bootstrapping from the state of that tick (sensors from '
              'before the teleport); the next tick learns the step across the teleport (reward 0) and chooses',
              'the +1 is learned at the first tick after the reset, bootstrapping from the state seen there',
              DefaultReason.PINNED,
              "the goal update bootstraps from the state seen after the reset (the variant table's tutorial "
              "value), so that the goal's value is learned toward the start's, not the goal's"),
)
#: The profiles: a name for a set of variant values (``none`` first: the default). ``original``: the original's value
#: of every mechanism of :data:`MECHANISMS` (those the default already takes included). A profile sets each of its
#: variants that is left at its default.
PROFILES: dict[str, dict[str, str]] = {'none': {}, 'original': {m.variant: m.value for m in MECHANISMS}}
DEFAULT_PROFILE = 'none'
