"""Probe for the lockstep test: plays the gating's side of the lockstep protocol against simu_fastsim, prints JSON."""

import json
import time

import rospy
from std_msgs.msg import Float32

from navstrat_sim.contract import LOCKSTEP_SPEEDS_TOPIC, SPEED_LEFT_TOPIC, SPEED_RIGHT_TOPIC, TELEPORT_SERVICE
from navstrat_sim.lockstep import Ticks, lockstep_publisher
from navstrat_sim.msg import LockstepSpeeds
from navstrat_sim.rosutil import init_node_or_exit
from navstrat_sim.srv import Teleport

init_node_or_exit('lockstep_probe')
ticks = Ticks()
answer = lockstep_publisher(LOCKSTEP_SPEEDS_TOPIC, LockstepSpeeds)
plain = [rospy.Publisher(t, Float32, queue_size=1) for t in (SPEED_LEFT_TOPIC, SPEED_RIGHT_TOPIC)]
rospy.wait_for_service(TELEPORT_SERVICE, timeout=30)
teleport = rospy.ServiceProxy(TELEPORT_SERVICE, Teleport)
seen = []


def record(tick):
    seen.append({'tick': tick.tick, 'step': tick.step, 'stamp': tick.stamp.to_sec(), 'x': tick.x, 'y': tick.y,
                 'bumpers': [tick.left_bumper, tick.right_bumper], 'beams': len(tick.ranges),
                 'radars': list(tick.radars)})
    return tick


def step(left, right):
    answer.publish(LockstepSpeeds(tick=ticks.last, speed_left=left, speed_right=right))
    return record(ticks.next())


teleport(300, 100, 0)
record(ticks.next())          # tick 0: the start teleport, no step taken
step(1.0, 1.0)                # tick 1: 3 steps straight on
step(1.0, 1.0)                # tick 2
time.sleep(0.5)               # (as fast as it can, yet it takes no step while unanswered)
teleport(300, 100, 0)
record(ticks.next())          # tick 3: the teleport's, at the same step
for publisher in plain:       # the plain speed topics do not drive a lockstep simulator
    publisher.publish(2.0)
time.sleep(0.3)
step(0.0, 0.0)                # tick 4: 3 steps at rest
teleport(580, 300, 0)         # facing the right border (x = 594) from 4 units away
record(ticks.next())          # tick 5
step(2.0, 2.0)                # tick 6: into the wall
step(-2.0, -2.0)              # tick 7: away from it again, no contact
print(json.dumps({"ticks": seen}))
