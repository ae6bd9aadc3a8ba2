"""open_rviz: starts RViz on the shipped view (config/navstrat.rviz), or says in one line why it cannot.

Without a reachable X display (``$DISPLAY`` unset, or no X server behind it)
it prints one line and exits 0, so a run started with ``rviz:=true`` goes on
headless. Otherwise it replaces itself with ``rviz -d <config>`` (the
arguments roslaunch gives a node are passed on). ``~config`` overrides the
view file.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import sys
from pathlib import Path

from navstrat_sim.contract import package_share
from navstrat_sim.rosutil import require_ros
from navigation_strategies.core.contract import PACKAGE

NODE_NAME = 'rviz'
CONFIG_NAME = 'navstrat.rviz'
X_CONNECT_TIMEOUT = 2.0  # s


def default_config() -> Path:
    return package_share(PACKAGE, __file__) / 'config' / CONFIG_NAME


def display_problem(display: str | None) -> str | None:
    """Why no window can open on ``display`` (None: an X server answers there)."""
    if not display:
        return 'no display ($DISPLAY is not set)'
    match = re.fullmatch(r'(?P<host>[^:]*):(?P<number>\d+)(\.\d+)?', display)
    if match is None:
        return f'$DISPLAY={display!r} is not a display name'
    number, host = int(match['number']), match['host']
    if host in ('', 'unix'):
        target, family = f'/tmp/.X11-unix/X{number}', socket.AF_UNIX
    else:
        target, family = (host, 6000 + number), socket.AF_INET
    try:
        with socket.socket(family, socket.SOCK_STREAM) as s:
            s.settimeout(X_CONNECT_TIMEOUT)
            s.connect(target)
    except OSError:
        return f'no X server answers on display {display}'
    return None


def main() -> None:
    require_ros(NODE_NAME)
    args = sys.argv[1:]
    config = next((a.split(':=', 1)[1] for a in args if a.startswith('_config:=')), str(default_config()))
    ros_args = [a for a in args if not a.startswith('_config:=')]
    problem = display_problem(os.environ.get('DISPLAY'))
    if problem is not None:
        print(f'{NODE_NAME}: {problem}: not opening RViz; the run goes on headless', file=sys.stderr, flush=True)
        return
    rviz = shutil.which('rviz')
    if rviz is None:
        print(f'{NODE_NAME}: rviz is not installed (Debian package rviz): not opening RViz; the run goes on',
              file=sys.stderr, flush=True)
        return
    if not Path(config).is_file():
        print(f'{NODE_NAME}: no view file {config}: not opening RViz', file=sys.stderr, flush=True)
        return
    os.execv(rviz, [rviz, '-d', config, *ros_args])
