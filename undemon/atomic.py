"""Atomic file output: write to a temporary file in the target folder, then rename.

A crash or Ctrl-C during a write leaves the earlier file (or none), never a partial one. A write
that fails for lack of space (a full device, a quota, the file size limit) raises
``OutputError`` (exit 3) naming the file and the cause (``write_failure``).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from undemon.errors import OutputError

__all__ = ["atomic_path", "atomic_open", "atomic_write_bytes", "atomic_write_text", "atomic_save_npy",
           "is_temp_file", "remove_temp_files", "write_failure", "temp_folder"]

_TMP_PREFIX = ".undemon-tmp-"
# mkstemp creates files 0600; outputs get the usual 0666 & ~umask. Read once, before any thread
# starts (os.umask can only be read by setting it).
_UMASK = os.umask(0)
os.umask(_UMASK)


def is_temp_file(path: str | os.PathLike[str]) -> bool:
    """True for the temporary files this module creates (tests use it to find leftovers)."""
    return Path(path).name.startswith(_TMP_PREFIX)


def remove_temp_files(folder: str | os.PathLike[str]) -> int:
    """Remove the temporary files of writes that never finished directly in ``folder`` (a process
    killed while writing leaves its own; only for a folder no writer uses any more). Returns how many."""
    removed = 0
    for path in Path(folder).glob(_TMP_PREFIX + "*"):
        if path.is_file():
            path.unlink(missing_ok=True)
            removed += 1
    return removed


#: numpy's message for a short write (``ndarray.tofile``), which carries no errno
_SHORT_WRITE = re.compile(r"^(\d+) requested and (\d+) written$")


def write_failure(path: str | os.PathLike[str], exc: OSError) -> OutputError | None:
    """The OutputError for a write of ``path`` that failed for lack of space, or None for any other
    OSError: ENOSPC / EDQUOT ("no space left on device", "disk quota exceeded"), EFBIG (the file
    size limit) and numpy's errno-less short write ("N requested and M written": a full device
    when the folder has no space left, else a size limit)."""
    where = Path(path)
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        reason = "no space left on device" if exc.errno == errno.ENOSPC else "disk quota exceeded"
    elif exc.errno == errno.EFBIG:
        reason = "file too large (the file size limit, ulimit -f, or the file system's)"
    elif exc.errno is None and _SHORT_WRITE.match(str(exc)):
        try:
            free = shutil.disk_usage(where.parent).free
        except OSError:
            free = 0
        reason = ("no space left on device" if free < (1 << 20) else
                  "the write stopped short with space left on the device (the file size limit, ulimit -f?)")
    else:
        return None
    return OutputError(f"{where}: cannot write: {reason}")


def temp_folder(path: str | os.PathLike[str]) -> Path:
    """A new empty folder beside ``path``, named as the temporary files are (``is_temp_file``), for a
    writer that builds its file inside a folder of its own before it is renamed onto ``path``. The
    caller removes it. OutputError when the disk is full (``write_failure``)."""
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(prefix=_TMP_PREFIX, dir=target.parent))
    except OSError as exc:
        full = write_failure(target, exc)
        if full is not None:
            raise full from None
        raise


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path``.

    The temporary name keeps the suffix of ``path`` so that writers that look at the
    extension (OpenCV, numpy) pick the right format. On any exception (including
    KeyboardInterrupt) the temporary file is removed and ``path`` is untouched.
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=_TMP_PREFIX, suffix=target.suffix, dir=target.parent)
    except OSError as exc:
        full = write_failure(target, exc)
        if full is not None:
            raise full from None
        raise
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)
        yield tmp
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        full = write_failure(target, exc) if isinstance(exc, OSError) else None
        if full is not None:
            raise full from None
        raise


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """Like ``open(path, mode)`` for writing, but the file appears only when complete."""
    with atomic_path(path) as tmp:
        with open(tmp, mode, **kwargs) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as handle:
        handle.write(data)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_open(path, "w", encoding="utf-8") as handle:
        handle.write(text)


def atomic_save_npy(path: str | os.PathLike[str], array: Any) -> None:
    """``numpy.save`` to ``path`` atomically (``path`` should end in ``.npy``)."""
    import numpy as np

    with atomic_open(path, "wb") as handle:
        np.save(handle, np.asarray(array))
