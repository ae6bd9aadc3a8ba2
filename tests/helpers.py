"""Helpers shared by the tests and the benchmarks: free ports, real roslaunch / roscore processes, the process
table, ending processes by PID, the test files' cost classes. Fixtures built on them are in conftest.py."""

from __future__ import annotations

import contextlib
import http.client
import os
import re
import signal
import socket
import subprocess
import time
import xmlrpc.client
from pathlib import Path

CALLER_ID = '/tests'  # how the tests name themselves to a ROS master
REPO = Path(__file__).resolve().parents[1]
VENV_PYTHON = REPO / '.venv' / 'bin' / 'python'
# The original practical's own files (its world, its nodes), for the tests that measure against them; they skip
# when the folder is absent (not part of the project: their licence is unknown).
# Looked for as $NAVSTRAT_ORIGINAL_PRACTICAL, then in shared/ beside the repository, then in the developers' copy.
ORIGINAL_PRACTICAL = next((p for p in (Path(os.environ.get('NAVSTRAT_ORIGINAL_PRACTICAL', '/nonexistent')),
                                       REPO.parent / 'shared' / 'original-practical',
                                       Path('/work/shared/original-practical')) if p.is_dir()), Path('/nonexistent'))

#: The test files that cost most, by cost class: 3 more than a minute on one worker of a nearly idle 2-core machine, 2
#: more than 20 s, 1 more than 5 s; any other file is 0 (make test's --durations, summed per file). The suite runs them
#: in that order (pytest-xdist's ``loadfile`` hands whole files out in collection order when ``--no-loadscope-reorder``
#: keeps it): a long file started last would be the run's tail while the other worker has nothing left to do.
COST_CLASS = {
    'test_graph_runs.py': 3, 'test_faults.py': 3, 'test_packaging.py': 3, 'test_dask.py': 3,
    'test_lockstep_graph.py': 2, 'test_launch.py': 2, 'test_headless.py': 2, 'test_viz.py': 2,
    'test_experiment_cli.py': 2, 'test_sim_node.py': 2,
    'test_study.py': 1, 'test_analyze_cli.py': 1, 'test_simulator.py': 1, 'test_envs.py': 1,
    'test_original_packages.py': 1,
}


def cost_class(path: Path) -> int:
    """The cost class of a test file (0: not among the costly ones)."""
    return COST_CLASS.get(path.name, 0)


