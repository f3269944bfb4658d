"""Tests of the bag reader (crane_absorber.bags.reader): damaged input gives typed errors."""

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
