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

Each test number belongs to one test file: :data:`NUMBERS` is the one table of them. A test
file may use its numbers as often as it likes (its tests run one after the other); no other
file may use them, so that a node one file's test leaves running never meets another file's
test. :func:`shifted` (and ``node_harness.domain``) find the test file that asks on the call
stack, the outermost ``test/**/test_*.py`` frame (helpers such as ``node_harness``,
``shell_sim``, ``dds_probe`` or another test file's functions pass through; a fixture of a
``conftest.py`` is named by PYTEST_CURRENT_TEST), and refuse a number that file does not own
with one line naming the number, the file and the owner. test/test_domains.py checks the table
and scans ``test/`` for literal numbers not in it.
"""

import errno
import fcntl
import os
import sys

MAX_DOMAIN_ID = 232
FIRST_ID = 1                 # domain 0 is the default of every ROS process: never claimed
BLOCK = 77                   # test numbers 0..76; three blocks in 1..232
LOCK_DIR = '/tmp'
LOCK_NAME = 'crane_absorber-ros-domain-{}.lock'
SCAN_LOCK = 'crane_absorber-ros-domains.lock'
SHIFT_VARIABLE = 'CRANE_TEST_DOMAIN_SHIFT'
TEST_DIR = os.path.dirname(os.path.realpath(__file__))
REPO_DIR = os.path.dirname(TEST_DIR)

# The test numbers (1 .. BLOCK - 1) of each test file, by path from the repository root. A new
# DDS test takes numbers no line holds (``free_numbers()``) and adds them to its file's line.
NUMBERS = {
    'test/bags/test_consistency.py': (46,),
    'test/bags/test_writer.py': (41,),
    'test/ros/test_callback_reports.py': (33,),
    'test/ros/test_command_flood.py': (2,),
    'test/ros/test_console.py': (4,),
    'test/ros/test_foxglove_live.py': (3,),
    'test/ros/test_inbox.py': (66, 67, 68, 69, 72),
    'test/ros/test_install_lookup.py': (9,),
    'test/ros/test_interface_docs.py': (31, 32),
    'test/ros/test_launch.py': (24,),
    'test/ros/test_estimator_node.py': (45,),
    'test/ros/test_node.py': (10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 30, 35, 36, 37, 40, 42,
                              43, 44),
    'test/ros/test_node_description.py': (74,),
    'test/ros/test_node_fallbacks.py': (47, 48, 49),
    'test/ros/test_node_process.py': (20, 21, 22, 23, 25, 26, 27),
    'test/ros/test_node_recording.py': (60, 61, 62, 63, 64, 65),
    'test/ros/test_node_signals.py': (38, 39),
    'test/ros/test_node_wire.py': (70, 71),
    'test/ros/test_overrides.py': (75,),
    'test/ros/test_param_dump.py': (28, 29),
    'test/ros/test_parameter_events.py': (73,),
    'test/ros/test_recording_time_base.py': (76,),
    'test/ros/test_soak.py': (1,),
    'test/ros/test_start_interrupt.py': (34,),
    'test/ros/test_state_publisher_sync.py': (7, 8),
    'test/tools/test_command_tool.py': (5, 6),
    'test/tools/test_replay.py': (51, 52, 53, 54, 55, 56, 57, 58, 59),
    'test/tools/test_teleop.py': (50,),
}

_session = None


class NoFreeBlock(RuntimeError):
    """Every block of domain IDs has an ID held by another run."""


class NotOwned(RuntimeError):
    """A test asked for a test number its file does not own in :data:`NUMBERS`."""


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


def owners(table=None):
    """Return ``{number: [file, ...]}`` of the table: the files that declare each number."""
    found = {}
    for path, numbers in (NUMBERS if table is None else table).items():
        for number in numbers:
            found.setdefault(number, []).append(path)
    return found


def free_numbers(table=None):
    """Return the test numbers no file owns."""
    taken = owners(table)
    return [n for n in range(1, BLOCK) if n not in taken]


def table_problems(table=None):
    """Return one line per fault of the table: a number twice, outside 1..BLOCK-1, a lost file."""
    table = NUMBERS if table is None else table
    problems = [f'{path} owns test numbers but does not exist' for path in table
                if not os.path.isfile(os.path.join(REPO_DIR, path))]
    for number, paths in sorted(owners(table).items(), key=lambda item: str(item[0])):
        if not (isinstance(number, int) and 1 <= number < BLOCK):
            problems.append(f'{", ".join(paths)}: test number {number!r} is outside '
                            f'1..{BLOCK - 1}')
        if len(paths) > 1:
            problems.append(f'test number {number} is declared by {" and ".join(paths)}')
    return problems


def _test_file_of(path):
    """Return ``path`` from the repository root when it is a test_*.py under test/, else None."""
    name = os.path.basename(path)
    if not (name.startswith('test_') and name.endswith('.py')):
        return None
    path = os.path.realpath(path)
    if os.path.commonpath([path, TEST_DIR]) != TEST_DIR:
        return None
    return os.path.relpath(path, REPO_DIR).replace(os.sep, '/')


def _current_test_file():
    """Return the test file PYTEST_CURRENT_TEST names (``path::test (phase)``), or None."""
    node = os.environ.get('PYTEST_CURRENT_TEST', '').split('::')[0]
    parts = [p for p in node.split('/') if p]
    for start in range(len(parts)):                 # the node ID is relative to pytest's rootdir
        for root in (REPO_DIR, TEST_DIR):
            path = os.path.join(root, *parts[start:])
            if os.path.isfile(path) and _test_file_of(path):
                return _test_file_of(path)
    return None


def calling_test_file():
    """
    Return the test file that asks, from the call stack, else from PYTEST_CURRENT_TEST.

    That is the outermost test_*.py frame (the running test's, when it calls a helper of
    another test file), but a test module's own body (its decorators) counts for that module
    even when another test module imports it.
    """
    frame, owner = sys._getframe(1), None
    while frame is not None:
        path = _test_file_of(frame.f_code.co_filename)
        if path:
            owner = path
            if frame.f_code.co_name == '<module>':
                break
        frame = frame.f_back
    return owner or _current_test_file()


def check_owner(number, test_file, table=None):
    """Raise :class:`NotOwned` unless ``test_file`` alone owns test number ``number``."""
    table = NUMBERS if table is None else table
    declared = owners(table).get(number, [])
    if declared == [test_file]:
        return
    free = compact(free_numbers(table)) or 'none'
    where = f'NUMBERS in test/domains.py; free numbers: {free}'
    if len(declared) > 1:
        raise NotOwned(f'test domain number {number} asked for by {test_file} is declared by '
                       f'{" and ".join(declared)}: one file each ({where})')
    if test_file is None:
        owner = declared[0] if declared else 'no file'
        raise NotOwned(f'test domain number {number} is asked for outside a test file (no '
                       f'test/**/test_*.py on the call stack, no PYTEST_CURRENT_TEST); its '
                       f'owner is {owner} ({where})')
    if not declared:
        raise NotOwned(f'test domain number {number} is not declared for {test_file}: add it '
                       f'to the line of that file ({where})')
    raise NotOwned(f'test domain number {number} belongs to {declared[0]}, not to {test_file} '
                   f'({where})')


def shifted(number):
    """
    Return the ROS_DOMAIN_ID to use for the test domain ``number``.

    Raises :class:`NotOwned` unless the calling test file owns ``number`` in :data:`NUMBERS`.
    """
    if isinstance(number, str) and number.strip().isdigit():
        number = int(number)
    check_owner(number, calling_test_file())
    if _session is not None:
        return _session.domain(number)
    shift = shift_override()
    if shift is None:
        raise RuntimeError('no ROS domain block claimed for the DDS tests: run them with '
                           'pytest, whose test/conftest.py claims one')
    return Block([(n + shift) % (MAX_DOMAIN_ID + 1) for n in range(BLOCK)], []).domain(number)
