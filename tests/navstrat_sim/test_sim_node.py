"""Integration: a real roscore + sim.launch on a free port, every topic read, teleport called."""

import json
import math
import re
from pathlib import Path

import pytest

from navstrat_sim.contract import STEP_DT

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

    # Each step of the drive moved the centre 1 unit (both wheels at 1), 2 R sin(alpha / 2) with R = 10 and
    # alpha = 1 / 20 (one wheel's command arrived a step before the other's: two topics), or not at all (the
    # watchdog stopped the wheels when this busy machine held the probe back more than 1 s of sim time).
    drive = out['drive']
    assert all(round((b[0] - a[0]) / STEP_DT) == 1 for a, b in zip(drive, drive[1:]))  # one odometry per step
    one_wheel = 2 * 10 * math.sin(1 / 20 / 2)
    moves = [math.dist(a[1:], b[1:]) for a, b in zip(drive, drive[1:])]
    assert all(min(abs(d - 1.0), abs(d - one_wheel), d) < 1e-6 for d in moves), moves
    assert sum(moves) >= 30  # at least 1 s of sim time driven
    assert out['watchdog_drift'] == pytest.approx(0, abs=1e-6)
    nan_pose = out['pose_after_nan']
    turned = math.remainder(nan_pose[2] - out['pose_before_nan'][2], math.tau)
    assert turned > 0.1  # only the right wheel moved: turned left, the sim kept running

    assert out['teleport_near_wall'] is True
    assert out['bumps']['left'] > 0 and out['bumps']['right'] > 0  # head-on into the right border
    assert out['pose_at_wall'][0] <= 594 - 10 + 1e-6
    assert 'refusing non-finite speed_left' in launch.log()
    assert 'teleport to (300, 296, 0) refused' in launch.log()


