"""Many headless runs: in this process, in a local process pool, or on a Dask cluster; and a text progress bar.

Pure core (concurrent.futures, multiprocessing; dask only inside :mod:`.cluster`, imported when a cluster is given).

* :func:`run_many` runs :class:`Task` s in the calling process (``jobs=1``),
  in ``jobs`` worker processes (:class:`concurrent.futures.ProcessPoolExecutor`,
  fork; each worker runs a batch of runs on one Simulator client), or as Dask tasks (one per batch)
  (``cluster``: a :class:`~navigation_strategies.experiments.cluster.Cluster`).
  Results do not depend on where they ran: a run depends on its spec only.
* Workers only run: a worker gets a :class:`Job` (the spec, its loaded world,
  a bag path) and returns its :class:`~navigation_strategies.engine.run.RunResult`;
  this process writes each run's CSVs (``Task.out_dir``) and calls ``on_result``
  (the sweeps store their records there), so a cluster needs no shared filesystem.
* Ctrl-C: local workers ignore SIGINT; this process tells them to stop (one
  shared event), each running run ends within ``STOP_CHECK_TICKS`` ticks with
  the trials it completed (its CSVs are still written), runs not yet started
  are skipped, and :class:`Interrupted` is raised after every worker has
  returned. On a cluster the outstanding tasks are cancelled.
* A run that fails (an exception in a worker, a worker process that dies)
  stops the other workers the same way and raises :class:`RunFailed`, which
  names the run and carries the worker's own error (also as ``__cause__``).
"""

from __future__ import annotations

import math
import multiprocessing
import signal
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from navigation_strategies.core.records import TrialRecord
from navigation_strategies.engine.run import BatchSetupError, RunResult
from navigation_strategies.experiments.specs import RunSpec, run_specs, write_outputs

#: Seconds between two looks at the workers' progress messages.
POLL_INTERVAL = 0.1
#: Runs advancing together in one batch (``--batch``), by default: bench/bench_batch.py's cost per simulated second
#: of a run at K = 8 is the lowest of 1, 8 and 32 or within the noise of K = 32's (docs/timing.md), and a batch's
#: runs wait for its last to report (smaller batches report sooner and share out between processes better).
DEFAULT_BATCH = 8
BATCH_HELP = (f'runs advancing together, tick by tick, in each process or Dask task (default {DEFAULT_BATCH}: '
              'the cost per simulated second of a run measured at batch sizes 1, 8 and 32, bench/bench_batch.py)')


class PoolError(Exception):
    """Base of what :func:`run_many` raises; ``results``: the runs finished (or partly run) before it stopped."""

    def __init__(self, message: str, results_so_far: list[RunResult]):
        super().__init__(message)
        self.results = results_so_far


class Interrupted(PoolError):  # noqa: N818 - it is what happened
    """Ctrl-C: the finished runs (and partial ones) are in ``results``."""

    def __init__(self, results_so_far: list[RunResult]):
        super().__init__('interrupted', results_so_far)


class RunFailed(PoolError):
    """A run raised (or its worker died); the message names the run and the worker's error."""

    def __init__(self, spec: RunSpec, error: BaseException, results_so_far: list[RunResult]):
        super().__init__(f'run {spec.run_id} failed: {type(error).__name__}: {error}', results_so_far)
        self.spec = spec
        self.error = error


# --------------------------------------------------------------------------- progress bar


class Progress:
    """A simple text progress bar on stderr: trials done over trials planned, runs, simulated time, speed."""

    WIDTH = 24

    def __init__(self, total_trials: int, total_runs: int, *, enabled: bool = True, stream=None, label: str = ''):
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, 'isatty') and self.stream.isatty()
        self.total_trials = max(1, total_trials)
        self.total_runs = total_runs
        self.label = label
        self.trials = 0
        self.runs = 0
        self.sim_time = 0.0
        self.start = time.monotonic()
        self._last_draw = 0.0

    def _line(self) -> str:
        fraction = min(1.0, self.trials / self.total_trials)
        filled = round(fraction * self.WIDTH)
        elapsed = time.monotonic() - self.start
        speed = self.sim_time / elapsed if elapsed > 0 else 0.0
        eta = elapsed * (1 - fraction) / fraction if fraction > 0 else float('nan')
        eta_text = f'{int(eta // 60)}:{int(eta % 60):02d}' if math.isfinite(eta) else '?'
        return (f'{self.label}[{"#" * filled}{"." * (self.WIDTH - filled)}] {self.trials}/{self.total_trials} trials, '
                f'{self.runs}/{self.total_runs} runs, {self.sim_time:.0f} s simulated ({speed:.0f} s/s), ETA {eta_text}')

    def draw(self, force: bool = False) -> None:
        if not self.tty:
            return
        now = time.monotonic()
        if force or now - self._last_draw >= 0.2:
            self._last_draw = now
            self.stream.write('\r' + self._line() + '\x1b[K')
            self.stream.flush()

    def trial(self, sim_time_delta: float = 0.0) -> None:
        self.trials += 1
        self.sim_time += sim_time_delta
        self.draw()

    def run_done(self, text: str = '') -> None:
        self.runs += 1
        if self.tty:
            self.draw(force=True)
        elif self.enabled:
            self.stream.write(f'{self.label}{self.runs}/{self.total_runs} runs done{": " + text if text else ""}\n')
            self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.draw(force=True)
            self.stream.write('\n')
            self.stream.flush()


