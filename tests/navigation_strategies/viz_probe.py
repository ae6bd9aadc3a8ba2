"""Listens to the viz node's topics for a while and prints what it saw as one JSON line (for test_viz.py).

Usage: viz_probe.py SECONDS [--until TEXT]: stops early once a status text contains TEXT.
"""

from __future__ import annotations

import json
import sys
import threading
import time


def main() -> None:
    import rospy
    from visualization_msgs.msg import Marker, MarkerArray

    from navigation_strategies.core.contract import VIZ_FIELD_TOPIC, VIZ_ROBOT_TOPIC, VIZ_STATUS_TOPIC, VIZ_TRAIL_TOPIC

    seconds = float(sys.argv[1])
    until = sys.argv[sys.argv.index('--until') + 1] if '--until' in sys.argv else None
    rospy.init_node('viz_probe', anonymous=True, disable_signals=True)
    lock = threading.Lock()
    seen = {'field': None, 'robot': [], 'trail': [], 'status': [], 'frames': set()}
    done = threading.Event()

    def on_field(msg):
        with lock:
            adds = [m for m in msg.markers if m.action == Marker.ADD]
            seen['field'] = {
                'namespaces': sorted({m.ns for m in adds}),
                'walls': [[m.type, m.scale.x, m.scale.y] for m in adds if m.ns == 'walls'],
                'goal': [[m.pose.position.x, m.pose.position.y, m.scale.x] for m in adds if m.ns == 'goal'],
            }
            seen['frames'].update(m.header.frame_id for m in adds)

    def on_robot(msg):
        with lock:
            disc = msg.markers[0]
            seen['robot'].append([disc.pose.position.x, disc.pose.position.y, disc.color.r, disc.color.g, disc.color.b])
            seen['frames'].update(m.header.frame_id for m in msg.markers)

    def on_trail(msg):
        with lock:
            seen['trail'].append(len(msg.points) if msg.action == Marker.ADD else -1)  # -1: deleted (cleared)
            if msg.action == Marker.ADD:
                seen['frames'].add(msg.header.frame_id)

    def on_status(msg):
        with lock:
            if not seen['status'] or seen['status'][-1] != msg.text:
                seen['status'].append(msg.text)
            if until and until in msg.text:
                done.set()

    rospy.Subscriber(VIZ_FIELD_TOPIC, MarkerArray, on_field, queue_size=1)
    rospy.Subscriber(VIZ_ROBOT_TOPIC, MarkerArray, on_robot, queue_size=100)
    rospy.Subscriber(VIZ_TRAIL_TOPIC, Marker, on_trail, queue_size=100)
    rospy.Subscriber(VIZ_STATUS_TOPIC, Marker, on_status, queue_size=100)
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not done.is_set():
        time.sleep(0.05)
    time.sleep(0.3)
    with lock:
        seen['frames'] = sorted(seen['frames'])
        print(json.dumps(seen), flush=True)
    rospy.signal_shutdown('done')


if __name__ == '__main__':
    main()
