"""The output directory of a run, checked before the first trial: it exists, takes a file, has room.

Pure (standard library only). The gating node and the ``experiment`` / ``sweep``
CLIs call :func:`prepare_output_dir` at start, so an unwritable directory or a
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
    """Creates ``path`` if needed and checks that a file can be written there and that the disk has room.

    Returns the directory; raises :class:`OutputDirError` naming the problem. Leaves nothing behind but the
    (possibly new, empty) directory: the probe file is removed.
    """
    out = Path(path).expanduser()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        msg = f'cannot create the output directory {out}: {err.strerror or err}'
        raise OutputDirError(msg) from err
    try:
        with tempfile.NamedTemporaryFile(dir=out, prefix='.navstrat-probe-'):
            pass
    except OSError as err:
        msg = f'cannot write in the output directory {out}: {err.strerror or err}'
        raise OutputDirError(msg) from err
    free = free_bytes(out)
    if free < min_free:
        msg = (f'the disk of the output directory {out} is (nearly) full: {_megabytes(free)} free, '
               f'a run needs at least {_megabytes(min_free)}')
        raise OutputDirError(msg)
    return out
