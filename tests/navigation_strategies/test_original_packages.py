"""The original practical's packages: fastsim's Teleport and subsomption's Channel are ours, and its scripts run."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / 'catkin_ws' / 'src'
GATING = Path(__file__).with_name('original_style_gating.py')


@pytest.mark.parametrize('original, ours', [('fastsim/srv/Teleport.srv', 'navstrat_sim/srv/Teleport.srv'),
                                            ('subsomption/msg/Channel.msg', 'navigation_strategies/msg/Channel.msg')])
def test_each_definition_is_written_once(original, ours):
    assert (SRC / original).is_symlink()  # a link committed in git, not a copy that could drift
    assert os.path.samefile(SRC / original, SRC / ours)


def test_the_generated_classes_have_our_md5sums():
    from fastsim.srv import Teleport as OriginalTeleport, TeleportRequest as OriginalRequest
    from navigation_strategies.msg import Channel
    from navstrat_sim.srv import Teleport, TeleportRequest
    from subsomption.msg import Channel as OriginalChannel

    assert OriginalTeleport._type == 'fastsim/Teleport' and OriginalChannel._type == 'subsomption/Channel'
    assert OriginalTeleport._md5sum == Teleport._md5sum
    assert OriginalRequest._md5sum == TeleportRequest._md5sum
    assert OriginalChannel._md5sum == Channel._md5sum
    assert OriginalChannel.__slots__ == Channel.__slots__ and OriginalChannel._slot_types == Channel._slot_types


@pytest.mark.ros
def test_an_original_style_gating_script_drives_the_robot_with_our_sim_and_strategies(roslaunch, python):
    launch = roslaunch('navigation_strategies', 'sim_and_strategies.launch', 'real_time_factor:=5',
                       'start_wall_follower:=false')
    result = launch.run(python, str(GATING), timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr + launch.log()
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out['ack'] is True and out['channel_type'] == 'subsomption/Channel'
    assert out['received'][0] == 0 and out['received'][1] > 10  # our guidance node, heard as subsomption/Channel
    assert out['activated'] is True
    assert out['start'] == pytest.approx([300, 40], abs=1)  # fastsim's numbers: the start below the trap
    goal = (300, 480)
    assert math.dist(out['end'], goal) < math.dist(out['start'], goal) - 30  # 3 s of guidance: towards the goal