def test_sim_node_without_master_exits_with_one_clear_line(python, tmp_path):
    """After waiting for a master (1 s here instead of MASTER_WAIT's 10: the same loop, given up sooner)."""
    import os
    import subprocess

    from navstrat_sim.rosutil import MASTER_WAIT_ENV

    from tests.helpers import free_port

    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{free_port()}', ROS_HOME=str(tmp_path))
    result = subprocess.run(['rosrun', 'navstrat_sim', 'simu_fastsim'], env={**env, MASTER_WAIT_ENV: '1'},
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    assert 'simu_fastsim: waiting for the ROS master at http://127.0.0.1' in result.stderr
    assert 'no ROS master at http://127.0.0.1' in result.stderr
    assert 'Traceback' not in result.stderr
    result = subprocess.run(['rosrun', 'navstrat_sim', 'simu_fastsim'], env={**env, MASTER_WAIT_ENV: 'soon'},
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stderr.splitlines()[-1] == f'simu_fastsim: {MASTER_WAIT_ENV}=soon is not a number of seconds (0 or more)'


def test_a_node_waits_master_wait_seconds_for_a_master_unless_told_otherwise(monkeypatch):
    """The README's figure is MASTER_WAIT."""
    from navstrat_sim.rosutil import MASTER_WAIT, MASTER_WAIT_ENV, master_wait

    monkeypatch.delenv(MASTER_WAIT_ENV, raising=False)
    assert master_wait('node') == MASTER_WAIT
    readme = (Path(__file__).parents[2] / 'README.md').read_text()
    assert f'waits {MASTER_WAIT:g} s for one\n(`{MASTER_WAIT_ENV}=SECONDS`' in readme
    monkeypatch.setenv(MASTER_WAIT_ENV, '0')
    assert master_wait('node') == 0.0
    for bad in ('-1', 'nan', ''):
        monkeypatch.setenv(MASTER_WAIT_ENV, bad)
        with pytest.raises(SystemExit) as ended:
            master_wait('node')
        assert ended.value.code == 2


def test_bad_world_file_exits_with_one_clear_line(roslaunch, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('field: {width: 10}\n')
    launch = roslaunch('navstrat_sim', 'sim.launch', f'world:={bad}')
    assert launch.wait(60) is not None
    log = launch.log()
    assert f'simu_fastsim: {bad}: missing walls, goal, start' in log, log
    assert 'Traceback' not in log


TICK_PROBE = '''
import json, time
import rospy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float32
from navstrat_sim.rosutil import TickRate
from navstrat_sim.srv import Teleport

import rosgraph

def sim_time_set():  # rospy reads /use_sim_time once, at init: wait for the launch to set it
    try:
        return rosgraph.Master('/tick_probe').hasParam('/use_sim_time')
    except OSError:  # no master yet
        return False

while not sim_time_set():
    time.sleep(0.1)
rospy.init_node('tick_probe')
clock = [0]
rospy.Subscriber('/clock', Clock, lambda m: clock.__setitem__(0, m.clock.to_nsec()))
odom = {}
rospy.Subscriber('/simu_fastsim/odom', Odometry,
                 lambda m: odom.__setitem__(m.header.stamp.to_nsec(), m.twist.twist.linear.x))
scan_stamp = [None]

def on_scan(msg):  # a slow subscriber: 5 ms per scan are 7 steps at factor 50
    time.sleep(0.005)
    scan_stamp[0] = msg.header.stamp.to_sec()

rospy.Subscriber('/simu_fastsim/laser_scan', LaserScan, on_scan, queue_size=1)
topics = ['/simu_fastsim/speed_left', '/simu_fastsim/speed_right']
pubs = [rospy.Publisher(t, Float32, queue_size=1) for t in topics]  # queued: may leave after the report
rospy.wait_for_service('/simu_fastsim/teleport')
rospy.ServiceProxy('/simu_fastsim/teleport', Teleport)(300, 100, 0)  # 294 units free ahead
rate = TickRate(10, published=topics, inputs=[lambda: scan_stamp[0]])
deadline = time.monotonic() + 60  # until the simulator is connected to the tick reports and to the speeds
while time.monotonic() < deadline and not (rate._publisher.get_num_connections()
                                           and all(pub.get_num_connections() for pub in pubs)):
    time.sleep(0.01)
ticks = []
for i in range(25):
    woke, scan = rospy.get_rostime().to_nsec(), scan_stamp[0]
    time.sleep(0.02)  # a slow node: 20 ms of wall time are 30 steps at factor 50
    speed = 1.0 + i % 2
    for pub in pubs:
        pub.publish(Float32(speed))
    ticks.append((woke, clock[0], speed, scan))
    rate.sleep()
# Now hang past the tick that is due: the simulator gives up on this node and runs on (waited for until /clock is
# 3 s of sim time on, or 60 s of wall time: a simulator still waiting for this node would stop within one tick).
hang_start = clock[0]
deadline = time.monotonic() + 60
while clock[0] - hang_start <= 3e9 and time.monotonic() < deadline:
    time.sleep(0.01)
print(json.dumps({'ticks': ticks, 'odom': sorted(odom.items()), 'hang': [hang_start, clock[0]]}))
'''


def test_sim_time_waits_for_the_ticks_of_slow_nodes(roslaunch, python):
    launch = roslaunch('navstrat_sim', 'sim.launch', 'real_time_factor:=50')
    result = launch.run(python, '-c', TICK_PROBE, timeout=90)
    assert result.returncode == 0, result.stderr + launch.log()
    out = json.loads(result.stdout.strip().splitlines()[-1])
    ticks = out['ticks'][2:]  # the first two: late after the set-up above, unknown to the simulator
    step_ns = 1e9 / 30
    # While the node works on a tick, no step is taken (unsynchronised: ~30 steps per tick).
    assert [seen for _, seen, _, _ in ticks] == [woke for woke, _, _, _ in ticks]
    # Each tick had a scan of the previous step or newer, although the scan subscriber lags.
    assert all(scan >= woke / 1e9 - 1 / 30 - 1e-6 for woke, _, _, scan in ticks), ticks
    # Ticks stay on the 0.1 s grid of sim time: 2, 3 or 4 steps apart.
    gaps = [round((b[0] - a[0]) / step_ns) for a, b in zip(ticks, ticks[1:])]
    assert set(gaps) <= {2, 3, 4} and sum(gaps) / len(gaps) == pytest.approx(3, abs=0.2), gaps
    # The speed a tick commands drives the very next step (odom twist = speed per step / dt).
    # Except at a tick the simulator gave up waiting for (a machine so busy that one wheel's message took longer
    # than tick_wait_limit: its log says so, and that step drives with the other wheel's old speed), and at the
    # tick after it: the node is not waited for again until its late report arrives, which may be after that
    # tick's /clock (the node docstring's "not waited for again until it reports"). Few of them.
    log = launch.log()
    gave_up = [float(t) for t in re.findall(r'did not finish its tick at sim time ([0-9.]+) s', log)]
    unsynchronised = lambda woke: any(-2e-3 < woke / 1e9 - g < 0.1 + 2e-3 for g in gave_up)  # noqa: E731
    checked = [t for t in ticks if not unsynchronised(t[0])]
    assert len(checked) >= len(ticks) - 6, gave_up
    odom = dict(out['odom'])
    stamps = sorted(odom)
    for woke, _, speed, _ in checked:
        following = min(s for s in stamps if s > woke)
        assert following - woke == pytest.approx(step_ns, abs=1e3)
        assert odom[following] == pytest.approx(speed * 30, rel=1e-3), (woke, speed, gave_up)
    # A node that hangs is waited for tick_wait_limit (0.5 s), then forgotten: sim time runs on for many ticks (a
    # simulator still waiting for it would stop within one tick, 0.1 s).
    hang_start, hang_end = out['hang']
    assert (hang_end - hang_start) / 1e9 > 3
    assert 'did not finish its tick' in launch.log()
