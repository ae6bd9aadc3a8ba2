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
run settings           :data:`RUN_DEFAULTS` (the tutorial's choices) and the
                       allowed values of each variant, :data:`VARIANTS`
=====================  =======================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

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

#: Each variant's allowed values, the tutorial's choice first (it is the default).
VARIANTS: dict[str, tuple[str, ...]] = {
    'bump_reward': ('tick', 'onset'),
    'wall_follower': ('original', 'fixed'),
    'start_heading': ('uniform', 'original'),
    'terminal': ('tutorial', 'textbook'),
    'reward': ('tutorial', 'distance'),
}
#: Timing models of a run: the graph's asynchrony (``ros``) or ``lockstep`` (the simulator's timings).
TIMING_MODELS = TIMINGS
#: ``goal_radius`` 0 (the default) means: the world file's ``goal.radius``; another value overrides it.
WORLD_GOAL_RADIUS = 0.0


@dataclass(frozen=True)
class RunDefaults:
    """The defaults of a run's settings: the tutorial's choices."""

    gating_type: str = 'qlearning'
    nb_trials: int = 50
    alpha: float = 0.4
    beta: float = 8.0
    gamma: float = 0.9
    seed: int = 0
    max_trial_duration: float = 600.0  # s of sim time
    goal_radius: float = WORLD_GOAL_RADIUS  # world units; 0: the world file's goal.radius
    bump_reward: str = VARIANTS['bump_reward'][0]
    wall_follower: str = VARIANTS['wall_follower'][0]
    start_heading: str = VARIANTS['start_heading'][0]
    terminal: str = VARIANTS['terminal'][0]
    reward: str = VARIANTS['reward'][0]
    timing: str = TIMING_MODELS[0]
    real_time_factor: float = 20.0  # graph runs: simulated s per wall s

    def as_dict(self) -> dict[str, object]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


RUN_DEFAULTS = RunDefaults()
#: Where a run writes its files unless told otherwise, relative to the current directory (the gating and recorder
#: nodes' ``~output_dir``, the launch files' ``output_dir``, ``experiment --out``).
OUTPUT_DIR = 'results'
