"""Sweeps on a real Dask cluster (a `dask scheduler` and two `dask worker` processes on loopback ports, started and
ended here by PID): the same tables as the local pool, a killed worker loses nothing, resume, Ctrl-C, bad input."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from navigation_strategies.experiments.cluster import SCHEDULER_ENV, ClusterError, _sigint_sets, scheduler_address
from tests.helpers import default_sigint, end_process, free_port

REPO = Path(__file__).resolve().parents[2]
BIN = REPO / '.venv' / 'bin'
PYTHON = str(BIN / 'python') if (BIN / 'python').exists() else sys.executable
#: 2 alphas x 2 seeds x 3 trials; trials of up to 60 s so that a run is in flight long enough to kill its worker.
PLAN = ['--alpha', '0.4,0.8', '--seeds', '2', '--trials', '3', '--max-trial-duration', '60', '--no-plots']


def environment() -> dict:
    env = dict(os.environ)
    env.pop(SCHEDULER_ENV, None)
    return env


def sweep(*args, cwd, timeout=300):
    return subprocess.run([PYTHON, '-m', 'navigation_strategies.cli.sweep', *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, env=environment())


class DaskCluster:
    """A scheduler (dashboard on a free port) and workers of one thread each, every process ended by PID."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.port = free_port()
        self.address = f'tcp://127.0.0.1:{self.port}'
        self.dashboard_port = free_port()
        self.workers: dict[str, subprocess.Popen] = {}
        self.scheduler = self._start('scheduler', [str(BIN / 'dask'), 'scheduler', '--host', '127.0.0.1',
                                                   '--port', str(self.port),
                                                   '--dashboard-address', f'127.0.0.1:{self.dashboard_port}'])
        self.client = None

    def _start(self, name: str, command: list[str]) -> subprocess.Popen:
        log = (self.folder / f'{name}.log').open('w')
        return subprocess.Popen(command, cwd=self.folder, stdout=log, stderr=subprocess.STDOUT, env=environment(),
                                start_new_session=True)

    def add_worker(self, command: list[str] | None = None) -> str:
        port = free_port()
        address = f'tcp://127.0.0.1:{port}'
        base = command or [str(BIN / 'dask'), 'worker']
        self.workers[address] = self._start(f'worker-{port}', [
            *base, self.address, '--nthreads', '1', '--no-nanny', '--host', '127.0.0.1', '--worker-port', str(port),
            '--no-dashboard', '--local-directory', str(self.folder / 'work')])
        return address

    def connect(self, workers: int):
        from distributed import Client  # noqa: PLC0415

        if self.client is None:
            self.client = Client(self.address, timeout=60, set_as_default=False)
        self.client.wait_for_workers(workers, timeout=120)
        return self.client

    def log(self) -> str:
        return '\n'.join(p.read_text()[-2000:] for p in sorted(self.folder.glob('*.log')))

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        for proc in self.workers.values():
            end_process(proc)
        end_process(self.scheduler)


@pytest.fixture(scope='module')
def cluster(tmp_path_factory):
    started = DaskCluster(tmp_path_factory.mktemp('dask'))
    try:
        started.add_worker()
        started.add_worker()
        started.connect(2)
        yield started
    finally:
        started.close()


@pytest.fixture(scope='module')
def local_tables(tmp_path_factory):
    """The plan's tables from the local pool (--jobs 2)."""
    folder = tmp_path_factory.mktemp('local')
    done = sweep(*PLAN, '--jobs', '2', '--out', 'local', cwd=folder)
    assert done.returncode == 0, done.stderr
    return {name: (folder / 'local' / name).read_bytes() for name in ('sweep.csv', 'summary.csv')}


def worker_script(path: Path, *first: Path) -> Path:
    """A dask-worker script whose Python sees the folders ``first`` and none of the workspace's packages."""
    prefix = repr([str(folder) for folder in first])
    path.write_text('import sys\n'
                    f"sys.path[:] = {prefix} + [p for p in sys.path if 'catkin_ws' not in p]\n"
                    'from distributed.cli.dask_worker import main\n'
                    'main()\n')
    return path


def test_a_dask_sweep_writes_the_local_pools_tables(cluster, local_tables, tmp_path):
    done = sweep(*PLAN, '--scheduler', cluster.address, '--out', 'dask', cwd=tmp_path)
    assert done.returncode == 0, done.stderr + cluster.log()
    for name, local in local_tables.items():
        assert (tmp_path / 'dask' / name).read_bytes() == local, name
    assert len(list((tmp_path / 'dask' / 'runs').glob('*.json'))) == 4
    assert f'dashboard http://127.0.0.1:{cluster.dashboard_port}/status' in done.stderr
    assert '2 workers' in done.stderr and '4/4 runs done' in done.stderr


