"""Tests of the bag reader (crane_absorber.bags.reader): damaged input gives typed errors."""

from pathlib import Path

from bag_messages import expected_messages, T0, write_sample
from crane_absorber import bags
from mcap.reader import make_reader
import pytest
import yaml

pytest.importorskip('rclpy.serialization')
from sensor_msgs.msg import JointState  # noqa: E402,I100


# -- damaged input gives typed errors --------------------------------------------------------


def test_missing_and_foreign_paths(tmp_path):
    with pytest.raises(bags.BagNotFoundError):
        bags.open_bag(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(bags.BagNotFoundError, match='neither'):
        bags.open_bag(tmp_path / 'empty')
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'this is not an mcap file at all' * 10)
    with pytest.raises(bags.CorruptBagError, match='bad magic'):
        bags.open_bag(junk)
    (tmp_path / 'tiny.mcap').write_bytes(b'\x89MC')
    with pytest.raises(bags.CorruptBagError):
        bags.open_bag(tmp_path / 'tiny.mcap')


def test_truncated_file_is_unfinished_with_a_remedy(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=200, chunk_size=4096)
    data = (path / 'run_0.mcap').read_bytes()
    (path / 'run_0.mcap').write_bytes(data[:len(data) // 2])
    (path / 'metadata.yaml').unlink()
    with pytest.raises(bags.UnfinishedBagError, match='salvage'):
        bags.open_bag(path)
    with pytest.raises(bags.UnfinishedBagError, match='no metadata.yaml'):
        bags.open_bag(path / 'run_0.mcap')


def test_missing_metadata_is_typed_when_required(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=5)
    (path / 'metadata.yaml').unlink()
    with pytest.raises(bags.MissingMetadataError, match='metadata.yaml'):
        bags.open_bag(path, require_metadata=True)
    with bags.open_bag(path) as reader:  # the finished MCAP alone is readable
        assert reader.message_count == len(expected_messages(5))
        assert reader.metadata is None


def test_corrupt_metadata(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=5)
    (path / 'metadata.yaml').write_text('rosbag2_bagfile_information: [unclosed')
    with pytest.raises(bags.CorruptMetadataError, match='cannot parse'):
        bags.open_bag(path)
    (path / 'metadata.yaml').write_text('something_else: 1\n')
    with pytest.raises(bags.CorruptMetadataError, match='rosbag2_bagfile_information'):
        bags.open_bag(path)
    (path / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'version': 9, 'storage_identifier': 'sqlite3', 'relative_file_paths': ['x.db3']}}))
    with pytest.raises(bags.UnsupportedBagError, match='sqlite3'):
        bags.open_bag(path)
    (path / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'version': 9, 'storage_identifier': 'mcap', 'relative_file_paths': ['gone.mcap']}}))
    with pytest.raises(bags.CorruptMetadataError, match='gone.mcap'):
        bags.open_bag(path)


@pytest.mark.parametrize('compression', ['zstd', 'none'])
def test_damaged_chunk_bytes_raise_corrupt_bag_error(tmp_path, compression):
    path = write_sample(tmp_path / 'run', ticks=100, chunk_size=2048, compression=compression)
    mcap_file = path / 'run_0.mcap'
    data = bytearray(mcap_file.read_bytes())
    # Inside the records of the second chunk (the file's layout moves from run to run: the
    # serialiser's alignment padding holds leftovers, so the compressed sizes differ, and a
    # fixed offset once fell outside every chunk).
    with open(mcap_file, 'rb') as stream:
        chunks = sorted(make_reader(stream).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 3
    chunk = chunks[1]
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle:middle + 64] = bytes(64)
    mcap_file.write_bytes(bytes(data))
    with pytest.raises(bags.CorruptBagError):
        with bags.open_bag(path) as reader:
            for _ in reader.messages():
                pass


def test_reader_messages_filters_topics(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=10)
    with bags.open_bag(path) as reader:
        raw = list(reader.messages(topics=['/crane/payload/swing_amplitude'], raw=True))
        with pytest.raises(bags.TopicError, match='/nope'):
            list(reader.messages(topics=['/nope']))
    assert len(raw) == 10
    assert all(isinstance(m.message, bytes) for m in raw)


def test_undeserialisable_payload_is_corrupt_bag_error(tmp_path):
    with bags.BagWriter(tmp_path / 'cdr') as writer:
        writer.add_topic('/js', JointState)
        writer.write('/js', b'\x00\x01\x00\x00' + b'\xff' * 12, T0)
    with bags.open_bag(tmp_path / 'cdr') as reader:
        assert len(list(reader.messages(raw=True))) == 1
        with pytest.raises(bags.CorruptBagError, match='does not deserialise'):
            list(reader.messages())