# --------------------------------------------------------------------------- tasks and jobs


@dataclass(frozen=True)
class Job:
    """What a worker needs to do a run: the spec, its loaded world (no file needed there), a bag to write."""

    spec: RunSpec
    world: object
    bag_path: Path | None = None


@dataclass(frozen=True)
class Task:
    """One run to do: its place in the results, its spec, where this process writes its CSVs; its bag's path."""

    index: int
    spec: RunSpec
    out_dir: Path | None = None
    bag_path: Path | None = None

    def job(self) -> Job:
        from navstrat_sim.world import load_world  # noqa: PLC0415

        # Loaded where the plan is made, so a run elsewhere (a Dask worker) needs no copy of the file.
        return Job(self.spec, load_world(self.spec.world), self.bag_path)


def run_jobs(jobs: Sequence[Job], should_stop: Callable[[], bool] | None = None,
             on_trial: Callable[[int, TrialRecord], None] | None = None) -> list[RunResult]:
    """Does a batch of runs together where it is called (this process, a pool worker, a Dask worker); their worlds
    have one geometry (:func:`batches`). ``on_trial(i, trial)``: the batch's run i finished a trial."""
    return run_specs([job.spec for job in jobs], worlds=[job.world for job in jobs],
                     bag_paths=[job.bag_path for job in jobs], on_trial=on_trial, should_stop=should_stop)


def batches(work: Sequence[tuple[Task, Job]], size: int) -> list[list[tuple[Task, Job]]]:
    """The work in batches of at most ``size`` runs, each of one world geometry, in the order of the work."""
    groups: dict[tuple, list[tuple[Task, Job]]] = {}
    for item in work:
        groups.setdefault(item[1].world.geometry(), []).append(item)
    return [group[first:first + size] for group in groups.values() for first in range(0, len(group), size)]


def check_batch(size: int) -> int:
    """``size`` if it is a batch size (an int >= 1), else ValueError."""
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        msg = f'a batch holds at least one run, got {size!r}'
        raise ValueError(msg)
    return size


_STOP = None
_PROGRESS = None


def _worker_init(stop_event, progress_queue) -> None:
    global _STOP, _PROGRESS  # noqa: PLW0603 - the worker's own state
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides, through _STOP
    _STOP, _PROGRESS = stop_event, progress_queue


def _worker_run(jobs: Sequence[Job]) -> list[RunResult] | None:
    if _STOP.is_set():
        return None

    def on_trial(_: int, trial: TrialRecord) -> None:
        _PROGRESS.put(trial.duration)

    return run_jobs(jobs, _STOP.is_set, on_trial)


# --------------------------------------------------------------------------- run_many


class TaskError(Exception):
    """Internal to the runners: which task failed, with what (run_many turns it into :class:`RunFailed`)."""

    def __init__(self, task: Task, error: BaseException):
        super().__init__(str(error))
        self.task, self.error = task, error


def batch_failure(tasks: Sequence[Task], error: BaseException) -> TaskError:
    """The TaskError of a batch of ``tasks`` that raised ``error``: the run it names (a run that could not be set up),
    else the batch's first."""
    if isinstance(error, BatchSetupError):
        return TaskError(tasks[error.index], error.error)
    return TaskError(tasks[0], error)


