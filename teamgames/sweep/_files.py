"""The file operations of a sweep's output: a lock on the file itself, whole reads and writes of a
descriptor, and an atomic replacement that keeps a symbolic link a link.

A sweep's CSV is locked with ``flock`` on the file's own inode, so that two sweeps on one file under
two names (a symbolic link, a hard link) exclude each other without a lock file.  When the file is
rewritten (rows put in task order, failed rows removed) a new inode takes the name; a second sweep
that opened the old inode just before might then lock it after the first let it go.  :func:`lock`
therefore checks, once the lock is held, that the name still leads to the locked inode, and starts
again otherwise; and the writer keeps holding every inode it rewrote until it ends.
"""

from __future__ import annotations

import contextlib
import os
import stat
from pathlib import Path

from ..errors import FormatError

__all__ = ["stat_regular", "lock", "read_all", "write_all", "replace"]

#: How often :func:`lock` starts again when the file is replaced between opening and locking it.
_LOCK_TRIES = 20


def stat_regular(path: Path) -> os.stat_result | None:
    """``os.stat(path)`` (None if it does not exist); FormatError if it is not a regular file."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    if not stat.S_ISREG(st.st_mode):
        raise FormatError(f"{path}: not a regular file; a sweep writes to a regular file only")
    return st


def lock(path: Path) -> int:
    """Open ``path`` (created if missing) for appending and take its exclusive ``flock``.

    Returns
    -------
    int
        The descriptor; closing it releases the lock.

    Raises
    ------
    FormatError
        If another process holds the lock, or ``path`` is not a regular file.
    """
    import fcntl

    for _ in range(_LOCK_TRIES):
        stat_regular(path)
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise FormatError(f"{path}: another sweep is writing to this file") from None
        held = os.fstat(fd)
        try:
            now = os.stat(path)
        except FileNotFoundError:
            now = None
        if now is not None and (now.st_dev, now.st_ino) == (held.st_dev, held.st_ino):
            return fd
        os.close(fd)  # the name was given to a new file (a sweep's rewrite) meanwhile: lock that one
    raise FormatError(f"{path}: another sweep keeps replacing this file")


def read_all(fd: int) -> bytes:
    """The whole content of the file open as ``fd``."""
    os.lseek(fd, 0, os.SEEK_SET)
    chunks = []
    while chunk := os.read(fd, 1 << 20):
        chunks.append(chunk)
    return b"".join(chunks)


def write_all(fd: int, data: bytes) -> None:
    """Write all of ``data`` at ``fd``'s position (the end, for an appending descriptor); ``fsync``."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]
    os.fsync(fd)


def replace(path: Path, data: bytes) -> int:
    """Give ``data`` to the file ``path`` names, atomically: a kill leaves the old or the new content.

    The bytes go to a temporary file beside the real file (a symbolic link is followed and stays a
    link), ``fsync``-ed, which is renamed over it; the directory is ``fsync``-ed too.  The new file
    is a new inode (a hard link to the old one keeps the old content), locked from its creation, so
    that no other sweep can take it between the rename and its writer's next step.

    Returns
    -------
    int
        A descriptor of the new file, open for appending and holding its ``flock``.
    """
    import fcntl

    real = Path(os.path.realpath(path))
    tmp = real.with_name(f".{real.name}.{os.getpid()}.tmp")
    try:
        mode: int | None = stat.S_IMODE(os.stat(real).st_mode)
    except FileNotFoundError:
        mode = None  # a new file: the default mode (0o666 less the umask)
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)  # left by a killed run of this process id
    fd = os.open(tmp, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_APPEND, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        write_all(fd, data)
        if mode is not None:
            os.fchmod(fd, mode)
        os.replace(tmp, real)
    except BaseException:
        os.close(fd)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    dir_fd = os.open(real.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
    return fd