def test_random_damage_gives_only_typed_errors(tmp_path):
    import random
    path = write_sample(tmp_path / 'src', ticks=40, chunk_size=2048)
    data = (path / 'src_0.mcap').read_bytes()
    generator = random.Random(7)
    outcomes = set()
    for trial in range(40):
        damaged = bytearray(data)
        start = generator.randrange(len(damaged))
        for k in range(start, min(len(damaged), start + generator.choice([1, 8, 64]))):
            damaged[k] = generator.randrange(256)
        target = tmp_path / f'd{trial}'
        target.mkdir()
        (target / 'd.mcap').write_bytes(bytes(damaged[:generator.randrange(9, len(data))]
                                              if trial % 2 else damaged))
        for action in ('read', 'salvage'):
            try:
                if action == 'read':
                    with bags.open_bag(target) as reader:
                        for _ in reader.messages():
                            pass
                else:
                    bags.salvage(target)
                outcomes.add('ok')
            except bags.BagError:
                outcomes.add('typed error')
    assert 'typed error' in outcomes  # the damage was noticed at least sometimes


def zero_second_chunk(path):
    """Zero 64 bytes inside the second chunk of the bag's file; return its chunk index."""
    mcap_file = next(Path(path).glob('*.mcap'))
    with open(mcap_file, 'rb') as stream:
        chunks = sorted(make_reader(stream).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    data = bytearray(mcap_file.read_bytes())
    middle = chunks[1].chunk_start_offset + chunks[1].chunk_length // 2
    data[middle:middle + 64] = bytes(64)
    mcap_file.write_bytes(bytes(data))
    return chunks[1], len(chunks)


def test_a_damaged_chunk_is_named_or_skipped_with_a_warning(tmp_path):
    from crane_absorber.bags.fast_reader import read_topics
    path = write_sample(tmp_path / 'run', ticks=100, chunk_size=2048)
    with bags.open_bag(path) as reader:
        intact = [(m.topic, m.log_time_ns) for m in reader.messages(raw=True)]
    chunk, total = zero_second_chunk(path)
    inside = [m for m in intact if chunk.message_start_time <= m[1] <= chunk.message_end_time]
    named = f'chunk 2 of {total} at byte {chunk.chunk_start_offset} (log time '
    with bags.open_bag(path) as reader:
        with pytest.raises(bags.CorruptBagError, match='salvage') as raised:
            list(reader.messages(raw=True))
        assert named in str(raised.value)
        with pytest.raises(bags.CorruptBagError) as raised:
            read_topics(reader, ['/crane/joint_states'])
        assert named in str(raised.value)
    with bags.open_bag(path, skip_damaged=True) as reader:
        assert reader.warnings == []  # nothing read yet
        got = [(m.topic, m.log_time_ns) for m in reader.messages(raw=True)]
        joints = read_topics(reader, ['/crane/joint_states'])['/crane/joint_states']
        (warning,) = reader.warnings
        (skipped,) = reader.skipped_chunks
    # The chunk's messages are missing, every other message is there.
    assert set(intact) - set(got) <= set(inside) and len(got) == len(intact) - skipped.messages
    assert got == [m for m in intact if m in set(got)]
    assert len(joints) == sum(1 for m in got if m[0] == '/crane/joint_states') < 100
    assert isinstance(warning, bags.BagWarning)
    assert named in warning and f', {skipped.messages} messages)' in warning
    assert 'salvage' in warning


def test_analyze_reads_around_a_damaged_chunk_and_names_it(tmp_path, capsys):
    import json
    import shutil
    from crane_absorber.tools import analyze
    sample = Path(__file__).resolve().parents[2] / 'bags' / 'sample'
    shutil.copytree(sample, tmp_path / 'sample')
    chunk, total = zero_second_chunk(tmp_path / 'sample')
    assert analyze.main([str(tmp_path / 'sample'), '--json', str(tmp_path / 'a.json')]) == 0
    captured = capsys.readouterr()
    named = f'skipped chunk 2 of {total} at byte {chunk.chunk_start_offset} (log time '
    warnings = [line for line in captured.err.splitlines() if line.startswith('WARNING: ')]
    assert len(warnings) == 1 and named in warnings[0], captured.err
    assert 'does not decompress' in warnings[0]
    notes = json.loads((tmp_path / 'a.json').read_text())['notes']
    assert any(named in note for note in notes)
    assert 'Traceback' not in captured.err


def test_a_damaged_message_index_is_read_around(tmp_path):
    from crane_absorber.bags.fast_reader import read_topics
    path = write_sample(tmp_path / 'run', ticks=100, chunk_size=2048)
    topic = '/crane/joint_states'
    with bags.open_bag(path) as reader:
        intact = read_topics(reader, [topic])[topic]
        channel = next(c for c, ch in reader.summary.channels.items() if ch.topic == topic)
        index = sorted(reader.summary.chunk_indexes, key=lambda c: c.chunk_start_offset)[1]
    mcap_file = path / 'run_0.mcap'
    data = bytearray(mcap_file.read_bytes())
    offset = index.message_index_offsets[channel]
    data[offset:offset + 15] = bytes(15)  # the record's opcode, length, channel and size
    mcap_file.write_bytes(bytes(data))
    with bags.open_bag(path) as reader:
        got = read_topics(reader, [topic])[topic]
        assert reader.warnings == []
    assert got.log_time.tolist() == intact.log_time.tolist() and got.items == intact.items
