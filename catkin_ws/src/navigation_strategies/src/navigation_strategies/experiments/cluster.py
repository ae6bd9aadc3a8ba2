"""Runs on a Dask distributed cluster: connect to a scheduler, check its workers, run jobs as tasks.

Pure core (dask.distributed, imported only here). Every batch of runs is one task
(:func:`~navigation_strategies.experiments.pool.run_jobs` of
:class:`~navigation_strategies.experiments.pool.Job` s: the specs and their loaded
world); a task returns its :class:`~navigation_strategies.engine.run.RunResult` s
and this process writes every file, so the workers need no shared
filesystem, no world file and no ROS: a checkout after ``make setup``
(``.venv/bin/dask worker ADDRESS``). A worker that dies mid-run loses nothing:
the scheduler runs its tasks again elsewhere, and as a run depends on its
spec only, the results are the ones a local pool gives.

Before any task is sent, :func:`connect` checks that every worker imports
the project's packages and runs the same code (:func:`~navigation_strategies.experiments.specs.sources_digest`).
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import re
import signal
import socket
import threading
import uuid
from collections.abc import Callable, Sequence

from navigation_strategies.core.contract import install_hint
from navigation_strategies.engine.run import RunResult
from navigation_strategies.experiments.pool import Job, Progress, Task, TaskError, batch_failure, run_jobs
from navigation_strategies.experiments.specs import sources_digest

#: The environment variable that gives the scheduler when ``--scheduler`` is not given (Dask's own name for it).
SCHEDULER_ENV = 'DASK_SCHEDULER_ADDRESS'
#: Seconds to reach the scheduler before giving up.
CONNECT_TIMEOUT = 5.0
#: Seconds between two looks at the tasks' states (and at a Ctrl-C) while waiting for results.
RESULT_POLL = 0.1
#: What a worker must import to run jobs (the cores and the simulator with pybullet).
WORKER_IMPORTS = ('navigation_strategies.experiments.pool', 'navstrat_sim.simulator')
SCHEMES = ('tcp', 'tls', 'ws', 'wss')
_ADDRESS = re.compile(r'^(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9a-fA-F:]+\]|[^:/\[\]]+):(?P<port>[^:/]*)/?$')


class ClusterError(Exception):
    """The cluster cannot be used (address, connection, workers); the message is the one line shown."""


def scheduler_address(option: str | None, environ=os.environ) -> str | None:
    """The scheduler to use: ``option``, else ``$DASK_SCHEDULER_ADDRESS``, else None (the local pool).

    Normalised to ``scheme://host:port`` (``host:port`` means tcp); ClusterError if malformed.
    """
    text = option if option is not None else environ.get(SCHEDULER_ENV)
    if text is None or (option is None and not text.strip()):
        return None
    where = '--scheduler' if option is not None else SCHEDULER_ENV
    match = _ADDRESS.match(text.strip())
    if not match:
        msg = f'{where}: not a scheduler address (tcp://HOST:PORT): {text!r}'
        raise ClusterError(msg)
    scheme = match['scheme'] or 'tcp'
    if scheme not in SCHEMES:
        msg = f'{where}: unknown scheme {scheme!r} in {text!r} (one of {", ".join(SCHEMES)})'
        raise ClusterError(msg)
    port = match['port']
    if not port.isdigit() or not 0 < int(port) < 65536:
        msg = f'{where}: bad port {port!r} in {text!r} (1 to 65535)'
        raise ClusterError(msg)
    return f'{scheme}://{match["host"]}:{int(port)}'


def _host_port(address: str) -> tuple[str, int]:
    host, port = address.split('://', 1)[1].rsplit(':', 1)
    return host.strip('[]'), int(port)


class Cluster:
    """A connected Dask client (a context manager); :meth:`run_batches` is what :func:`~.pool.run_many` calls."""

    def __init__(self, client, address: str):
        self.client = client
        self.address = address

    def __enter__(self) -> Cluster:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.client.close(timeout=CONNECT_TIMEOUT)

    @property
    def workers(self) -> dict:
        return self.client.scheduler_info(n_workers=-1).get('workers', {})

    def threads(self) -> int:
        """The workers' threads (what runs tasks at once; 0: no worker yet)."""
        return sum(w.get('nthreads', 0) for w in self.workers.values())

    @property
    def dashboard_link(self) -> str | None:
        if 'dashboard' not in self.client.scheduler_info().get('services', {}):
            return None
        try:
            return self.client.dashboard_link
        except Exception:  # noqa: BLE001 - a template that does not format: no link
            return None

    def describe(self) -> str:
        try:
            return self._describe()
        except Exception:  # noqa: BLE001 - the scheduler went away: the runs will say so
            return f'Dask scheduler {self.address}'

    def _describe(self) -> str:
        workers = self.workers
        threads = self.threads()
        text = f'Dask scheduler {self.address}: {len(workers)} workers, {threads} threads'
        if not workers:
            text += ' (the runs wait for workers to join)'
        link = self.dashboard_link
        return text + (f'; dashboard {link}' if link else '')

    def check_workers(self) -> None:
        """ClusterError naming the first worker that cannot run jobs (a missing import, other code)."""
        answers = self.client.run(_check_importable, on_error='return')
        for worker, answer in sorted(answers.items()):
            if isinstance(answer, BaseException):
                # a worker without the packages fails to load the check itself: the import error comes as text
                missing = re.search(r"No module named '([^']+)'", str(answer))
                if missing is None:
                    msg = f'Dask worker {worker} cannot run the project\'s code: {type(answer).__name__}: {answer}'
                else:
                    msg = (f'Dask worker {worker} cannot import {missing[1]}; start workers from a checkout after '
                           f'`make setup`: .venv/bin/dask worker {self.address}')
                raise ClusterError(msg)
        mine = sources_digest()
        for worker, digest in sorted(self.client.run(sources_digest, on_error='return').items()):
            if digest != mine:
                msg = (f'Dask worker {worker} runs other navstrat code than this checkout ({digest} vs {mine}); '
                       f'update its checkout (same commit, `make setup`) and restart it')
                raise ClusterError(msg)

    def run_batches(self, work: Sequence[list[tuple[Task, Job]]], finish: Callable[[Task, RunResult], None],
                    progress: Progress | None) -> bool:
        """One task per batch of jobs; ``finish`` each result as its batch arrives; True if interrupted (Ctrl-C).

        A failed task cancels the others and raises :class:`~.pool.TaskError`. Ctrl-C only sets a flag that the
        wait looks at: a KeyboardInterrupt raised inside Dask's client (in its locks, or in ``finish`` writing a
        record) would leave it broken ("cannot release un-acquired lock") instead of interrupted.
        """
        tag = uuid.uuid4().hex[:8]
        futures = {self.client.submit(run_jobs, [job for _, job in batch], pure=False,
                                      key=f'navstrat-{batch[0][0].spec.run_id}-{batch[0][0].index}-{len(batch)}-{tag}'):
                   [task for task, _ in batch]
                   for batch in work}
        pending = list(futures)  # (in submission order: results are taken in that order when several are done)

        def take(future) -> None:
            pending.remove(future)
            tasks = futures[future]
            task = tasks[0]
            if future.status == 'error':
                raise batch_failure(tasks, future.exception())
            if future.status != 'finished':
                lost = self.client.status != 'running'
                error = ClusterError(f'lost the connection to the Dask scheduler at {self.address}' if lost
                                     else f'its task was {future.status} on the cluster')
                raise TaskError(task, error)
            try:
                for task, result in zip(tasks, future.result()):
                    if progress is not None:
                        for trial in result.trials:
                            progress.trial(trial.duration)
                    finish(task, result)
            except Exception as err:
                raise TaskError(task, err) from err

        interrupted = threading.Event()
        with _sigint_sets(interrupted):
            try:
                while pending and not interrupted.is_set():
                    done = [f for f in pending if f.done()]
                    for future in done:
                        take(future)
                    if not done:
                        interrupted.wait(RESULT_POLL)
            except TaskError:
                self.client.cancel(pending)
                raise
            if not interrupted.is_set():
                return False
            for future in [f for f in pending if f.status == 'finished']:  # results already here: kept
                with contextlib.suppress(TaskError):
                    take(future)
            self.client.cancel(pending)
            return True


