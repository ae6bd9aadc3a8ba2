"""Small helpers shared by the project's ROS nodes (rospy imported lazily)."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from navstrat_sim.contract import STEP_DT, TICK_TOPIC


def exit_with(message: str, code: int = 1) -> None:
    """Ends the node with one clear line on stderr, no traceback."""
    print(message, file=sys.stderr, flush=True)
    raise SystemExit(code)


#: What of ROS 1 a node needs to start (Debian's python3-rospy, python3-rosgraph).
ROS_MODULES = ('rospy', 'rosgraph')


def require_ros(name: str) -> None:
    """Ends the program with one line and status 2 where ROS 1 is not importable (e.g. the pip install, no ROS)."""
    import importlib.util  # noqa: PLC0415

    missing = [module for module in ROS_MODULES if importlib.util.find_spec(module) is None]
    if missing:
        exit_with(f'{name}: needs ROS 1 ({" and ".join(missing)} cannot be imported here): run it where ROS is, '
                  'after `source catkin_ws/devel/setup.bash`; without ROS, `navstrat --help` lists what runs', 2)


def roslaunch_words(pid: int) -> list[str] | None:
    """The command-line arguments of process ``pid`` after ``roslaunch`` if it is roslaunch (None: it is not)."""
    try:
        argv = [os.fsdecode(w) for w in (Path('/proc') / str(pid) / 'cmdline').read_bytes().split(b'\0')[:-1]]
    except OSError:
        return None
    for index, word in enumerate(argv[:2]):  # (``/usr/bin/python3 /usr/bin/roslaunch ...``)
        if Path(word).name == 'roslaunch':
            return argv[index + 1:]
    return None


def _roslaunch_parent() -> int | None:
    """The pid of the roslaunch that started this process (None: started otherwise)."""
    parent = os.getppid()
    return parent if roslaunch_words(parent) is not None else None


def launch_directory() -> Path:
    """The directory a user's relative paths mean: the one roslaunch was started from, or this process's own.

    roslaunch runs its nodes in ROS_HOME (``~/.ros``), not where the user typed the command; a node it started is
    its child, whose working directory is the user's (read from ``/proc``). A node started otherwise (``rosrun``, by
    hand) runs where it was started.
    """
    parent = _roslaunch_parent()
    if parent is not None:
        try:
            return Path(os.readlink(f'/proc/{parent}/cwd'))
        except OSError:
            pass
    return Path.cwd()


def _children(pid: int) -> list[int]:
    found = []
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _roslaunch_core(pid: int) -> bool:
    """Whether ``pid`` is one of the processes roslaunch stops last (the master, rosout)."""
    try:
        argv = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
    except OSError:
        return True  # gone already
    return any(Path(os.fsdecode(word)).name in ('rosmaster', 'rosout') for word in argv[:2])


def end_the_launch(timeout: float) -> bool:
    """Ends the launch this node belongs to as Ctrl-C does, and waits (at most ``timeout`` s) for its other nodes.

    A required node that simply exits makes roslaunch print, in red, that it died; asked to stop, roslaunch stops
    every node instead. SIGINT is ignored here from now on (roslaunch sends it to this node too: it ends by itself,
    once it has said its last words). False if this node was not started by roslaunch (nothing to end).
    """
    import signal  # noqa: PLC0415

    parent = _roslaunch_parent()
    if parent is None:
        return False
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.kill(parent, signal.SIGINT)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if all(pid == os.getpid() or _roslaunch_core(pid) for pid in _children(parent)):
            break
        time.sleep(0.1)
    return True


def user_path(text: str | Path) -> Path:
    """A path as the user typed it (a launch argument, a param), made absolute: ``~`` expanded, a relative path
    taken from :func:`launch_directory`."""
    path = Path(text).expanduser()
    return path if path.is_absolute() else Path(os.path.normpath(launch_directory() / path))


def user_world(text: str) -> str:
    """A world as the user typed it: a path made absolute as :func:`user_path` does; a bare name with no such file
    (``entonnoir``) is left as the name of a built-in world; '' (the default world) stays ''."""
    if not text:
        return text
    path = Path(text).expanduser()
    if not path.is_absolute() and not path.suffix and len(path.parts) == 1 \
            and not (launch_directory() / path).exists():
        return text
    return str(user_path(path))


#: How long a node waits for a ROS master to come up (a roscore started just after it), in s, and the environment
#: variable that sets another wait (0: give up at once).
MASTER_WAIT = 10.0
MASTER_WAIT_ENV = 'NAVSTRAT_MASTER_WAIT'


def master_wait(name: str) -> float:
    """The wait for a master: ``$NAVSTRAT_MASTER_WAIT`` s if set (a bad value ends the node with one line, exit 2),
    else :data:`MASTER_WAIT`."""
    text = os.environ.get(MASTER_WAIT_ENV)
    if text is None:
        return MASTER_WAIT
    try:
        seconds = float(text)
    except ValueError:
        seconds = -1.0
    if not seconds >= 0:  # (NaN too)
        exit_with(f'{name}: {MASTER_WAIT_ENV}={text} is not a number of seconds (0 or more)', 2)
    return seconds


def init_node_or_exit(name: str, **kwargs) -> None:
    """rospy.init_node, but no ROS gives one line and exit 2, a missing roscore one clear line and exit 1 (after
    waiting :func:`master_wait` s for one).

    rospy itself would wait forever for a master that never comes.
    """
    require_ros(name)
    import rosgraph  # noqa: PLC0415
    import rospy  # noqa: PLC0415

    deadline = time.monotonic() + master_wait(name)
    warned = False
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            exit_with(
                f'{name}: no ROS master at {rosgraph.get_master_uri()} '
                f'(start roscore, or use roslaunch, which starts one)'
            )
        if not warned:
            print(f'{name}: waiting for the ROS master at {rosgraph.get_master_uri()} ...', file=sys.stderr, flush=True)
            warned = True
        time.sleep(0.2)
    if not kwargs.get('anonymous'):
        _refuse_a_second(name)
    _publish_without_nagle()
    rospy.init_node(name, **kwargs)


def _refuse_a_second(name: str) -> None:
    """Ends this node with one line if a node of its name is running on the master already.

    The master would stop that one (a new node of the same name replaces it): another run's node, started with
    rosrun on a master where a run is going. A node that died without unregistering (killed outright) does not
    answer, and is replaced as usual.
    """
    import rosgraph  # noqa: PLC0415
    from rosgraph.names import get_ros_namespace, ns_join  # noqa: PLC0415

    own = next((word.split(':=', 1)[1] for word in sys.argv if word.startswith('__name:=')), name)
    full = ns_join(get_ros_namespace(), own)
    try:
        uri = rosgraph.Master('/navstrat_check').lookupNode(full)
    except (rosgraph.MasterError, OSError):
        return  # no such node
    if node_answers(uri):
        exit_with(f'{name}: a node {full} is already running on the ROS master at {rosgraph.get_master_uri()} '
                  '(another run?); a second one would stop it: give this one a master of its own '
                  '(roslaunch -p PORT, or ROS_MASTER_URI)')


def node_answers(uri: str, timeout: float = 2.0) -> bool:
    """Whether the XML-RPC server of a ROS master or node answers at ``uri`` within ``timeout`` s."""
    import socket  # noqa: PLC0415
    from xmlrpc.client import ServerProxy  # noqa: PLC0415

    previous = socket.getdefaulttimeout()
    socket.setdefaulttimeout(timeout)
    try:
        ServerProxy(uri).getPid('/navstrat_check')
    except Exception:  # noqa: BLE001 - refused, timed out, not XML-RPC: nothing there
        return False
    finally:
        socket.setdefaulttimeout(previous)
    return True


def _publish_without_nagle() -> None:
    """Sets TCP_NODELAY on every connection this node publishes on, whatever the subscriber asked.

    rospy subscribers (also rospy's own /clock subscriber) ask for Nagle's
    algorithm by default; with Linux's delayed ACKs it holds a small message
    back for ~40 ms of wall time now and then. That is more than a step at
    real time and 24 steps at real_time_factor 20: measured here, one in ten
    ticks of a node found the scan three steps older than the /clock it woke
    on, and waiting for the fresh one cost 40 ms. rospy only reads the option
    from the subscriber's header, so the publisher side is set here.
    """
    from rospy.impl import tcpros_pubsub  # noqa: PLC0415

    configure = tcpros_pubsub._configure_pub_socket  # noqa: SLF001
    if getattr(configure, 'navstrat_nodelay', False):
        return

    def configure_without_nagle(sock, _is_tcp_nodelay):
        configure(sock, True)

    configure_without_nagle.navstrat_nodelay = True
    tcpros_pubsub._configure_pub_socket = configure_without_nagle  # noqa: SLF001


def stop_following_the_clock() -> None:
    """Unsubscribes this node from /clock (rospy subscribes every node when /use_sim_time is true).

    For a node that reads no time once started (the bag recorder): /clock comes at every simulator step, 600
    messages per second of wall time at real_time_factor 20, each woken for and deserialised for nothing. Its
    ROS time stays at the last /clock received (log lines are stamped with it).
    """
    from rospy.impl import simtime  # noqa: PLC0415

    clock = getattr(simtime, '_clock_sub', None)  # where rospy keeps it (none without sim time); no public way
    if clock is not None:
        clock.unregister()
        simtime._clock_sub = None  # noqa: SLF001


def param(name: str, default, kind=None):
    """A private parameter, converted to ``kind`` (default: the default's type); bad values end the node."""
    import rospy  # noqa: PLC0415

    value = rospy.get_param(name, default)
    kind = kind or type(default)
    try:
        if kind is bool and isinstance(value, str):
            if value.lower() not in ('true', 'false', '1', '0'):
                raise ValueError(value)
            return value.lower() in ('true', '1')
        return kind(value)
    except (TypeError, ValueError):
        exit_with(f'{rospy.get_name()}: parameter {rospy.resolve_name(name)} = {value!r} is not a valid {kind.__name__}')


def sync_publisher(name: str, data_class, **kwargs):
    """A rospy Publisher that writes in the caller's thread (no per-connection queue thread).

    The simulator publishes ~7 messages per step, thousands per second at high
    real-time factors, to local subscribers; rospy's queued connections cost a
    thread hand-off per message and subscriber, which more than halved the
    achievable factor here (measured 16x queued vs 27-40x synchronous).
    """
    import warnings  # noqa: PLC0415

    import rospy  # noqa: PLC0415

    with warnings.catch_warnings():
        warnings.simplefilter('ignore', SyntaxWarning)  # rospy's nudge toward queue_size
        return rospy.Publisher(name, data_class, queue_size=None, **kwargs)


INPUT_WAIT_LIMIT = 0.2  # s of wall time a tick waits for its inputs of the previous step at most


class TickRate:
    """``rospy.Rate`` that reports each tick to the simulator's tick barrier (:mod:`navstrat_sim.tick_barrier`).

    It wakes exactly as ``rospy.Rate`` does (a fixed grid of targets; under
    sim time, at the first /clock at or after each), and before sleeping it
    tells ``simu_fastsim`` when it will wake and which of the simulator's
    input topics (``published``) it wrote during the tick, so that the
    simulator does not step past a tick the node has not finished. Without
    sim time it is a plain ``rospy.Rate``. Call :meth:`detach` before
    blocking on the simulator outside :meth:`sleep` (e.g. waiting for a
    teleport to show), else the simulator would wait for this node.

    ``inputs``: callables returning the stamp (s of sim time, or None) of
    the node's newest data of each kind. Having woken at /clock t, the tick
    waits until each is at least t - STEP_DT: data of the previous step or
    newer, as at real time, where a step's messages have long arrived when
    the next /clock comes; at high factors on a busy machine the subscriber
    threads can be several steps behind.
    """

    def __init__(self, hz: float, published=(), inputs=()):
        import rospy  # noqa: PLC0415

        from navstrat_sim.msg import TickDone  # noqa: PLC0415

        self._rospy = rospy
        self._rate = rospy.Rate(hz)
        self._msg = TickDone(node=rospy.get_name(), published=[rospy.resolve_name(t) for t in published])
        self._publisher = None if rospy.rostime.is_wallclock() else sync_publisher(TICK_TOPIC, TickDone)
        self._tick = rospy.rostime.get_rostime()
        self._inputs = tuple(inputs)

    def sleep(self) -> None:
        """Sleeps until the next tick (raises ``rospy.ROSInterruptException`` at shutdown, as ``rospy.Rate``)."""
        if self._publisher is None:
            self._rate.sleep()
            return
        rospy = self._rospy
        now = rospy.rostime.get_rostime
        rate = self._rate
        # rospy.Rate.sleep + rospy.sleep on sim time, but with the target computed once, so the report is exact.
        current = now()
        remaining = rate._remaining(current)  # noqa: SLF001 - also clamps last_time when time went backwards
        condition = rospy.rostime.get_rostime_cond()
        while current.is_zero() and not rospy.is_shutdown():  # no /clock yet
            with condition:
                condition.wait(0.3)
            current = now()
        target = current + remaining
        self._report(target)
        while current <= now() < target and not rospy.is_shutdown():
            with condition:
                condition.wait(0.5)
        if rospy.is_shutdown():
            raise rospy.ROSInterruptException('ROS shutdown request')
        if now() < current:  # time went backwards (a restarted simulator): start the grid again
            rate.last_time = now()
        else:
            rate.last_time = rate.last_time + rate.sleep_dur
            if current - rate.last_time > rate.sleep_dur * 2:  # too slow for the rate: don't sprint to catch up
                rate.last_time = current
        self._tick = now()
        self._wait_for_inputs(self._tick.to_sec() - STEP_DT - 1e-6)

    def _wait_for_inputs(self, oldest: float) -> None:
        deadline = time.monotonic() + INPUT_WAIT_LIMIT
        while any((stamp := newest()) is None or stamp < oldest for newest in self._inputs):
            if time.monotonic() > deadline or self._rospy.is_shutdown():
                stamps = ', '.join(f'{newest()}' for newest in self._inputs)
                self._rospy.logwarn_throttle(5.0, f'{self._msg.node}: tick at {self._tick.to_sec():.3f} s: inputs '
                                             f'{stamps} not of the previous step after {INPUT_WAIT_LIMIT:g} s; going on')
                return
            time.sleep(0.0001)

    def detach(self) -> None:
        """Tells the simulator not to wait for this node until its next :meth:`sleep`."""
        if self._publisher is not None:
            self._report(self._rospy.Time(0))

    def _report(self, next_tick) -> None:
        msg = self._msg
        msg.tick, msg.next_tick = self._tick, next_tick
        try:
            self._publisher.publish(msg)
        except self._rospy.ROSException:  # closing at shutdown
            pass