def test_the_environment_variable_names_the_scheduler(cluster, local_tables, tmp_path):
    env = {**environment(), SCHEDULER_ENV: cluster.address}
    done = subprocess.run([PYTHON, '-m', 'navigation_strategies.cli.sweep', *PLAN, '--out', 'env'],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    assert f'on the Dask scheduler {cluster.address}' in done.stdout
    assert (tmp_path / 'env' / 'sweep.csv').read_bytes() == local_tables['sweep.csv']


def test_resume_over_dask_skips_the_finished_runs(cluster, local_tables, tmp_path):
    first = sweep(*PLAN[:1], '0.4', *PLAN[2:], '--jobs', '1', '--out', 'sw', cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / 'sw' / 'runs').glob('*.json')}
    assert len(stamps) == 2
    done = sweep(*PLAN, '--scheduler', cluster.address, '--out', 'sw', cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert '2 of 4 runs already done' in done.stderr and '2/2 runs done' in done.stderr
    assert all(path.stat().st_mtime_ns == stamp for path, stamp in stamps.items())
    assert (tmp_path / 'sw' / 'sweep.csv').read_bytes() == local_tables['sweep.csv']


def test_experiment_runs_on_dask_and_this_process_writes_the_csvs(cluster, tmp_path):
    args = ['--trials', '2', '--max-trial-duration', '10', '--seeds', '2']
    local = subprocess.run([PYTHON, '-m', 'navigation_strategies.cli.experiment', *args, '--out', 'local'],
                           cwd=tmp_path, capture_output=True, text=True, timeout=120, env=environment())
    assert local.returncode == 0, local.stderr
    done = subprocess.run([PYTHON, '-m', 'navigation_strategies.cli.experiment', *args, '--out', 'dask',
                           '--scheduler', cluster.address], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120, env=environment())
    assert done.returncode == 0, done.stderr
    names = sorted(p.name for p in (tmp_path / 'local').iterdir())
    assert len(names) == 10 and names == sorted(p.name for p in (tmp_path / 'dask').iterdir())
    for name in names:
        assert (tmp_path / 'dask' / name).read_bytes() == (tmp_path / 'local' / name).read_bytes(), name


@pytest.mark.parametrize('args', [['--jobs', '2'], ['--bag']])
def test_scheduler_with_jobs_or_bag_is_one_line_and_exit_2(tmp_path, args):
    module, command = ('sweep', PLAN) if '--jobs' in args else ('experiment', ['--trials', '1'])
    done = subprocess.run([PYTHON, '-m', f'navigation_strategies.cli.{module}', *command, *args,
                           '--scheduler', 'tcp://127.0.0.1:1', '--out', 'out'], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60, env=environment())
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and args[0] in lines[0] and '--scheduler' in lines[0], done.stderr
    assert not (tmp_path / 'out').exists()


def test_an_unreachable_or_malformed_address_is_one_line_within_seconds(tmp_path, capsys, monkeypatch):
    from navigation_strategies.cli import sweep  # noqa: PLC0415 - in this process: no interpreter start per case
    from navigation_strategies.experiments.cluster import CONNECT_TIMEOUT  # noqa: PLC0415

    monkeypatch.delenv(SCHEDULER_ENV, raising=False)
    silent = socket.socket()  # accepts connections and never answers
    silent.bind(('127.0.0.1', 0))
    silent.listen()
    accepted = []
    threading.Thread(target=lambda: accepted.append(silent.accept()), daemon=True).start()
    out = tmp_path / 'sw'
    (out / 'runs').mkdir(parents=True)
    kept = out / 'runs' / 'kept.json'
    kept.write_text('{}')
    try:
        for address, words in ((f'tcp://127.0.0.1:{free_port()}', 'cannot reach the Dask scheduler'),
                               (f'tcp://127.0.0.1:{silent.getsockname()[1]}',
                                f'no Dask scheduler answers at tcp://127.0.0.1:{silent.getsockname()[1]} within '
                                f'{CONNECT_TIMEOUT:g} s'),
                               ('tcp://127.0.0.1', 'not a scheduler address'),
                               ('udp://127.0.0.1:8786', 'unknown scheme'),
                               ('127.0.0.1:99999', 'bad port')):
            start = time.monotonic()
            status = sweep.main([*PLAN, '--scheduler', address, '--out', str(out)])
            elapsed = time.monotonic() - start
            lines = capsys.readouterr().err.strip().splitlines()
            assert status == 2 and len(lines) == 1 and words in lines[0], (address, lines)
            # Wall clock, with a margin for a busy machine: we give up after CONNECT_TIMEOUT, where Dask's Client
            # would go on retrying for minutes.
            assert elapsed < CONNECT_TIMEOUT + 20, (address, elapsed)
            assert [p.name for p in out.iterdir()] == ['runs'] and kept.read_text() == '{}'
    finally:
        silent.close()


def test_scheduler_address_forms():
    assert scheduler_address(None, {}) is None
    assert scheduler_address(None, {SCHEDULER_ENV: 'node1:8786'}) == 'tcp://node1:8786'
    assert scheduler_address('tls://10.0.0.2:8786', {SCHEDULER_ENV: 'node1:8786'}) == 'tls://10.0.0.2:8786'
    with pytest.raises(ClusterError, match=SCHEDULER_ENV):
        scheduler_address(None, {SCHEDULER_ENV: 'node1'})


def test_a_worker_without_the_projects_packages_is_named(tmp_path):
    """A worker whose Python lacks navigation_strategies: one line naming the missing import, exit 2."""
    bare = DaskCluster(tmp_path)
    try:
        worker = bare.add_worker([PYTHON, str(worker_script(tmp_path / 'bare_worker.py'))])
        bare.connect(1)
        done = sweep(*PLAN, '--scheduler', bare.address, '--out', 'out', cwd=tmp_path, timeout=120)
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1, done.stderr
        assert f'Dask worker {worker} cannot import navigation_strategies' in lines[0]
        assert not (tmp_path / 'out').exists()
    finally:
        bare.close()


def test_a_worker_on_other_code_is_refused(tmp_path):
    """A worker importing an edited copy of the sources would give other results: refused before any run."""
    from navigation_strategies.experiments.specs import package_folders  # noqa: PLC0415

    copies = tmp_path / 'src'
    for package, folder in package_folders().items():
        shutil.copytree(folder, copies / package, ignore=shutil.ignore_patterns('__pycache__'))
    trials = copies / 'navigation_strategies' / 'core' / 'trials.py'
    trials.write_text(trials.read_text() + '\n# an edit\n')
    other = DaskCluster(tmp_path)
    try:
        worker = other.add_worker([PYTHON, str(worker_script(tmp_path / 'other_worker.py', copies))])
        other.connect(1)
        done = sweep(*PLAN, '--scheduler', other.address, '--out', 'out', cwd=tmp_path, timeout=120)
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1, done.stderr
        assert f'Dask worker {worker} runs other navstrat code than this checkout' in lines[0]
        assert not (tmp_path / 'out').exists()
    finally:
        other.close()


def test_ctrl_c_cancels_the_outstanding_tasks_and_keeps_the_finished_runs(cluster, tmp_path):
    # 8 runs of 12 trials of up to 60 s on 2 workers: seconds of work are left when the first record appears.
    args = [PYTHON, '-m', 'navigation_strategies.cli.sweep', '--seeds', '8', '--trials', '12',
            '--max-trial-duration', '60', '--no-plots', '--scheduler', cluster.address, '--out', 'sw']
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=environment(), preexec_fn=default_sigint)
    runs = tmp_path / 'sw' / 'runs'
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not list(runs.glob('*.json')):
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        end_process(proc)
    assert proc.returncode == 130 and 'resume' in err and 'Traceback' not in err, err
    kept = len(list(runs.glob('*.json')))
    assert 1 <= kept < 8
    client = cluster.connect(2)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and any(client.processing().values()):
        time.sleep(0.1)
    assert not any(client.processing().values())  # nothing left running for a client that is gone


