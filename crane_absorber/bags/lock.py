"""
The lock a bag's writer holds for as long as it writes the file.

:class:`~crane_absorber.bags.writer.BagWriter` creates ``<file>.mcap.lock`` next to its MCAP
file before the file itself and holds an exclusive ``flock`` on it until it closes the bag;
the lock file holds the writer's process id (for messages only).  The kernel releases the
lock when the process ends, however it ends (SIGKILL included), so the lock, never the pid,
says whether the recording is alive:

* :func:`~crane_absorber.bags.salvage` takes the lock without waiting (:func:`take`) and
  refuses a bag whose lock is held (:class:`~crane_absorber.errors.BagInUseError`); after it
  took it, it removes the lock file a killed recorder left behind;
* :class:`~crane_absorber.bags.reader.BagReader` asks :func:`holder` whether a file without
  footer is still being recorded (it then reads what is on disk so far).

A clean close removes the lock file.  Its name does not end in ``.mcap`` and it is never listed
in ``metadata.yaml``, so readers of the directory (rosbag2, ``rosbags``, the ``mcap`` CLI,
:func:`~crane_absorber.bags.metadata.locate_bag`) do not see it.
"""

import errno
import fcntl
import os
from pathlib import Path

from crane_absorber.errors import BagInUseError

LOCK_SUFFIX = '.lock'
"""Suffix of the lock file next to an MCAP file: ``<name>_0.mcap.lock``."""


def lock_path(mcap_path):
    """Return the lock file of an MCAP file."""
    mcap_path = Path(mcap_path)
    return mcap_path.with_name(mcap_path.name + LOCK_SUFFIX)


class BagLock:
    """An exclusive ``flock`` on a bag's lock file, held until :meth:`release`."""

    def __init__(self, path, fd):
        self.path = Path(path)
        self._fd = fd

    @property
    def held(self):
        """Return True until :meth:`release`."""
        return self._fd is not None

    def release(self, remove=True):
        """Remove the lock file (``remove``) and release the lock; idempotent, never raises."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        if remove:
            try:
                self.path.unlink()  # while still locked: no one takes a lock being removed
            except OSError:
                pass
        os.close(fd)


def _label(role):
    return f'pid {os.getpid()}\n{role}\n'.encode('ascii')


def create(mcap_path, role='recording'):
    """
    Create the lock file of a new MCAP file and lock it; return the :class:`BagLock`.

    Raises ``OSError`` (``EEXIST`` when the lock file exists: another writer's bag).
    """
    path = lock_path(mcap_path)
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.write(fd, _label(role))
    except OSError:
        os.close(fd)
        try:
            path.unlink()
        except OSError:
            pass
        raise
    return BagLock(path, fd)


def _describe(fd, path):
    """Return who holds the lock, from the lock file's text: ``process 123 (recording)``."""
    try:
        text = os.pread(fd, 200, 0).decode('ascii', 'replace').split()
    except OSError:
        text = []
    if len(text) >= 2 and text[0] == 'pid' and text[1].isdigit():
        role = f' ({text[2]})' if len(text) >= 3 else ''
        return f'process {text[1]}{role}'
    return f'another process (its lock file {path} names none)'


def holder(mcap_path):
    """
    Return who still writes ``mcap_path`` (``'process 123 (recording)'``), or None.

    None when there is no lock file or nobody holds its lock (the writer closed the bag or
    was killed).  The lock is only tested, never kept.
    """
    path = lock_path(mcap_path)
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _describe(fd, path)
        except OSError:
            return None
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def take(mcap_path, what, role='salvage'):
    """
    Take the lock of ``mcap_path`` without waiting, creating the lock file if need be.

    Returns the :class:`BagLock` (None where the directory is read-only and holds no lock
    file: nobody can be writing there).  ``what`` names the bag in the error.

    Raises
    ------
    BagInUseError
        Another process holds the lock: it is still writing the bag.

    """
    path = lock_path(mcap_path)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        if exc.errno not in (errno.EACCES, errno.EPERM, errno.EROFS):
            raise
        try:
            fd = os.open(path, os.O_RDONLY)
        except OSError:
            return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        who = _describe(fd, path)
        os.close(fd)
        raise BagInUseError(
            f'{what} is still being written by {who}, which holds {path.name}: salvage is '
            f'for recordings whose process has ended; stop the recording (the bag is then '
            f'finished) or wait for it; nothing was changed') from None
    except OSError:
        os.close(fd)
        raise
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, _label(role), 0)
    except OSError:
        pass  # a read-only lock file: the lock is held all the same
    return BagLock(path, fd)
