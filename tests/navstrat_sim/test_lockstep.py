"""Integration: simu_fastsim with timing lockstep takes exactly 3 steps per answered tick and nothing more."""

import json
from pathlib import Path

import pytest

from navstrat_sim.contract import STEP_DT, STEPS_PER_TICK

pytestmark = pytest.mark.ros

PROBE = Path(__file__).with_name('lockstep_probe.py')


def test_lockstep_sim_takes_three_steps_per_answer_and_announces_teleports(roslaunch, python):
    launch = roslaunch('navstrat_sim', 'sim.launch', 'timing:=lockstep', 'real_time_factor:=0')
    result = launch.run(python, str(PROBE), timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr + launch.log()
    out = json.loads(result.stdout.strip().splitlines()[-1])
    ticks = out['ticks']
    assert [t['tick'] for t in ticks] == list(range(8))  # numbered in order, none skipped
    assert [t['step'] for t in ticks] == [0, 3, 6, 6, 9, 9, 12, 15]  # no step unanswered; teleports announce at the same step
    assert [t['stamp'] for t in ticks] == pytest.approx([t['step'] * STEP_DT for t in ticks])
    assert [t['x'] for t in ticks[:4]] == pytest.approx([300, 300 + STEPS_PER_TICK, 300 + 2 * STEPS_PER_TICK, 300])
    assert ticks[4]['x'] == pytest.approx(300)  # the plain speed topics did not drive it
    assert all(t['beams'] == 200 and len(t['radars']) == 1 for t in ticks)
    assert [t['bumpers'] for t in ticks[5:]] == [[False, False], [True, True], [False, False]]  # OR over its steps
