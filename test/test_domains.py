"""
The ROS domain blocks of concurrent test runs (test/domains.py), with locks in a private folder.

Each claim runs in its own process, as concurrent suites do: two live claims get disjoint
blocks, a killed process's block is taken by the next claim, a full range is refused with a
line naming the IDs held, a held ID is stepped over, and a CRANE_TEST_DOMAIN_SHIFT run's IDs
are kept off.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys

import domains
import pytest

TEST_DIR = Path(__file__).resolve().parent
HOLDER = """
import sys
sys.path.insert(0, sys.argv[1])
import domains
args = dict(lock_dir=sys.argv[2], size=int(sys.argv[3]), first=1, last=int(sys.argv[4]))
try:
    block = domains.claim(**args)
except domains.NoFreeBlock as exc:
    print('none', exc, flush=True)
    sys.exit(3)
print(' '.join(map(str, block.ids)), flush=True)
sys.stdin.read()                  # hold the locks until stdin closes (or the process dies)
"""


class Holder:
    """A process holding a claimed block until closed or killed."""

    def __init__(self, lock_dir, size=5, last=20):
        self.process = subprocess.Popen(
            [sys.executable, '-c', HOLDER, str(TEST_DIR), str(lock_dir), str(size), str(last)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.line = self.process.stdout.readline().strip()

    @property
    def ids(self):
        return [int(i) for i in self.line.split()]

    def close(self):
        if self.process.poll() is None:
            self.process.stdin.close()
            self.process.wait(timeout=60)

    def kill(self):
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=60)


@pytest.fixture
def holders(tmp_path):
    started = []

    def start(**kwargs):
        started.append(Holder(tmp_path, **kwargs))
        return started[-1]

    yield start
    for holder in started:
        holder.kill()


def test_two_live_claims_get_disjoint_blocks_and_a_dead_ones_block_is_reused(holders):
    first, second = holders(), holders()
    assert first.ids == [1, 2, 3, 4, 5]
    assert second.ids == [6, 7, 8, 9, 10]
    first.kill()                                  # SIGKILL: no clean-up runs
    third = holders()
    assert third.ids == [1, 2, 3, 4, 5]
    second.close()
    assert holders().ids == [6, 7, 8, 9, 10]


def test_a_full_range_is_refused_naming_the_held_ids(holders, tmp_path):
    holders(size=10, last=20)
    holders(size=10, last=20)
    refused = holders(size=10, last=20)
    assert refused.process.wait(timeout=60) == 3
    assert refused.line.startswith('none only 0 of the 10 ROS domain IDs the DDS tests need '
                                   'are free in 1..20 (held by other test runs: 1-20;')
    assert domains.SHIFT_VARIABLE in refused.line


def test_a_block_takes_the_lowest_free_ids_around_a_held_one(tmp_path):
    fd = domains.try_lock(3, tmp_path)
    try:
        block = domains.claim(size=4, lock_dir=tmp_path, first=1, last=20)
        assert block.ids == [1, 2, 4, 5]
        assert 'ROS domains 1-2, 4-5 (test numbers 0-3' in block.describe()
        assert domains.try_lock(5, tmp_path) is None      # held by this process's block
        block.release()
        again = domains.try_lock(5, tmp_path)
        assert again is not None
        os.close(again)
    finally:
        os.close(fd)


def test_a_shifted_run_locks_its_ids_and_names_those_held_elsewhere(tmp_path):
    other = domains.claim(size=3, lock_dir=tmp_path, first=1, last=20)
    try:
        block = domains.shifted_block(231, size=5, lock_dir=tmp_path)
        assert block.ids == [231, 232, 0, 1, 2]
        assert block.held == [1, 2]
        assert 'held by another run: 1-2' in block.describe()
        with pytest.raises(domains.NoFreeBlock, match=r'only 17 of the 20 .*held by other '
                           r'test runs: 1-3;'):
            domains.claim(size=20, lock_dir=tmp_path, first=1, last=20)
        block.release()
    finally:
        other.release()


def test_numbers_outside_the_block_are_refused():
    block = domains.Block(range(10, 15), [])
    assert block.domain(0) == 10 and block.domain(4) == 14
    with pytest.raises(ValueError, match=r'test domain number 5 is outside 0\.\.4'):
        block.domain(5)


def test_this_session_holds_its_block_and_its_children_inherit_it():
    block = domains.claim_session()
    assert os.environ['ROS_DOMAIN_ID'] == str(block.domain(0))
    assert domains.shifted(domains.BLOCK - 1) == block.ids[-1]
    if block.shift is None:
        assert len(set(block.ids)) == domains.BLOCK == len(block.ids)
        assert 1 <= min(block.ids) and max(block.ids) <= domains.MAX_DOMAIN_ID
        assert all(domains.try_lock(i) is None for i in block.ids)
    child = subprocess.run([sys.executable, '-c', 'import os; print(os.environ["ROS_DOMAIN_ID"])'],
                           capture_output=True, text=True, timeout=60)
    assert child.stdout.strip() == str(block.domain(0))
