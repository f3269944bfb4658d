"""
Honest ends of a recording (issue 9): failures while closing, leftovers, counts, bag names.

A full disk is simulated with ENOSPC from the bag layer's single write function
(:func:`crane_absorber.bags.writer.write_fd`) and an almost full one with its free-space
function (:func:`crane_absorber.bags.writer.free_bytes`).
"""

import errno
from pathlib import Path
import re
import shutil
import threading
import time

from crane_absorber import bags
from crane_absorber.bags import writer as bag_writer
from crane_absorber.bags.recorder import Recorder
from disk_faults import full_disk, NO_SPACE, wait_for
import pytest

pytest.importorskip('rclpy.serialization')
from sensor_msgs.msg import JointState  # noqa: E402

T0 = 1_700_000_000_000_000_000
DT = 10_000_000


def joint_state(i):
    return JointState(name=['payload_swing'], position=[i * 0.5])


def record_some(recorder, start, count):
    for i in range(start, start + count):
        assert recorder.record('/js', joint_state(i), T0 + i * DT)
    wait_for(lambda: recorder.stats().queued == 0)


def with_chunks_on_disk(tmp_path, name):
    """Start a recording (no time-based flush) with complete chunks on disk and an open one."""
    recorder = Recorder(chunk_size=2048, flush_period=3600.0)
    path = recorder.start(tmp_path, name=name)
    record_some(recorder, 0, 200)
    wait_for(lambda: recorder.stats().written > 0)
    record_some(recorder, 200, 5)
    return recorder, path


# -- item 1: a failure while closing is not a clean finish -------------------------------------


def test_disk_full_while_closing_is_an_error_not_a_clean_finish(tmp_path, monkeypatch):
    recorder, path = with_chunks_on_disk(tmp_path, 'closing')
    on_disk = recorder.stats().written
    full_disk(monkeypatch)
    stats = recorder.stop()
    assert stats.state == 'error' and recorder.state == 'error'
    assert NO_SPACE in stats.last_error and 'salvage' in stats.last_error
    assert str(path) in stats.last_error
    assert stats.last_error.count(NO_SPACE) == 1
    assert not (path / 'metadata.yaml').exists()
    monkeypatch.undo()
    report = bags.salvage(path)
    assert report.messages == stats.written == on_disk
    # The next recording starts as usual and ends clean.
    second = recorder.start(tmp_path, name='next')
    record_some(recorder, 0, 3)
    assert recorder.stop().state == 'idle'
    assert (second / 'metadata.yaml').exists()


def test_deleted_bag_directory_is_an_error_when_closing(tmp_path):
    recorder, path = with_chunks_on_disk(tmp_path, 'deleted')
    shutil.rmtree(path)
    stats = recorder.stop()
    assert stats.state == 'error'
    assert 'deleted' in stats.last_error and str(path) in stats.last_error
    assert 'lost' in stats.last_error
    assert not path.exists()


def test_deleted_bag_directory_is_noticed_while_recording(tmp_path):
    recorder = Recorder(chunk_size=2048, flush_period=0.05)
    path = recorder.start(tmp_path, name='gone')
    record_some(recorder, 0, 10)
    wait_for(lambda: recorder.stats().written == 10)   # flushed by the period
    shutil.rmtree(path)
    i = 10
    while recorder.stats().state != 'error':            # the next flush notices
        recorder.record('/js', joint_state(i), T0 + i * DT)
        i += 1
        time.sleep(0.01)
        assert i < 2000, 'the deletion was not noticed'
    assert 'deleted' in recorder.stats().last_error
    assert recorder.stop().state == 'error'


# -- item 8: leftovers, counts, one reason -----------------------------------------------------


def test_refused_start_leaves_nothing_behind(tmp_path, monkeypatch):
    full_disk(monkeypatch)
    recorder = Recorder()
    with pytest.raises(bags.BagWriteError, match=NO_SPACE):
        recorder.start(tmp_path, name='refused')
    assert list(tmp_path.iterdir()) == []
    assert recorder.stats().state == 'error'


def test_almost_no_space_refuses_to_start(tmp_path, monkeypatch):
    monkeypatch.setattr(bag_writer, 'free_bytes', lambda path: 4096)
    recorder = Recorder()
    with pytest.raises(bags.BagWriteError, match='only 4096 bytes free') as caught:
        recorder.start(tmp_path, name='tiny')
    assert caught.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []


def test_a_bag_with_no_message_on_disk_is_removed_not_left_unusable(tmp_path, monkeypatch):
    # Room for the file header only: the first chunk and the close both fail.
    full_disk(monkeypatch, after=2)
    recorder = Recorder(chunk_size=2048)
    path = recorder.start(tmp_path, name='header_only')
    for i in range(1000):
        recorder.record('/js', joint_state(i), T0 + i * DT)
        if recorder.stats().state == 'error':
            break
    wait_for(lambda: recorder.stats().state == 'error')
    stats = recorder.stop()
    assert stats.state == 'error' and stats.written == 0
    assert 'removed' in stats.last_error and stats.last_error.count(NO_SPACE) == 1
    assert not path.exists()


def test_written_counts_only_messages_in_complete_chunks(tmp_path, monkeypatch):
    recorder = Recorder(chunk_size=64 * 1024, flush_period=3600.0)
    path = recorder.start(tmp_path, name='counts')
    record_some(recorder, 0, 10)           # far less than a chunk: all in the open chunk
    stats = recorder.stats()
    assert stats.written == 0 and stats.buffered == 10
    full_disk(monkeypatch, after=3)
    i = 10
    while recorder.stats().state != 'error' and i < 20_000:
        recorder.record('/js', joint_state(i), T0 + i * DT)
        i += 1
    wait_for(lambda: recorder.stats().state == 'error')
    stats = recorder.stop()
    assert stats.written > 0 and stats.last_error.count(NO_SPACE) == 1
    monkeypatch.undo()
    assert bags.salvage(path).messages == stats.written


# -- item 9: bag names never clash -------------------------------------------------------------


def test_a_name_taken_at_the_last_moment_gets_a_suffix(tmp_path):
    taken = []

    def rival_first(path, **options):
        if not taken:                        # another process wins the race for this name
            taken.append(bags.BagWriter(path))
        return bags.BagWriter(path, **options)

    recorder = Recorder(writer_factory=rival_first)
    path = recorder.start(tmp_path, name='race')
    assert path == tmp_path / 'race_1'
    recorder.stop()
    taken[0].close()
    assert (path / 'metadata.yaml').exists()


def test_concurrent_starts_in_one_directory_never_collide(tmp_path):
    results, errors = [], []
    barrier = threading.Barrier(8)

    def start():
        recorder = Recorder(name_prefix='/crane5/crane_absorber')
        barrier.wait()
        try:
            results.append(recorder.start(tmp_path))
        except bags.BagError as exc:
            errors.append(exc)
        finally:
            recorder.stop()

    threads = [threading.Thread(target=start) for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == [] and len(set(results)) == 8
    for path in results:
        assert re.fullmatch(r'crane5_crane_absorber_\d{8}_\d{6}(_\d+)?', Path(path).name)
