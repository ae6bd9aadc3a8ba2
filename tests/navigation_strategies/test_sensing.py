"""SensorLatch: the newest laser and radar, bumpers OR-ed between two reads, staleness."""

from __future__ import annotations

import numpy as np

from navigation_strategies.core.sensing import SENSOR_TIMEOUT, SensorLatch

SCAN = np.full(200, 50.0)


def test_not_ready_until_a_scan_and_a_radar_reading_arrived():
    latch = SensorLatch()
    assert not latch.ready()
    latch.on_laser(SCAN, 0.1)
    assert not latch.ready()  # a scan alone is not enough
    latch.on_radar([])  # an empty radar message tells nothing
    assert not latch.ready()
    latch.on_radar([3])
    assert latch.ready()
    other = SensorLatch()
    other.on_radar([0])  # slice 0 is a reading, not "none"
    assert not other.ready()
    other.on_laser(SCAN, 0.0)
    assert other.ready()


def test_read_gives_the_newest_laser_and_radar():
    latch = SensorLatch()
    latch.on_laser([1.0] * 200, 0.1)
    latch.on_radar([2])
    latch.on_laser(SCAN, 0.2)
    latch.on_radar([7, 1])  # the first slice is the goal's
    perception = latch.read()
    assert perception.radar == 7 and isinstance(perception.radar, int)
    assert perception.laser.dtype == float and np.array_equal(perception.laser, SCAN)
    assert latch.laser_time == 0.2
    again = latch.read()  # reading does not consume the laser and radar
    assert again.radar == 7 and np.array_equal(again.laser, SCAN)


def test_a_bump_between_two_reads_is_seen_at_the_next_read_only():
    latch = SensorLatch()
    latch.on_laser(SCAN, 0.0)
    latch.on_radar([1])
    latch.on_bumpers(left=True)  # one step with the left bumper pressed ...
    latch.on_bumpers(left=False)  # ... released at the next step, before the decision
    latch.on_bumpers(right=False)
    first = latch.read()
    assert (first.left_bumper, first.right_bumper) == (True, False)
    second = latch.read()
    assert (second.left_bumper, second.right_bumper) == (False, False)  # the latch was cleared
    latch.on_bumpers(left=False, right=True)
    latch.on_bumpers(left=True)
    third = latch.read()
    assert (third.left_bumper, third.right_bumper) == (True, True)


def test_the_scan_is_stale_after_the_sensor_timeout():
    latch = SensorLatch()
    assert latch.stale(0.0)  # no scan yet
    latch.on_laser(SCAN, 10.0)
    assert not latch.stale(10.0)
    assert not latch.stale(10.0 + SENSOR_TIMEOUT)
    assert latch.stale(10.0 + SENSOR_TIMEOUT + 0.01)
    latch.on_laser(SCAN, 11.5)
    assert not latch.stale(11.6)


def test_a_bump_that_arrives_while_the_tick_reads_the_latch_is_kept_for_the_next_read(monkeypatch):
    """The subscriber thread ORs a bump in between the tick's read and its clear: it must not be lost."""
    import threading

    from navigation_strategies.core import sensing

    latch = SensorLatch()
    latch.on_laser(SCAN, 0.1)
    latch.on_radar([0])
    real_perception, bumper = sensing.Perception, []

    def perception_while_a_bump_arrives(*fields):
        bumper.append(threading.Thread(target=latch.on_bumpers, kwargs={'left': True}))
        bumper[0].start()
        bumper[0].join(timeout=0.5)  # the subscriber's bump comes now, while the tick is reading
        return real_perception(*fields)

    monkeypatch.setattr(sensing, 'Perception', perception_while_a_bump_arrives)
    during = latch.read()
    monkeypatch.setattr(sensing, 'Perception', real_perception)
    bumper[0].join()
    assert not during.left_bumper  # it arrived after this read had begun ...
    assert latch.read().left_bumper  # ... and is read at the next tick
