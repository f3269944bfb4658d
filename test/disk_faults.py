"""
Faults of the disk under the bag layer, for the recording tests, and a polling wait.

Every write of the bag layer goes through ``crane_absorber.bags.writer.write_fd``; the tests
replace that seam to make writes fail as on a full disk.
"""

import errno
import os
import time

from crane_absorber.bags import writer as bag_writer

NO_SPACE = os.strerror(errno.ENOSPC)
"""The operating system's text for ENOSPC ('No space left on device')."""


def full_disk(monkeypatch, after=0, times=None, partial=False):
    """
    Make the writes of the bag layer after the ``after``-th fail with ENOSPC.

    Parameters
    ----------
    monkeypatch : pytest.MonkeyPatch
        Undoes the change at the end of the test.
    after : int
        Writes that succeed first.
    times : int, optional
        How many writes fail (None: every later one).
    partial : bool
        A failing write first writes half of its data, as a filling disk does.

    Returns
    -------
    dict
        ``{'n': writes asked for, 'failed': writes failed}``, updated as the test runs.

    """
    calls = {'n': 0, 'failed': 0}
    real = bag_writer.write_fd

    def write(fd, data):
        calls['n'] += 1
        if calls['n'] > after and (times is None or calls['failed'] < times):
            calls['failed'] += 1
            if partial:
                real(fd, bytes(data[:len(data) // 2]))
            raise OSError(errno.ENOSPC, NO_SPACE)
        return real(fd, data)

    monkeypatch.setattr(bag_writer, 'write_fd', write)
    return calls


def wait_for(predicate, timeout=60.0):            # bounds a hang only
    """Poll until ``predicate()``; a guard against hangs, not a timing assertion."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError('condition not reached')
        time.sleep(0.005)