def run_many(tasks: Sequence[Task], jobs: int = 1, progress: Progress | None = None,
             on_result: Callable[[Task, RunResult], None] | None = None, cluster=None,
             batch: int = DEFAULT_BATCH) -> list[RunResult]:
    """Runs the tasks (here, in ``jobs`` processes, or on ``cluster``) in batches of at most ``batch`` runs of one
    world geometry, advancing together (each process or Dask task runs a batch; there are never fewer batches than
    processes while there are runs enough); results in task order.

    Each result, as it arrives: its CSVs into ``task.out_dir`` (also for a partial run), the progress bar, then
    ``on_result(task, result)``. Ctrl-C: :class:`Interrupted`; a failed run: :class:`RunFailed`.
    """
    done: dict[int, RunResult] = {}

    def finish(task: Task, result: RunResult | None) -> None:
        if result is None:
            return
        if task.out_dir is not None:
            write_outputs(task.out_dir, result)
        done[task.index] = result
        if progress is not None:
            progress.run_done(_run_line(result))
        if on_result is not None:
            on_result(task, result)

    def so_far() -> list[RunResult]:
        return [done[i] for i in sorted(done)]

    check_batch(batch)
    try:
        work = [(task, _job_of(task)) for task in tasks]
        processes = max(1, min(int(jobs), len(work)))
        if cluster is not None:
            processes = max(1, cluster.threads())
        size = min(batch, max(1, math.ceil(len(work) / processes)))  # every process gets work
        if not work:
            interrupted = False
        elif cluster is not None:
            interrupted = cluster.run_batches(batches(work, size), finish, progress)
        elif processes == 1:
            interrupted = _run_here(batches(work, size), finish, progress)
        else:
            interrupted = _run_in_processes(batches(work, size), processes, finish, progress)
    except TaskError as failure:
        raise RunFailed(failure.task.spec, failure.error, so_far()) from failure.error
    if interrupted or any(r.interrupted for r in done.values()):
        raise Interrupted(so_far())
    return [done[t.index] for t in tasks]


def _job_of(task: Task) -> Job:
    try:
        return task.job()
    except Exception as err:  # the world does not load
        raise TaskError(task, err) from err


def _run_here(work: Sequence[list[tuple[Task, Job]]], finish, progress: Progress | None) -> bool:
    on_trial = (lambda _, t: progress.trial(t.duration)) if progress is not None else None
    for batch in work:
        tasks = [task for task, _ in batch]
        try:
            results = run_jobs([job for _, job in batch], on_trial=on_trial)  # Ctrl-C ends them, trials so far kept
        except Exception as err:
            raise batch_failure(tasks, err) from err
        for task, result in zip(tasks, results):
            try:
                finish(task, result)
            except Exception as err:
                raise TaskError(task, err) from err
        if any(result.interrupted for result in results):
            return True
    return False


def _run_in_processes(work: Sequence[list[tuple[Task, Job]]], jobs: int, finish, progress: Progress | None) -> bool:
    """The local pool; True if interrupted. The first failure stops every worker, then raises :class:`TaskError`."""
    context = multiprocessing.get_context('fork')
    stop = context.Event()
    queue = context.SimpleQueue()
    interrupted = False
    failure: TaskError | None = None
    with ProcessPoolExecutor(jobs, mp_context=context, initializer=_worker_init, initargs=(stop, queue)) as pool:
        futures = {pool.submit(_worker_run, [job for _, job in batch]): [task for task, _ in batch] for batch in work}
        pending = set(futures)

        def stop_all() -> None:
            stop.set()  # running runs end soon with their trials so far; queued ones return None
            for future in pending:
                future.cancel()

        while pending:
            try:
                finished, _ = wait(pending, timeout=POLL_INTERVAL, return_when=FIRST_COMPLETED)
                while not queue.empty():
                    duration = queue.get()
                    if progress is not None:
                        progress.trial(duration)
                for future in finished:
                    pending.discard(future)  # one at a time: a Ctrl-C here leaves the others for the next round
                    if future.cancelled():
                        continue
                    tasks = futures[future]
                    error = future.exception()
                    failed = None if error is None else batch_failure(tasks, error)
                    for task, result in zip(tasks, future.result() or () if error is None else ()):
                        try:  # (no results: the batch was stopped before it began)
                            finish(task, result)
                        except Exception as err:  # e.g. its CSVs cannot be written
                            failed = TaskError(task, err)
                            break
                    if failed is not None and failure is None:
                        failure = failed
                        stop_all()
            except KeyboardInterrupt:
                interrupted = True
                stop_all()
    if failure is not None:
        raise failure
    return interrupted


def _run_line(result: RunResult) -> str:
    timeouts = sum(t.timed_out for t in result.trials)
    return (f'{result.info.run_id} ({result.info.params_tag}): {len(result.trials)} trials, {timeouts} timed out, '
            f'{result.sim_time:.0f} s simulated in {result.wall_time:.1f} s' + (' (interrupted)' if result.interrupted else ''))