@contextlib.contextmanager
def _sigint_sets(event: threading.Event):
    """Within the block, Ctrl-C (SIGINT) sets ``event`` instead of raising KeyboardInterrupt (main thread only:
    elsewhere no signal arrives). A process that ignores SIGINT (a background job, ``nohup``) goes on ignoring it."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        yield
        return
    previous = signal.signal(signal.SIGINT, lambda _signum, _frame: event.set())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _check_importable() -> str:
    """Runs on each worker: the modules a job needs import there."""
    import importlib  # noqa: PLC0415

    for name in WORKER_IMPORTS:
        if name == 'navstrat_sim.simulator':
            from navigation_strategies.engine.run import import_simulator  # noqa: PLC0415

            import_simulator()  # pybullet, with its build banner silenced
        else:
            importlib.import_module(name)
    return 'ok'


async def _handshake(address: str) -> None:
    from distributed.comm import connect as comm_connect  # noqa: PLC0415

    comm = await comm_connect(address, timeout=CONNECT_TIMEOUT)
    await comm.close()


def connect(address: str) -> Cluster:
    """A :class:`Cluster` on the scheduler at ``address`` (already normalised), its workers checked.

    ClusterError within about :data:`CONNECT_TIMEOUT` s if nothing answers there.
    """
    import importlib.util  # noqa: PLC0415
    import logging  # noqa: PLC0415

    if importlib.util.find_spec('distributed') is None:  # the pip install without the extra
        msg = f'a Dask scheduler ({address}) needs Dask: {install_hint("dask")}'
        raise ClusterError(msg)
    host, port = _host_port(address)
    try:  # a quick, precise answer for the common mistakes (nothing listens, unknown host)
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT).close()
    except OSError as err:
        reason = err.strerror or str(err) or type(err).__name__
        msg = f'cannot reach the Dask scheduler at {address}: {reason}'
        raise ClusterError(msg) from None
    from distributed import Client  # noqa: PLC0415

    # its retries, warnings and reconnection tracebacks are not the user's business: what fails is one line of ours
    for name in ['distributed', *logging.root.manager.loggerDict]:
        if name.split('.')[0] == 'distributed':
            logging.getLogger(name).setLevel(logging.CRITICAL)
    try:  # Dask's handshake first: a Client that fails to start lingers and stalls the exit
        asyncio.run(asyncio.wait_for(_handshake(address), CONNECT_TIMEOUT + 1))
    except Exception as err:  # noqa: BLE001 - whatever answers there, it is not a usable scheduler
        reason = f'{type(err).__name__}: {err}' if str(err) else type(err).__name__
        msg = f'no Dask scheduler answers at {address} within {CONNECT_TIMEOUT:g} s ({reason})'
        raise ClusterError(msg) from None
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except Exception as err:  # noqa: BLE001
        msg = f'cannot connect to the Dask scheduler at {address} within {CONNECT_TIMEOUT:g} s: {err}'
        raise ClusterError(msg) from None
    cluster = Cluster(client, address)
    try:
        cluster.check_workers()
    except ClusterError:
        cluster.close()
        raise
    except Exception as err:  # noqa: BLE001 - the scheduler went away meanwhile
        cluster.close()
        msg = f'lost the Dask scheduler at {address} while checking its workers ({type(err).__name__})'
        raise ClusterError(msg) from None
    except BaseException:
        cluster.close()
        raise
    return cluster
