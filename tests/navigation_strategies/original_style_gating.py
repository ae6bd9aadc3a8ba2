#!/usr/bin/env python
# A gating node written as the original practical's strategy_gating.py is (its imports, topics, service and
# message handling), after only its Python 3 fixes: it teleports the robot to the start with fastsim's Teleport,
# then drives it with the guidance channel (subsomption's Channel) for 3 s, and prints what happened as JSON.

import json
import math
import rospy
from std_msgs.msg import Float32
from nav_msgs.msg import Odometry
from fastsim.srv import *
from subsomption.msg import Channel

channel = []
odom = Odometry()
received = [0, 0]


class CallBack_module_cl(object):

    def __init__(self, num):
        self.num = num

    def __call__(self, data):
        channel[self.num] = data
        received[self.num] += 1


def callback_odom(data):
    global odom
    odom = data


def strategy_gating(nbCh):
    rospy.init_node('strategy_gating', anonymous=True)
    pub_l = rospy.Publisher('/simu_fastsim/speed_left', Float32, queue_size=10)
    pub_r = rospy.Publisher('/simu_fastsim/speed_right', Float32, queue_size=10)
    for n in range(nbCh):
        rospy.Subscriber("/navigation_strategies/channel" + str(n), Channel, CallBack_module_cl(n))
    rospy.Subscriber("/simu_fastsim/odom", Odometry, callback_odom)

    rospy.wait_for_service('simu_fastsim/teleport')
    try:
        teleport = rospy.ServiceProxy('simu_fastsim/teleport', Teleport)
        resp1 = teleport(300, 40, math.pi / 2)
    except rospy.ServiceException as e:  # Python 3 fix: was `except rospy.ServiceException, e:`
        print("Service call failed: %s" % e)
        raise
    r = rospy.Rate(10)
    while odom.header.stamp.to_sec() == 0 or abs(odom.pose.pose.position.y - 40) > 1:  # the teleport shows
        r.sleep()
    start = (odom.pose.pose.position.x, odom.pose.pose.position.y)
    ticks = 0
    while not rospy.is_shutdown() and ticks < 30:
        choice = 1  # guidance
        speed_l = channel[choice].speed_left
        speed_r = channel[choice].speed_right
        pub_l.publish(speed_l)
        pub_r.publish(speed_r)
        ticks += 1
        r.sleep()
    end = (odom.pose.pose.position.x, odom.pose.pose.position.y)
    print(json.dumps({'ack': resp1.ack, 'start': start, 'end': end, 'received': received,
                      'channel_type': Channel._type, 'activated': channel[1].activated}))


if __name__ == '__main__':
    v = Channel()
    v.activated = False
    v.speed_left = 0
    v.speed_right = 0
    channel = [v for i in range(2)]
    try:
        strategy_gating(2)
    except rospy.ROSInterruptException:
        pass
