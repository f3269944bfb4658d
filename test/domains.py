"""
ROS domain IDs of the DDS tests: a block of IDs per test run, so that concurrent runs never meet.

Every test that touches DDS names a fixed domain number ``1 .. BLOCK - 1`` (documented per
file). At the start of the pytest session (test/conftest.py) the run claims a block of
``BLOCK`` free ROS domain IDs in ``1 .. 232``, the lowest free ones: one lock file per ID,
``/tmp/crane_absorber-ros-domain-<id>.lock``, locked with ``fcntl.flock`` for the whole session.
The kernel drops the locks when the process ends, however it ends, so a killed run frees its
block. Test number ``n`` runs on the block's ``n``-th ID (``base + n`` when the block is
consecutive, as it is when no other run holds IDs in between); number 0 is the session's own
ROS_DOMAIN_ID, inherited by every process a test starts without naming a domain. Three runs fit
at once (3 x 77 IDs); a fourth stops at the start with one line naming the IDs held. ROS domain
0, every ROS user's default, is never claimed.

CRANE_TEST_DOMAIN_SHIFT, when set, overrides the allocation: number ``n`` runs on
``(n + shift) % 233``. The locks of those IDs are taken where free (allocating runs then keep
off them); IDs already held by another run are named in the session header.
"""

import errno
import fcntl
import os

MAX_DOMAIN_ID = 232
FIRST_ID = 1                 # domain 0 is the default of every ROS process: never claimed
BLOCK = 77                   # test numbers 0..76; three blocks in 1..232
LOCK_DIR = '/tmp'
LOCK_NAME = 'crane_absorber-ros-domain-{}.lock'
SCAN_LOCK = 'crane_absorber-ros-domains.lock'
SHIFT_VARIABLE = 'CRANE_TEST_DOMAIN_SHIFT'

_session = None


class NoFreeBlock(RuntimeError):
    """Every block of domain IDs has an ID held by another run."""


class Block:
    """The ROS domain IDs of test numbers ``0 .. size - 1`` and the locks held on them."""

    def __init__(self, ids, fds, held=(), shift=None):
        self.ids = list(ids)
        self.size = len(self.ids)
        self.fds = list(fds)
        self.held = list(held)
        self.shift = shift

    def domain(self, number):
        """Return the ROS domain ID of test number ``number``."""
        number = int(number)
        if not 0 <= number < self.size:
            raise ValueError(f'test domain number {number} is outside 0..{self.size - 1} '
                             '(test/domains.py)')
        return self.ids[number]

    def describe(self):
        """Return one line for the session header."""
        span = compact(self.ids) if self.shift is None else f'{self.ids[0]}..{self.ids[-1]}'
        if self.shift is None:
            return f'ROS domains {span} (test numbers 0-{self.size - 1}, locked for this run)'
        text = f'ROS domains {span} ({SHIFT_VARIABLE}={self.shift})'
        if self.held:
            text += f'; held by another run: {compact(self.held)}'
        return text

    def release(self):
        """Drop the locks."""
        for fd in self.fds:
            os.close(fd)
        self.fds = []


def compact(ids):
    """Write sorted IDs as ranges: ``1-3, 7``."""
    parts = []
    for i in sorted(ids):
        if parts and parts[-1][1] == i - 1:
            parts[-1][1] = i
        else:
            parts.append([i, i])
    return ', '.join(f'{a}-{b}' if b > a else f'{a}' for a, b in parts)


def lock_path(domain_id, lock_dir=LOCK_DIR):
    """Return the lock file of ROS domain ``domain_id``."""
    return os.path.join(lock_dir, LOCK_NAME.format(domain_id))


def try_lock(domain_id, lock_dir=LOCK_DIR):
    """Lock domain ``domain_id`` without waiting; return the file descriptor, or None if held."""
    path = lock_path(domain_id, lock_dir)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except PermissionError:                  # another user's file: a read descriptor locks too
        fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return None
        raise
    return fd


def claim(size=BLOCK, lock_dir=LOCK_DIR, first=FIRST_ID, last=MAX_DOMAIN_ID):
    """
    Lock the ``size`` lowest free domain IDs in ``first .. last``; return them as a Block.

    Claims are serialised by a scan lock (held for the scan only), so two runs starting
    together take their IDs one after the other. Raises :class:`NoFreeBlock` naming the IDs
    held when fewer than ``size`` are free.
    """
    scan = os.open(os.path.join(lock_dir, SCAN_LOCK), os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(scan, fcntl.LOCK_EX)
        ids, fds, held = [], [], []
        for domain_id in range(first, last + 1):
            fd = try_lock(domain_id, lock_dir)
            if fd is None:
                held.append(domain_id)
                continue
            ids.append(domain_id)
            fds.append(fd)
            if len(ids) == size:
                return Block(ids, fds)
        for fd in fds:
            os.close(fd)
        raise NoFreeBlock(f'only {len(ids)} of the {size} ROS domain IDs the DDS tests need are '
                          f'free in {first}..{last} (held by other test runs: {compact(held)}; '
                          f'lock files {lock_path("<id>", lock_dir)}); wait for a run to end '
                          f'or set {SHIFT_VARIABLE}')
    finally:
        os.close(scan)


def shifted_block(shift, size=BLOCK, lock_dir=LOCK_DIR):
    """Return the block of ``CRANE_TEST_DOMAIN_SHIFT=shift``: locks taken where free."""
    ids = [(number + shift) % (MAX_DOMAIN_ID + 1) for number in range(size)]
    fds, held = [], []
    for domain_id in ids:
        fd = try_lock(domain_id, lock_dir)
        if fd is None:
            held.append(domain_id)
        else:
            fds.append(fd)
    return Block(ids, fds, held, shift)


def shift_override():
    """Return the integer CRANE_TEST_DOMAIN_SHIFT, or None when it is unset or empty."""
    text = os.environ.get(SHIFT_VARIABLE, '').strip()
    if not text:
        return None
    try:
        return int(text)
    except ValueError:
        raise ValueError(f'{SHIFT_VARIABLE}={text!r} is not an integer') from None


def claim_session():
    """
    Claim the block of this test run (test/conftest.py, at the session start) and return it.

    Sets ROS_DOMAIN_ID to the block's number 0, so that a process started without a domain
    stays inside the block.
    """
    global _session
    if _session is None:
        shift = shift_override()
        _session = claim() if shift is None else shifted_block(shift)
        os.environ['ROS_DOMAIN_ID'] = str(_session.domain(0))
    return _session


def release_session():
    """Drop the locks of this run's block (at the session end)."""
    global _session
    if _session is not None:
        _session.release()
        _session = None


def shifted(number):
    """Return the ROS_DOMAIN_ID to use for the test domain ``number``."""
    if _session is not None:
        return _session.domain(number)
    shift = shift_override()
    if shift is None:
        raise RuntimeError('no ROS domain block claimed for the DDS tests: run them with '
                           'pytest, whose test/conftest.py claims one')
    return Block([(n + shift) % (MAX_DOMAIN_ID + 1) for n in range(BLOCK)], []).domain(number)