def default_sigint() -> None:
    """``preexec_fn`` for a child the test will interrupt: SIGINT back to its default action, so that Python turns
    it into KeyboardInterrupt even when the tests run in a background job (which ignores SIGINT, and a child
    inherits that; Python then leaves it ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class RosLaunch:
    """A roslaunch (with its own roscore) in its own process group, on a free port."""

    def __init__(self, tmp_path: Path, *args: str, port: int | None = None, cwd: Path | None = None,
                 command: tuple[str, ...] = ('roslaunch',), env: dict[str, str] | None = None):
        self.port = port or free_port()
        self.env = dict(os.environ)
        self.env['ROS_MASTER_URI'] = f'http://127.0.0.1:{self.port}'
        self.env['ROS_HOSTNAME'] = '127.0.0.1'
        self.env['ROS_HOME'] = str(tmp_path / 'ros_home')
        self.cwd = cwd or tmp_path
        self.env['PWD'] = str(self.cwd)  # as a shell started in cwd would set it
        self.env.update(env or {})
        self.log_path = tmp_path / f'roslaunch_{self.port}.log'
        self._log = open(self.log_path, 'wb')  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(
            [*command, '-p', str(self.port), *args],
            env=self.env,
            cwd=self.cwd,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )

    def log(self) -> str:
        return self.log_path.read_text(errors='replace')

    def wait_for(self, pattern: str, timeout: float) -> bool:
        """True as soon as the log matches ``pattern``; False after ``timeout`` s, or when roslaunch has ended
        without the log matching it."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if re.search(pattern, self.log()):
                return True
            if self.proc.poll() is not None:
                return bool(re.search(pattern, self.log()))
            time.sleep(0.2)
        return False

    def master(self) -> xmlrpc.client.ServerProxy:
        """The ROS master's XML-RPC API (ROS_MASTER_URI of this launch)."""
        return xmlrpc.client.ServerProxy(self.env['ROS_MASTER_URI'])

    def master_is_up(self) -> bool:
        """True once the master answers and its /rosout node has registered (what a roscore is)."""
        try:
            code, _, (publishers, _, _) = self.master().getSystemState(CALLER_ID)
        except (OSError, http.client.HTTPException):  # not listening yet, or not answering HTTP yet
            return False
        return code == 1 and any('/rosout' in nodes for topic, nodes in publishers if topic == '/rosout_agg')

    def param_names(self) -> set[str]:
        code, message, names = self.master().getParamNames(CALLER_ID)
        assert code == 1, message
        return set(names)

    def delete_params(self, names) -> None:
        for name in names:
            self.master().deleteParam(CALLER_ID, name)

    def run(self, *cmd: str, timeout: float = 30, **kwargs) -> subprocess.CompletedProcess:
        """Runs a command (rostopic, rosservice, a probe) against this master."""
        return subprocess.run(cmd, env=self.env, capture_output=True, text=True, timeout=timeout, **kwargs)

    def wait(self, timeout: float) -> int | None:
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def node_pid(self, name: str) -> int | None:
        """The PID of the node started as ``__name:=<name>`` under this roslaunch (None if there is none)."""
        for pid in descendants(self.proc.pid):
            try:
                args = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
            except OSError:
                continue
            if f'__name:={name}'.encode() in args:
                return pid
        return None

    @contextlib.contextmanager
    def paused(self, name: str):
        """The node ``name`` stopped (SIGSTOP) inside the ``with``, continued after it. Pausing the simulator stops
        the run's sim time: what the test does meanwhile happens at one instant of the run, however long it takes."""
        pid = self.node_pid(name)
        assert pid is not None, f'no node {name} under this roslaunch'
        os.kill(pid, signal.SIGSTOP)
        try:
            yield pid
        finally:
            os.kill(pid, signal.SIGCONT)

    def interrupt(self) -> None:
        """Ctrl-C as a user would give it: SIGINT to the whole process group."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)

    def stop(self) -> None:
        """SIGINT (roslaunch's clean shutdown), then SIGTERM / SIGKILL to whatever is left.

        roslaunch puts each node in a session of its own, so the process tree
        is collected first and every member is checked, not just the group.
        """
        tree = [self.proc.pid, *descendants(self.proc.pid)]
        for sig, grace in ((signal.SIGINT, 20), (signal.SIGTERM, 5), (signal.SIGKILL, 5)):
            living = [pid for pid in tree if alive(pid)]
            if not living:
                break
            targets = [self.proc.pid] if sig == signal.SIGINT and self.proc.pid in living else living
            for pid in targets:
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and any(alive(pid) for pid in tree):
                self.proc.poll()
                time.sleep(0.1)
        self.proc.wait(timeout=5)
        self._log.close()


def end_process(proc: subprocess.Popen) -> None:
    """SIGTERM, then SIGKILL after 10 s, and reap it (a process started without a group of its own)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


def children_map() -> dict[int, list[int]]:
    """pid -> the pids of its children, read from /proc."""
    children: dict[int, list[int]] = {}
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    return children


def descendants(pid: int) -> list[int]:
    children, out, todo = children_map(), [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except OSError:
        return False
    return state != 'Z'




def outputs(results: Path) -> dict[str, Path]:
    """A run's files in ``results`` by kind: Trials, Stats, Bumps, Q-values, bag (closed or still active)."""
    found = {}
    for path in results.iterdir():
        for kind in ('Trials', 'Stats', 'Bumps', 'Q-values'):
            if f'_{kind}_' in path.name:
                found[kind] = path
        if path.name.endswith('.bag') or path.name.endswith('.bag.active'):
            found['bag'] = path
    return found
