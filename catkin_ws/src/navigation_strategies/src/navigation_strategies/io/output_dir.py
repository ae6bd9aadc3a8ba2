"""The output directory of a run, checked before the first trial: it exists, takes a file, has room.

Pure (standard library only). The gating node and the ``experiment`` / ``sweep``
CLIs call :func:`prepare_output_dir` at start (it creates nothing), so an unwritable directory or a
nearly full disk stops the run with one clear line instead of losing its
results at the end.
"""

from __future__ import annotations

import os
import tempfile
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
