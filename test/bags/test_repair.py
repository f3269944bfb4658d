"""Tests of the crash bound of the writer and of salvage (bags.repair and the salvage tool)."""

import shutil

from bag_messages import DT, expected_messages, joint_state, metadata_of, T0, write_sample
from crane_absorber import bags
from crane_absorber.bags.records import MCAP_MAGIC
from crane_absorber.tools import salvage as salvage_tool
from mcap.reader import make_reader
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


# -- salvage of finished files with damaged chunks -------------------------------------------


def chunk_indexes_and_messages(mcap_file):
    """
    Return the chunk indexes in file order and, per chunk, its ``(topic, log time)`` keys.

    Read with the mcap library alone (not this package's chunk reader).
    """
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk
    with open(mcap_file, 'rb') as stream:
        summary = make_reader(stream).get_summary()
        ordered = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        keys = []
        for index in ordered:
            stream.seek(index.chunk_start_offset + 1 + 8)
            chunk = Chunk.read(ReadDataStream(stream))
            keys.append({(summary.channels[r.channel_id].topic, r.log_time)
                         for r in breakup_chunk(chunk, validate_crc=True)
                         if isinstance(r, Message)})
    return ordered, keys


def damage(mcap_file, index, how):
    """Zero 64 bytes in the middle of a chunk ('zero') or flip one of its bytes ('flip')."""
    data = bytearray(mcap_file.read_bytes())
    middle = index.chunk_start_offset + index.chunk_length // 2
    if how == 'zero':
        data[middle:middle + 64] = bytes(64)
    else:
        data[middle] ^= 0x10
    mcap_file.write_bytes(bytes(data))
    return bytes(data)


def raw_messages(path):
    with bags.open_bag(path) as reader:
        return [(m.topic, m.log_time_ns, m.message) for m in reader.messages(raw=True)]


@pytest.mark.parametrize('compression, how, reason', [
    # Zeroed zstd data mostly fails to decompress; a stretch inside a raw block decompresses
    # to other bytes, which the CRC then catches (seen in one run of a fresh clone).
    ('zstd', 'zero', ('its zstd data does not decompress', 'its records fail their CRC check')),
    ('none', 'flip', ('its records fail their CRC check',)),
])
def test_salvage_of_a_finished_bag_recovers_every_readable_chunk(tmp_path, compression, how,
                                                                 reason):
    from mcap.reader import make_reader as mcap_reader
    from rosbags.highlevel import AnyReader
    path = write_sample(tmp_path / 'run', ticks=100, chunk_size=2048, compression=compression)
    mcap_file = path / 'run_0.mcap'
    custom = {'note': 'kept'}
    information = metadata_of(path)
    information['custom_data'] = custom
    bags.write_metadata(path, information)
    intact = raw_messages(path)
    ordered, keys = chunk_indexes_and_messages(mcap_file)
    assert len(ordered) >= 4
    hit = ordered[2]
    damaged = damage(mcap_file, hit, how)
    expected = [m for m in intact if (m[0], m[1]) not in keys[2]]
    assert len(expected) == len(intact) - len(keys[2]) and keys[2]

    report = bags.salvage(path)
    assert report.action == 'recovered'
    assert (report.chunks, report.skipped_chunks) == (len(ordered) - 1, 1)
    (chunk,) = report.damaged
    assert (chunk.number, chunk.total, chunk.offset) == (3, len(ordered), hit.chunk_start_offset)
    assert (chunk.start_ns, chunk.end_ns) == (hit.message_start_time, hit.message_end_time)
    assert chunk.messages == len(keys[2])
    assert chunk.reason.startswith(reason)
    assert report.messages == len(expected) == sum(report.topics.values())
    assert report.original_path == path / 'run_0.mcap.corrupt'
    assert report.original_path.read_bytes() == damaged  # the original, kept as it was
    assert not (path / 'run_0.mcap.lock').exists()

    assert raw_messages(path) == expected  # every other message, exactly
    rebuilt = metadata_of(path)
    assert rebuilt['message_count'] == len(expected)
    assert rebuilt['custom_data'] == custom
    with bags.open_bag(path, require_metadata=True) as reader:
        assert reader.warnings == []  # the fresh metadata.yaml matches the file
    with AnyReader([path]) as reader:
        assert [(c.topic, t, bytes(d)) for c, t, d in reader.messages()] == expected
    with open(mcap_file, 'rb') as stream:
        assert [(c.topic, m.log_time, m.data) for _, c, m in
                mcap_reader(stream, validate_crcs=True).iter_messages()] == expected
    # The recovered bag is finished and undamaged: a second salvage leaves it alone.
    again = bags.salvage(path)
    assert again.action == 'already-complete' and again.messages == len(expected)
    rewritten, _ = chunk_indexes_and_messages(mcap_file)
    assert f'its {len(rewritten)} chunk(s) decompress' in again.note


