"""What the simulator promises its users: robot and sensor facts, names of topics, frames and services.

Pure (standard library only): the strategies, the gating, the headless runner
and the bag analysis import these facts from here instead of restating them.

======================  ==========================================================
robot                   disc of radius ``ROBOT_RADIUS`` (10), wheel base
                        ``WHEEL_BASE`` (20), differential drive
step                    ``STEP_DT`` = 1/30 s of simulated time; wheel speeds are
                        world units per step (1.0 = 30 units/s)
laser                   ``LASER_BEAMS`` (200) beams, beam i at heading +
                        (``LASER_FIRST_BEAM_DEG`` + i) deg, i.e. -100..+99 deg
                        (beam 0 on the robot's right, 100 straight ahead);
                        ranges from the robot centre, at most ``LASER_MAX_RANGE``
radar                   ``RADAR_SLICES`` (8) slices of 45 deg, slice 0 front-left
                        [0, 45 deg) counter-clockwise to slice 7 front-right;
                        walls do not block it
======================  ==========================================================
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import NamedTuple

STEP_DT = 1.0 / 30.0  # s of simulated time per step (fastsim's 30 Hz)
ROBOT_RADIUS = 10.0
WHEEL_BASE = 20.0
LASER_BEAMS = 200
LASER_FIRST_BEAM_DEG = -100  # beam i points at heading + (i - 100) deg
LASER_INCREMENT_DEG = 1
LASER_LAST_BEAM_DEG = LASER_FIRST_BEAM_DEG + LASER_INCREMENT_DEG * (LASER_BEAMS - 1)  # +99
LASER_MAX_RANGE = 3000.0
RADAR_SLICES = 8
STEPS_PER_TICK = 3  # simulation steps per tick of the 10 Hz nodes (30 Hz / 10 Hz)

#: How the simulator's steps are timed against the nodes (``~timing``): ``ros`` paces on wall time and waits for the
#: nodes' tick reports (the tick barrier); ``lockstep`` takes exactly ``STEPS_PER_TICK`` steps per tick and waits,
#: without a time limit, for the gating's speeds of each tick (see :mod:`navstrat_sim.lockstep`).
TIMINGS = ('ros', 'lockstep')

#: The simulator node, its namespace, its topics and its service (fastsim's names, so the tutorial's scripts run).
NODE_NAME = 'simu_fastsim'
NAMESPACE = f'/{NODE_NAME}'
LASER_TOPIC = f'{NAMESPACE}/laser_scan'
RADAR_TOPIC = f'{NAMESPACE}/radars'
LEFT_BUMPER_TOPIC = f'{NAMESPACE}/left_bumper'
RIGHT_BUMPER_TOPIC = f'{NAMESPACE}/right_bumper'
ODOM_TOPIC = f'{NAMESPACE}/odom'
SPEED_LEFT_TOPIC = f'{NAMESPACE}/speed_left'
SPEED_RIGHT_TOPIC = f'{NAMESPACE}/speed_right'
TELEPORT_SERVICE = f'{NAMESPACE}/teleport'
TICK_TOPIC = f'{NAMESPACE}/tick_done'
#: std_msgs/ColorRGBA: the colour of the pybullet window's trail from now on (whoever knows what it means sends it).
TRAIL_COLOUR_TOPIC = f'{NAMESPACE}/trail_colour'
#: lockstep timing only: the ticks announced (LockstepTick, latched) and the gating's speeds of each (LockstepSpeeds).
LOCKSTEP_TICK_TOPIC = f'{NAMESPACE}/lockstep/tick'
LOCKSTEP_SPEEDS_TOPIC = f'{NAMESPACE}/lockstep/speeds'
#: Every topic the simulator publishes on, in its namespace.
SENSOR_TOPICS = (LASER_TOPIC, RADAR_TOPIC, LEFT_BUMPER_TOPIC, RIGHT_BUMPER_TOPIC, ODOM_TOPIC)

#: tf frames (REP-105): the field is ``odom``; the laser sits at the robot's centre.
ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'
LASER_FRAME = 'base_laser_link'


class Pose(NamedTuple):
    """A robot pose in world units: centre (x, y), heading theta (rad, counter-clockwise from +x)."""

    x: float
    y: float
    theta: float


def yaw_quaternion(theta: float) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) of a heading theta (rad) about the z axis: the odometry's and tf's orientation."""
    return 0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2)


def quaternion_yaw(x: float, y: float, z: float, w: float) -> float:
    """The heading (rad, about z, in [-pi, pi]) of an orientation quaternion: the inverse of :func:`yaw_quaternion`."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


#: The field's colours in every view (the pybullet window, RViz, the pictures), as ``#rrggbb``.
WALL_COLOUR = '#595959'
FLOOR_COLOUR = '#f2f2f2'
GOAL_COLOUR = '#ffd700'  # gold: the reward radius
START_COLOUR = '#2ca02c'  # matplotlib's tab:green


def rgba(colour: str, alpha: float = 1.0) -> tuple[float, float, float, float]:
    """A ``#rrggbb`` colour as red, green, blue and ``alpha``, each in [0, 1]."""
    text = colour.lstrip('#')
    red, green, blue = (int(text[i:i + 2], 16) / 255.0 for i in (0, 2, 4))
    return red, green, blue, alpha


PACKAGE = 'navstrat_sim'


#: Where a pip-installed package keeps the data files of its catkin package (``<package>/share/worlds``,
#: ``<package>/share/msg``: pyproject.toml puts them there).
INSTALLED_SHARE = 'share'


def package_share(package: str, module_file: str) -> Path:
    """The folder of a catkin package's ``package.xml`` (where ``worlds/``, ``msg/`` and ``launch/`` live).

    Installed with pip (the ``navstrat`` distribution) the data files lie in the Python package's
    :data:`INSTALLED_SHARE` folder, found first. In a devel space or a source checkout the module lies under the
    package's ``src/``, so the package is the nearest parent holding ``package.xml``; a module installed by
    ``catkin_make install`` has none above it and finds its package through ``ROS_PACKAGE_PATH``
    (``share/<package>``), as ``rospack`` does.
    """
    def is_package(folder: Path) -> bool:
        manifest = folder / 'package.xml'
        return manifest.is_file() and f'<name>{package}</name>' in manifest.read_text(errors='replace')

    parents = Path(module_file).resolve().parents
    for folder in parents:
        if folder.name == package and (folder / INSTALLED_SHARE).is_dir():
            return folder / INSTALLED_SHARE
    for folder in parents:
        if is_package(folder):
            return folder
    for root in os.environ.get('ROS_PACKAGE_PATH', '').split(os.pathsep):
        for candidate in (Path(root) / package, Path(root)):
            if root and is_package(candidate):
                return candidate
    msg = (f'cannot find the data files of {package} (no {INSTALLED_SHARE}/ folder in its Python package, no package.xml '
           f'above {module_file}, none on ROS_PACKAGE_PATH)')
    raise FileNotFoundError(msg)


def share_dir() -> Path:
    """This package's folder (``worlds/``, ``launch/``, ``msg/``)."""
    return package_share(PACKAGE, __file__)
