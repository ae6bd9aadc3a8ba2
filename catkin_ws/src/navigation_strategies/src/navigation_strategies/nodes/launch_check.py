"""launch_check: the gating launch files' first step, before roslaunch starts anything; a bad launch in one line.

roslaunch runs it while it reads ``navstrat.launch.xml`` (a ``<param command=...>``: before any node or parameter
reaches the master), with the value of every argument of the launch file::

    launch_check qlearning.launch nb_trials:=50 alpha:=0.4 ... timing:=ros

It refuses, with one line on stderr:

* an argument the launch file does not have, read from roslaunch's own command line (roslaunch ignores it:
  ``nb_trial:=5`` would start a 50-trial run), with the closest names;
* a bad value: the run settings' checks (the gating node's messages), a boolean, a number;
* a world that cannot be loaded, an output directory that cannot take the results (relative paths are from where
  roslaunch was started, as the nodes take them);
* a run going on the ROS master the launch would use: the second launch's nodes would take over the first's names
  and both runs would break. The line says how to run both (``roslaunch -p PORT ...``: a master of its own).

roslaunch reports a failing command with its XML; so that the user reads one line, launch_check then ends roslaunch
itself (SIGTERM: it has started nothing yet, neither a master nor a node), which exits non-zero. Run otherwise (by
hand, ``roslaunch --nodes`` ...) it only prints the line and exits 2; nothing is checked against a master then.
"""

from __future__ import annotations

import difflib
import os
import signal
import socket
import sys
from typing import NamedTuple
from urllib.parse import urlsplit, urlunsplit

from navstrat_sim.rosutil import node_answers, require_ros, roslaunch_words, user_path, user_world
from navigation_strategies.core.contract import GATING_NODE, NAMESPACE
from navigation_strategies.core.settings import RunConfigError, check_setting
from navigation_strategies.nodes.conversions import RUN_PARAMS

#: Launch arguments that are booleans (roslaunch's ``if`` takes these words) and plain numbers.
BOOLEAN_ARGS = ('record', 'gui', 'rviz')
BOOLEAN_WORDS = ('true', 'false', '1', '0')
NUMBER_ARGS = ('real_time_factor',)
#: roslaunch options that only read the files (nothing is launched): no master is checked for them.
QUERY_OPTIONS = ('--nodes', '--args', '--dump-params', '--files', '--find-node', '--ros-args')
#: The nodes whose presence on a master means a run is going there.
RUN_NODES = (f'{NAMESPACE}/{GATING_NODE}', '/simu_fastsim')
MASTER_TIMEOUT = 2.0  # s to wait for a master's (or a node's) answer
DEFAULT_MASTER_PORT = 11311


class LaunchCheckError(Exception):
    """A launch that must not start; the message is the one line to show."""


class RoslaunchCall(NamedTuple):
    """What roslaunch was asked on its command line."""

    words: tuple[str, ...]  # its arguments (after ``roslaunch``)
    typed: dict[str, str]  # the ``name:=value`` arguments, by name
    port: int | None  # ``-p PORT``: the master it would start there
    querying: bool  # an option that only reads the files (``--nodes`` ...)


def parse_roslaunch_words(words: list[str]) -> RoslaunchCall:
    """The call of roslaunch with these arguments (as typed after ``roslaunch``)."""
    typed, port = {}, None
    for index, word in enumerate(words):
        name, sep, value = word.partition(':=')
        if sep and name and not name.startswith('_'):
            typed[name] = value
        elif word in ('-p', '--port') and index + 1 < len(words) and words[index + 1].isdigit():
            port = int(words[index + 1])
        elif word.startswith('--port=') and word[len('--port='):].isdigit():
            port = int(word[len('--port='):])
    querying = any(word.split('=')[0] in QUERY_OPTIONS for word in words)
    return RoslaunchCall(tuple(words), typed, port, querying)


def roslaunch_call(pid: int) -> RoslaunchCall | None:
    """The call of the roslaunch process ``pid`` (None: ``pid`` is not roslaunch, or cannot be read)."""
    words = roslaunch_words(pid)
    return None if words is None else parse_roslaunch_words(words)


def check_argument_names(declared: dict[str, str], typed: dict[str, str]) -> None:
    """Every argument typed is one of the launch file's (roslaunch would ignore the others)."""
    for name in typed:
        if name not in declared:
            close = difflib.get_close_matches(name, declared, n=1)
            hint = f'did you mean {close[0]}? ' if close else ''
            msg = f'no argument {name!r} ({hint}the arguments are {", ".join(declared)})'
            raise LaunchCheckError(msg)