def test_salvage_leaves_an_undamaged_finished_bag_and_the_committed_sample(tmp_path):
    from pathlib import Path
    sample = Path(__file__).resolve().parents[2] / 'bags' / 'sample'
    copy = tmp_path / 'sample'
    shutil.copytree(sample, copy)
    before = {p.name: p.read_bytes() for p in copy.iterdir()}
    report = bags.salvage(copy)
    assert report.action == 'already-complete' and report.skipped_chunks == 0
    assert {p.name: p.read_bytes() for p in copy.iterdir()} == before


def test_salvage_of_a_finished_bag_whose_every_chunk_is_damaged_changes_nothing(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=30, chunk_size=2048)
    mcap_file = path / 'run_0.mcap'
    ordered, _ = chunk_indexes_and_messages(mcap_file)
    for index in ordered:
        damaged = damage(mcap_file, index, 'zero')
    with pytest.raises(bags.CorruptBagError, match='nothing can be recovered'):
        bags.salvage(path)
    assert mcap_file.read_bytes() == damaged
    assert not (path / 'run_0.mcap.corrupt').exists()


def test_salvage_tool_reports_the_recovered_chunks(tmp_path, capsys):
    path = write_sample(tmp_path / 'run', ticks=100, chunk_size=2048)
    mcap_file = path / 'run_0.mcap'
    ordered, keys = chunk_indexes_and_messages(mcap_file)
    damage(mcap_file, ordered[1], 'zero')
    damage(mcap_file, ordered[3], 'zero')
    total = len(expected_messages(100))
    assert salvage_tool.main([str(path)]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    recovered = total - len(keys[1]) - len(keys[3])
    assert line.startswith(f'{mcap_file}: damaged; recovered {recovered} messages from '
                           f'{len(ordered) - 2} readable chunks (skipped 2 damaged chunk(s) '
                           f'of {len(ordered)}: chunk 2 of {len(ordered)} at byte '
                           f'{ordered[1].chunk_start_offset} (log time '), line
    assert f'chunk 4 of {len(ordered)} at byte {ordered[3].chunk_start_offset}' in line
    assert f', {len(keys[3])} messages): its zstd data does not decompress' in line
    assert line.endswith(f'; damaged original kept as {mcap_file}.corrupt'), line
    assert salvage_tool.main([str(path)]) == 0
    assert 'already-complete' in capsys.readouterr().out


def test_salvage_of_a_finished_bag_with_a_damaged_summary_reads_its_records(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=60, chunk_size=2048)
    mcap_file = path / 'run_0.mcap'
    intact = raw_messages(path)
    data = bytearray(mcap_file.read_bytes())
    footer = data[-8 - 29:-8]  # opcode, length, summary start, summary offset start, CRC
    summary_start = int.from_bytes(footer[9:17], 'little')
    data[summary_start + 40] ^= 0x01  # inside the summary's first schema record
    mcap_file.write_bytes(bytes(data))
    report = bags.salvage(path)
    assert report.action == 'rewritten'
    assert report.note.startswith('the summary of the finished file is unreadable (it fails its '
                                  'CRC check), so its records were read one by one; read to '
                                  'the end of the data section'), report.note
    assert raw_messages(path) == intact
    assert (path / 'run_0.mcap.corrupt').read_bytes() == bytes(data)
