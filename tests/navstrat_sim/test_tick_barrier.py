"""The simulator's tick barrier (pure bookkeeping): when the next step must wait for a node."""

from navstrat_sim.tick_barrier import TickBarrier

MS = 1_000_000  # ns
SPEED = '/simu_fastsim/speed_left'


def test_nobody_is_waited_for_before_a_report():
    assert TickBarrier().pending(10**12) == []


def test_a_node_is_pending_from_its_next_tick_until_it_reports_it_done():
    barrier = TickBarrier()
    barrier.report('/gating', tick_ns=0, next_tick_ns=100 * MS)
    assert barrier.pending(66 * MS) == []  # not due yet
    assert barrier.pending(100 * MS) == ['/gating']  # due at this very /clock (rospy wakes at >=)
    assert barrier.pending(133 * MS) == ['/gating']  # still not reported: late
    barrier.report('/gating', tick_ns=100 * MS, next_tick_ns=200 * MS)
    assert barrier.pending(133 * MS) == []


def test_a_reported_tick_waits_until_its_commands_have_arrived():
    barrier = TickBarrier()
    barrier.heard(SPEED, 0)
    barrier.report('/gating', tick_ns=100 * MS, next_tick_ns=200 * MS, topics=[SPEED])
    assert barrier.pending(100 * MS) == ['/gating']  # the report overtook the speed message
    barrier.heard(SPEED, 100 * MS)
    assert barrier.pending(100 * MS) == []
    barrier.heard('/other', 0)  # other topics don't matter
    assert barrier.pending(133 * MS) == []


def test_a_topic_never_heard_keeps_the_node_pending():
    barrier = TickBarrier()
    barrier.report('/gating', tick_ns=0, next_tick_ns=100 * MS, topics=[SPEED])
    assert barrier.pending(33 * MS) == ['/gating']


def test_detached_and_forgotten_nodes_are_not_waited_for_until_they_report_again():
    barrier = TickBarrier()
    barrier.report('/a', 0, 100 * MS)
    barrier.report('/b', 0, 100 * MS)
    barrier.report('/a', 0, 0)  # left its loop
    assert barrier.pending(100 * MS) == ['/b']
    barrier.forget(['/b'])
    assert barrier.pending(100 * MS) == [] and barrier.nodes == []
    barrier.report('/b', 100 * MS, 200 * MS)
    assert barrier.nodes == ['/b'] and barrier.pending(200 * MS) == ['/b']


def test_several_nodes_are_tracked_apart():
    barrier = TickBarrier()
    barrier.report('/wall_follower', 0, 100 * MS)
    barrier.report('/radar_guidance', 0, 133 * MS)
    assert barrier.pending(100 * MS) == ['/wall_follower']
    assert sorted(barrier.pending(133 * MS)) == ['/radar_guidance', '/wall_follower']


def test_a_wait_ends_at_the_report_that_clears_it_and_a_timeout_names_who_is_late():
    import threading

    barrier = TickBarrier()
    barrier.report('/gating', tick_ns=0, next_tick_ns=100 * MS)
    assert barrier.wait_until_clear(100 * MS, timeout=0.05) == ['/gating']  # nobody reports: still late
    assert barrier.wait_until_clear(66 * MS, timeout=60) == []  # not due: returns at once
    waiting = threading.Event()
    result = []
    waiter = threading.Thread(target=lambda: (waiting.set(), result.append(barrier.wait_until_clear(100 * MS, 60))))
    waiter.start()
    waiting.wait()
    barrier.report('/gating', tick_ns=100 * MS, next_tick_ns=200 * MS)  # wakes the waiter long before 60 s
    waiter.join(timeout=30)
    assert not waiter.is_alive() and result == [[]]