def _auto(text: str) -> object:
    """A launch argument's value as a ``<param value=...>`` gives it to a node (roslaunch's 'auto' type)."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {'true': True, 'false': False}.get(text.strip().lower(), text)


def check_values(values: dict[str, str]) -> None:
    """The values of the arguments: each run setting, the booleans and numbers, the world, the output directory."""
    for name, kind in RUN_PARAMS.items():
        if name not in values:
            continue
        text = values[name]
        try:
            value = kind(_auto(text))
        except (TypeError, ValueError):
            msg = f'{name}:={text} is not {"an integer" if kind is int else "a number" if kind is float else "valid"}'
            raise LaunchCheckError(msg) from None
        try:
            check_setting(name, value)
        except RunConfigError as err:
            raise LaunchCheckError(str(err)) from None
    if 'profile' in values:  # not a RunInfo field: the variants it sets are
        try:
            check_setting('profile', values['profile'])
        except RunConfigError as err:
            raise LaunchCheckError(str(err)) from None
    for name in BOOLEAN_ARGS:
        if name in values and values[name].strip().lower() not in BOOLEAN_WORDS:
            msg = f'{name}:={values[name]} is not a boolean (true or false)'
            raise LaunchCheckError(msg)
    for name in NUMBER_ARGS:
        if name in values and not isinstance(_auto(values[name]), (int, float)):
            msg = f'{name}:={values[name]} is not a number'
            raise LaunchCheckError(msg)
    if 'world' in values:
        from navstrat_sim.world import WorldError, load_world  # noqa: PLC0415

        try:
            load_world(user_world(values['world']))
        except WorldError as err:
            raise LaunchCheckError(str(err)) from None
    if 'output_dir' in values:
        from navigation_strategies.io.output_dir import OutputDirError, prepare_output_dir  # noqa: PLC0415

        try:
            prepare_output_dir(user_path(values['output_dir']))
        except OutputDirError as err:
            raise LaunchCheckError(str(err)) from None


def master_uri(port: int | None) -> str:
    """The master a roslaunch would use: ``ROS_MASTER_URI``, on ``port`` if given (``-p``)."""
    import rosgraph  # noqa: PLC0415

    uri = rosgraph.get_master_uri()
    if port is None:
        return uri
    parts = urlsplit(uri)
    return urlunsplit(parts._replace(netloc=f'{parts.hostname}:{port}'))


def running_run(uri: str) -> str | None:
    """The node of a run going on the master at ``uri`` (None: no master there, or no run on it)."""
    if not node_answers(uri, MASTER_TIMEOUT):
        return None
    import rosgraph  # noqa: PLC0415

    master = rosgraph.Master('/launch_check', master_uri=uri)
    for name in RUN_NODES:
        try:
            node_uri = master.lookupNode(name)
        except (rosgraph.MasterError, OSError):
            continue
        if node_answers(node_uri, MASTER_TIMEOUT):  # (a node killed outright stays registered: it must also answer)
            return name
    return None


def free_master_port(start: int) -> int:
    """The first port from ``start`` on which nothing listens on this machine."""
    port = start
    while True:
        with socket.socket() as sock:
            if sock.connect_ex(('127.0.0.1', port)) != 0:
                return port
        port += 1


def check_master(call: RoslaunchCall) -> None:
    """No run is going on the master this roslaunch would use."""
    uri = master_uri(call.port)
    node = running_run(uri)
    if node is None:
        return
    busy = urlsplit(uri).port or DEFAULT_MASTER_PORT
    words = [w for i, w in enumerate(call.words) if w not in ('-p', '--port') and not w.startswith('--port=')
             and not (i and call.words[i - 1] in ('-p', '--port'))]
    msg = (f'a run is going on the ROS master at {uri} ({node}): a second one there would stop it; to run both, '
           f'give this one a master of its own: roslaunch -p {free_master_port(busy + 1)} {" ".join(words)}')
    raise LaunchCheckError(msg)


def refuse(launch: str, err: LaunchCheckError, roslaunch_pid: int | None) -> None:
    print(f'{launch}: {err}', file=sys.stderr, flush=True)
    if roslaunch_pid is not None:
        os.kill(roslaunch_pid, signal.SIGTERM)  # (see the module docstring: roslaunch has started nothing yet)
    raise SystemExit(2)


def main(argv: list[str] | None = None) -> None:
    require_ros('launch_check')
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        print('usage: launch_check LAUNCH_FILE [name:=value ...]', file=sys.stderr)
        raise SystemExit(2)
    launch, values = args[0], dict(a.partition(':=')[::2] for a in args[1:])
    call = roslaunch_call(os.getppid())
    launching = call is not None and not call.querying
    try:
        if call is not None:
            check_argument_names(values, call.typed)
        check_values(values)
        if launching:
            check_master(call)
    except LaunchCheckError as err:
        refuse(launch, err, os.getppid() if launching else None)
    print('ok')
