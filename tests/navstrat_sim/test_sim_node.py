"""Integration: a real roscore + sim.launch on a free port, every topic read, teleport called."""

import json
import math
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

PROBE = Path(__file__).with_name('sim_probe.py')


def test_sim_launch_publishes_every_topic_and_serves_teleport(roslaunch, python):
    launch = roslaunch('navstrat_sim', 'sim.launch', 'real_time_factor:=4')
    result = launch.run(python, str(PROBE), timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr + launch.log()
    out = json.loads(result.stdout.strip().splitlines()[-1])

    scan = out['scan']
    assert scan['n'] == 200 and scan['frame'] == 'base_laser_link'
    assert scan['angle_min'] == pytest.approx(math.radians(-100))
    assert scan['angle_max'] == pytest.approx(math.radians(99))
    assert scan['angle_increment'] == pytest.approx(math.radians(1))
    assert scan['range_max'] == 3000
    assert out['odom_frames'] == ['odom', 'base_link'] and out['tf_frames'] == ['odom', 'base_link']

    assert out['teleport_free'] is True
    assert out['teleport_wall'] is False and out['teleport_outside'] is False
    assert out['pose_after_teleport'] == pytest.approx([300, 100, 0], abs=1e-4)
    assert out['laser_ahead'] == pytest.approx(294, abs=1e-3)
    assert out['radar'] == [2]  # goal (300, 480) at +90 deg from (300, 100) heading 0: [90, 135) is slice 2

    driven = out['pose_after_driving'][0] - 300
    assert 60 < driven < 120  # ~90 steps of 1 unit over 3 s of sim time
    assert out['watchdog_drift'] == pytest.approx(0, abs=1e-6)
    nan_pose = out['pose_after_nan']
    assert nan_pose[2] > 0.1  # only the right wheel moved: turned left, the sim kept running

    assert out['teleport_near_wall'] is True
    assert out['bumps']['left'] > 0 and out['bumps']['right'] > 0  # head-on into the right border
    assert out['pose_at_wall'][0] <= 594 - 10 + 1e-6
    assert 'refusing non-finite speed_left' in launch.log()
    assert 'teleport to (300, 296, 0) refused' in launch.log()


def test_sim_node_without_master_exits_with_one_clear_line(python, tmp_path):
    import os
    import subprocess

    from ..conftest import free_port

    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{free_port()}', ROS_HOME=str(tmp_path))
    result = subprocess.run(['rosrun', 'navstrat_sim', 'simu_fastsim'], env=env, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 1
    assert 'no ROS master at http://127.0.0.1' in result.stderr
    assert 'Traceback' not in result.stderr


def test_bad_world_file_exits_with_one_clear_line(roslaunch, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('field: {width: 10}\n')
    launch = roslaunch('navstrat_sim', 'sim.launch', f'world:={bad}')
    assert launch.wait(60) is not None
    log = launch.log()
    assert f'simu_fastsim: {bad}: missing walls, goal, start' in log, log
    assert 'Traceback' not in log


SYNC_PROBE = '''
import sys, time
import rospy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float32
rospy.init_node('sync_probe')
clock = []
rospy.Subscriber('/clock', Clock, lambda m: clock.append(m.clock.to_sec()))
pub = rospy.Publisher('/test_sync', Float32, queue_size=1)
time.sleep(2.0)
pub.publish(Float32(1.0))  # one message, then silence: the consumer "lags"
time.sleep(1.0)
before = clock[-1]
time.sleep(2.0)
print(before, clock[-1])
'''


def test_sim_time_waits_for_a_lagging_sync_topic(roslaunch, python):
    launch = roslaunch('navstrat_sim', 'sim.launch', 'real_time_factor:=50', 'sync_topics:=/test_sync')
    result = launch.run(python, '-c', SYNC_PROBE, timeout=60)
    assert result.returncode == 0, result.stderr + launch.log()
    before, after = map(float, result.stdout.split()[-2:])
    # Unsynchronised, 2 s of wall time at factor 50 would be 100 s of sim time; waiting for the
    # silent topic (until the 1 s watchdog) lets through only a few steps of 0.5 s wall each.
    assert after - before < 0.5, (before, after)
