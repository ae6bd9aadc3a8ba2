"""The output directory of a run, checked before the first trial (it exists, takes a file, has room); graph run ids.

Pure (standard library only). The gating node and the ``experiment`` / ``sweep``
CLIs call :func:`prepare_output_dir` at start (it creates nothing), so an unwritable directory or a
nearly full disk stops the run with one clear line instead of losing its
results at the end.
"""

from __future__ import annotations

import glob
import itertools
import os
import tempfile
import time
from pathlib import Path

#: Below this much free space (bytes) on the output directory's disk a run does not start: the CSVs are small,
#: but a bag of a 50-trial graph run takes tens of MB.
MIN_FREE_BYTES = 100 * 2**20


class OutputDirError(OSError):
    """The output directory cannot take the run's results; the message is the one line to show."""


def free_bytes(path: str | Path) -> int:
    """Bytes an unprivileged writer may still use on the file system of ``path`` (statvfs)."""
    stats = os.statvfs(path)
    return stats.f_bavail * stats.f_frsize


def _megabytes(size: int) -> str:
    return f'{size / 2**20:.0f} MB'


def prepare_output_dir(path: str | Path, min_free: int = MIN_FREE_BYTES) -> Path:
    """Checks that the run's results can be written in ``path`` (or that it can be created) and that the disk has room.

    Returns the directory; raises :class:`OutputDirError` naming the problem. Creates nothing (a run refused later,
    e.g. for a missing simulator, leaves no trace): a directory that does not exist yet is checked through its
    nearest existing parent, with a probe file that is removed at once.
    """
    out = Path(path).expanduser()
    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    action = 'write in' if existing == out else 'create'
    if not existing.is_dir():
        msg = f'cannot {action} the output directory {out}: {existing} is not a directory'
        raise OutputDirError(msg)
    try:
        with tempfile.NamedTemporaryFile(dir=existing, prefix='.navstrat-probe-'):
            pass
    except OSError as err:
        msg = f'cannot {action} the output directory {out}: {err.strerror or err}'
        raise OutputDirError(msg) from err
    free = free_bytes(existing)
    if free < min_free:
        msg = (f'the disk of the output directory {out} is (nearly) full: {_megabytes(free)} free, '
               f'a run needs at least {_megabytes(min_free)}')
        raise OutputDirError(msg)
    return out


#: A graph run's id: its start time to the second (``20261212-093000``), then ``-2``, ``-3`` ... if that is taken.
RUN_ID_TIME_FORMAT = '%Y%m%d-%H%M%S'
CLAIM_PREFIX = '.navstrat-run-'  # the empty file that holds a run id while the run has written nothing else


def claim_run_id(directory: str | Path, now: float | None = None) -> tuple[str, Path]:
    """A run id that no other run of ``directory`` has, and the claim file that holds it (remove it at the end).

    An id is taken when a file of the directory starts with ``<id>_`` (an earlier run's results or bag) or another
    run holds its claim (a run started in the same second, also from another ROS master): the claim is created
    exclusively, so two runs never get the same id. Creates ``directory`` if needed (the run is starting).
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    base = time.strftime(RUN_ID_TIME_FORMAT, time.localtime(now))
    for number in itertools.count(1):
        run_id = base if number == 1 else f'{base}-{number}'
        if any(out.glob(f'{glob.escape(run_id)}_*')):
            continue
        claim = out / f'{CLAIM_PREFIX}{run_id}'
        try:
            os.close(os.open(claim, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
        except FileExistsError:
            continue
        return run_id, claim
    raise AssertionError('unreachable')  # itertools.count never ends
