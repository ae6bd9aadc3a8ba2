"""Probe for the simulator integration test: talks to a running simu_fastsim, prints JSON."""

import json
import math
import sys
import time

import rospy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Float32, Int16MultiArray
from tf2_msgs.msg import TFMessage

from navstrat_sim.srv import Teleport

TOPICS = {
    '/simu_fastsim/laser_scan': LaserScan,
    '/simu_fastsim/radars': Int16MultiArray,
    '/simu_fastsim/left_bumper': Bool,
    '/simu_fastsim/right_bumper': Bool,
    '/simu_fastsim/odom': Odometry,
    '/tf': TFMessage,
    '/clock': Clock,
}
last = {}
bumps = {'left': 0, 'right': 0}
drive = []  # (sim time, x, y) of every odometry message while `recording`
recording = False


def keep(topic):
    def callback(msg):
        last[topic] = msg
        if topic.endswith('left_bumper') and msg.data:
            bumps['left'] += 1
        if topic.endswith('right_bumper') and msg.data:
            bumps['right'] += 1
        if recording and topic.endswith('odom'):
            drive.append((msg.header.stamp.to_sec(), msg.pose.pose.position.x, msg.pose.pose.position.y))
    return callback


def wait_sim(seconds):
    """Waits for `seconds` of sim time (the sim drives /clock)."""
    end = last['/clock'].clock.to_sec() + seconds
    deadline = time.monotonic() + 60
    while last['/clock'].clock.to_sec() < end and time.monotonic() < deadline:
        time.sleep(0.01)


def pose():
    p = last['/simu_fastsim/odom'].pose.pose
    return [p.position.x, p.position.y, 2 * math.atan2(p.orientation.z, p.orientation.w)]


def main():
    rospy.init_node('sim_probe')
    for topic, kind in TOPICS.items():
        rospy.Subscriber(topic, kind, keep(topic))
    deadline = time.monotonic() + 30
    while len(last) < len(TOPICS) and time.monotonic() < deadline:
        time.sleep(0.05)
    out = {'topics': sorted(last)}
    if len(last) < len(TOPICS):
        print(json.dumps(out))
        return 1
    scan = last['/simu_fastsim/laser_scan']
    out['scan'] = {'n': len(scan.ranges), 'angle_min': scan.angle_min, 'angle_max': scan.angle_max,
                   'angle_increment': scan.angle_increment, 'range_max': scan.range_max,
                   'frame': scan.header.frame_id, 'stamp': scan.header.stamp.to_sec()}
    out['odom_frames'] = [last['/simu_fastsim/odom'].header.frame_id, last['/simu_fastsim/odom'].child_frame_id]
    out['tf_frames'] = [last['/tf'].transforms[0].header.frame_id, last['/tf'].transforms[0].child_frame_id]
    rospy.wait_for_service('/simu_fastsim/teleport', timeout=10)
    teleport = rospy.ServiceProxy('/simu_fastsim/teleport', Teleport)
    out['teleport_free'] = teleport(300, 100, 0.0).ack
    out['teleport_wall'] = teleport(300, 296, 0.0).ack
    out['teleport_outside'] = teleport(-50, 100, 0.0).ack
    wait_sim(0.2)
    out['pose_after_teleport'] = pose()
    out['laser_ahead'] = last['/simu_fastsim/laser_scan'].ranges[100]
    out['radar'] = list(last['/simu_fastsim/radars'].data)

    left = rospy.Publisher('/simu_fastsim/speed_left', Float32, queue_size=10)
    right = rospy.Publisher('/simu_fastsim/speed_right', Float32, queue_size=10)
    deadline = time.monotonic() + 60
    while not (left.get_num_connections() and right.get_num_connections()) and time.monotonic() < deadline:
        time.sleep(0.01)  # until the simulator is connected to both: a command published before would be lost
    global recording
    recording = True
    for _ in range(30):  # 1 unit per step, repeated well within the watchdog (unless this probe is held back)
        left.publish(Float32(1.0))
        right.publish(Float32(1.0))
        wait_sim(0.1)
    recording = False
    out['drive'] = drive
    wait_sim(1.5)  # no command for > 1 s of sim time: the watchdog stops the robot
    stopped = pose()
    wait_sim(1.0)
    out['watchdog_drift'] = math.hypot(pose()[0] - stopped[0], pose()[1] - stopped[1])

    out['pose_before_nan'] = pose()
    for _ in range(10):
        left.publish(Float32(float('nan')))
        right.publish(Float32(1.0))
        wait_sim(0.1)
    out['pose_after_nan'] = pose()  # left = 0, right = 1: a slow left turn about the left wheel

    out['teleport_near_wall'] = teleport(594 - 10.5, 100, 0.0).ack
    wait_sim(0.2)
    bumps['left'] = bumps['right'] = 0
    for _ in range(10):
        left.publish(Float32(1.0))
        right.publish(Float32(1.0))
        wait_sim(0.1)
    out['bumps'] = dict(bumps)
    out['pose_at_wall'] = pose()
    print(json.dumps(out))
    return 0


if __name__ == '__main__':
    sys.exit(main())