def test_while_results_are_awaited_ctrl_c_sets_a_flag_instead_of_raising_inside_the_client():
    """A KeyboardInterrupt landing inside Dask's client (its locks) or inside a record being written broke the sweep
    ("cannot release un-acquired lock", exit 1): within the wait, SIGINT only sets the flag the wait looks at."""
    event = threading.Event()
    # SIGINT as in a terminal (the suite may run as a background job, which ignores it: the case below)
    outer = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with _sigint_sets(event):
            os.kill(os.getpid(), signal.SIGINT)
            assert event.wait(5)  # (no KeyboardInterrupt was raised here)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        with pytest.raises(KeyboardInterrupt):  # outside the block, Ctrl-C interrupts as before
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        # A process that ignores SIGINT (nohup, a background job) is not made interruptible by the wait.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        ignored = threading.Event()
        with _sigint_sets(ignored):
            os.kill(os.getpid(), signal.SIGINT)
            assert not ignored.wait(0.5)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, outer)


def test_a_worker_killed_mid_run_changes_nothing(cluster, local_tables, tmp_path):
    """Last in this file: it ends one of the module's two workers."""
    client = cluster.connect(2)
    proc = subprocess.Popen([PYTHON, '-m', 'navigation_strategies.cli.sweep', *PLAN,
                             '--scheduler', cluster.address, '--out', 'dask'], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=environment())
    try:
        killed = None
        deadline = time.monotonic() + 120
        while killed is None and time.monotonic() < deadline and proc.poll() is None:
            for worker, keys in client.processing().items():
                if keys and worker in cluster.workers:
                    os.kill(cluster.workers[worker].pid, signal.SIGKILL)
                    killed = worker
                    break
            time.sleep(0.01)
        assert killed is not None, 'no run was seen in flight'
        cluster.workers[killed].wait(timeout=10)
        out, err = proc.communicate(timeout=300)
    finally:
        end_process(proc)
    assert proc.returncode == 0, err + cluster.log()
    for name, local in local_tables.items():
        assert (tmp_path / 'dask' / name).read_bytes() == local, name
