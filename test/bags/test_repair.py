"""Tests of the crash bound of the writer and of salvage (bags.repair and the salvage tool)."""

import shutil

from bag_messages import DT, expected_messages, joint_state, metadata_of, T0, write_sample
from crane_absorber import bags
from crane_absorber.bags.records import MCAP_MAGIC
from crane_absorber.tools import salvage as salvage_tool
import pytest

rclpy_serialization = pytest.importorskip('rclpy.serialization')
from sensor_msgs.msg import JointState  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402,I100


# -- crash bound and salvage -----------------------------------------------------------------


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def snapshot_unfinished(writer, target_dir):
    """Copy what a writer has on disk now, as a killed recorder would leave it."""
    target_dir.mkdir()
    shutil.copyfile(writer.mcap_path, target_dir / writer.mcap_path.name)
    return target_dir


def test_flush_period_bounds_the_loss(tmp_path):
    clock = FakeClock()
    writer = bags.BagWriter(tmp_path / 'live', clock=clock, flush_period=1.0,
                            chunk_size=1 << 20)
    writer.add_topic('/f', Float64)
    for i in range(50):
        writer.write('/f', Float64(data=float(i)), T0 + i * DT)
    # Nothing flushed yet: a crash now loses everything that is in the open chunk.
    with pytest.raises(bags.CorruptBagError, match='nothing can be recovered'):
        bags.salvage(snapshot_unfinished(writer, tmp_path / 'early'))
    clock.now = 1.0  # one flush period later the next write closes the chunk
    writer.write('/f', Float64(data=50.0), T0 + 50 * DT)
    for i in range(51, 60):
        writer.write('/f', Float64(data=float(i)), T0 + i * DT)
    killed = snapshot_unfinished(writer, tmp_path / 'killed')
    report = bags.salvage(killed)
    assert report.messages == 51
    with bags.open_bag(killed, require_metadata=True) as reader:
        assert [m.message.data for m in reader.messages()] == [float(i) for i in range(51)]
    # flush_if_due flushes when idle, too.
    assert writer.flush_if_due() is False
    clock.now = 2.5
    assert writer.flush_if_due() is True
    writer.close()


def test_chunk_size_bounds_the_loss(tmp_path):
    chunk_size = 4096
    writer = bags.BagWriter(tmp_path / 'live', chunk_size=chunk_size, flush_period=3600.0)
    writer.add_topic('/js', JointState)
    sizes = []
    for i in range(400):
        msg = joint_state(i)
        sizes.append(len(rclpy_serialization.serialize_message(msg)))
        writer.write('/js', msg, T0 + i * DT)
    killed = snapshot_unfinished(writer, tmp_path / 'killed')
    writer.close()
    report = bags.salvage(killed)
    lost = sizes[report.messages:]
    record_overhead = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, times
    assert 0 < report.messages < 400
    assert sum(s + record_overhead for s in lost) <= chunk_size + max(sizes) + record_overhead


def test_salvage_of_every_truncation_recovers_the_complete_chunks(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=120, chunk_size=2048)
    data = (path / 'run_0.mcap').read_bytes()
    from mcap.reader import make_reader
    with open(path / 'run_0.mcap', 'rb') as stream:
        chunk_indexes = make_reader(stream).get_summary().chunk_indexes
    expected = expected_messages(120)
    for cut in range(len(data) // 5, len(data) - 100, len(data) // 7):
        target = tmp_path / f'cut_{cut}'
        target.mkdir()
        (target / 'run_0.mcap').write_bytes(data[:cut])
        report = bags.salvage(target)
        assert report.action == 'rewritten'
        assert (target / 'run_0.mcap.corrupt').read_bytes() == data[:cut]
        complete = [c for c in chunk_indexes
                    if c.chunk_start_offset + c.chunk_length <= cut]
        with bags.open_bag(target, require_metadata=True) as reader:
            got = list(reader.messages())
            assert reader.message_count == len(got) == metadata_of(target)['message_count']
        assert len(got) >= sum(1 for _ in complete) and len(got) > 0
        # What comes back is exactly a prefix of what was written.
        for message, (topic, log_time, original) in zip(got, expected):
            assert (message.topic, message.log_time_ns) == (topic, log_time)
            assert message.message == original
        last_complete = max(c.message_end_time for c in complete) if complete else None
        if last_complete is not None:
            assert got[-1].log_time_ns >= last_complete


def test_salvage_completes_metadata_only_and_leaves_finished_bags(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=10)
    original = metadata_of(path)
    report = bags.salvage(path)
    assert report.action == 'already-complete'
    (path / 'metadata.yaml').unlink()
    report = bags.salvage(path)
    assert report.action == 'metadata-written'
    rebuilt = metadata_of(path)
    for key in ('message_count', 'starting_time', 'duration', 'relative_file_paths'):
        assert rebuilt[key] == original[key]
    assert rebuilt['topics_with_message_count'] == original['topics_with_message_count']


def test_salvage_refuses_unrecoverable_and_keeps_original(tmp_path):
    target = tmp_path / 'bad'
    target.mkdir()
    header_only = MCAP_MAGIC + b'\x01' + (5).to_bytes(8, 'little') + b'\x00' * 5
    (target / 'bad_0.mcap').write_bytes(header_only)
    with pytest.raises(bags.CorruptBagError, match='nothing can be recovered'):
        bags.salvage(target)
    assert (target / 'bad_0.mcap').read_bytes() == header_only


def test_salvage_tool_reports_and_fails_cleanly(tmp_path, capsys):
    path = write_sample(tmp_path / 'run', ticks=30, chunk_size=2048)
    data = (path / 'run_0.mcap').read_bytes()
    (path / 'run_0.mcap').write_bytes(data[:len(data) * 2 // 3])
    (path / 'metadata.yaml').unlink()
    assert salvage_tool.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert 'recovered' in out and '.corrupt' in out
    assert salvage_tool.main([str(tmp_path / 'missing')]) == 1
    captured = capsys.readouterr()
    assert captured.err.startswith('ERROR: ') and 'Traceback' not in captured.err


def test_salvage_always_says_why_the_scan_stopped(tmp_path, capsys):
    path = write_sample(tmp_path / 'run', ticks=120, chunk_size=2048)
    data = (path / 'run_0.mcap').read_bytes()
    for cut in range(len(data) // 5, len(data) - 100, len(data) // 11):
        target = tmp_path / f'cut_{cut}'
        target.mkdir()
        (target / 'run_0.mcap').write_bytes(data[:cut])
        note = bags.salvage(target).note
        assert not note.rstrip().endswith(':'), note
        assert note == 'read to the end of the data section' or \
            len(note.split(': ', 1)[1].strip()) > 5, note
    assert salvage_tool.command([str(tmp_path / 'missing')]) == 1
    cut = tmp_path / 'tool'
    cut.mkdir()
    (cut / 'run_0.mcap').write_bytes(data[:len(data) // 2])
    assert salvage_tool.command([str(cut)]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    assert ': )' not in line and 'stopped at byte' in line, line
