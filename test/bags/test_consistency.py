"""
Tests of the cross-check of ``metadata.yaml`` against the MCAP file (counts, topics, times).

A ``metadata.yaml`` edited after the fact (as a salvage of a live recording once left one,
claiming far more messages than its file held) is reported by the reader, by ``analyze``
(table note, JSON ``notes``, ``WARNING:`` on stderr) and by ``replay`` (``WARNING:`` line).
Replay runs over real DDS on localhost, ROS domain 46 (shifted, see ``domains``).
"""

import io
import json
import shutil

from crane_absorber import bags
from crane_absorber.bags.metadata import load_yaml, write_metadata
import domains
import pytest

pytest.importorskip('rclpy.serialization')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
import synthetic_bag as syn  # noqa: E402,I100

JOINTS = '/crane/joint_states'


@pytest.fixture(scope='module')
def honest_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('consistency') / 'run'
    syn.write_bag(path, namespace='/crane', duration=4.0)
    return path


def doctored(honest_bag, target, edit):
    """Copy the bag and apply ``edit`` to its ``rosbag2_bagfile_information``."""
    shutil.copytree(honest_bag, target)
    information = load_yaml((target / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    edit(information)
    write_metadata(target, information)
    return target


def counts_of(path):
    with bags.open_bag(path) as reader:
        return reader.message_count, {n: t.message_count for n, t in reader.topics.items()}


def run(main, *args, **options):
    out, err = io.StringIO(), io.StringIO()
    status = main.command(*args, out=out, err=err, **options)
    return status, out.getvalue(), err.getvalue()


def test_an_honest_bag_has_no_warning(honest_bag):
    with bags.open_bag(honest_bag) as reader:
        assert reader.warnings == []
    status, out, err = run(analyze_tool, str(honest_bag))
    assert status == 0 and 'WARNING' not in err and 'does not match' not in out


def test_analyze_reports_edited_counts_in_the_table_json_and_stderr(honest_bag, tmp_path):
    total, per_topic = counts_of(honest_bag)

    def edit(information):
        information['message_count'] = 414_577
        for item in information['topics_with_message_count']:
            if item['topic_metadata']['name'] == JOINTS:
                item['message_count'] += 1000

    bag = doctored(honest_bag, tmp_path / 'edited', edit)
    expected = (f'{bag / "metadata.yaml"} does not match run_0.mcap: it lists 414577 '
                f'messages, the file holds {total}; by topic (listed/in the file): '
                f'{JOINTS} {per_topic[JOINTS] + 1000}/{per_topic[JOINTS]}')
    status, out, err = run(analyze_tool, str(bag))
    assert status == 0, err
    assert f'Note: {expected}' in out.splitlines()
    assert f'WARNING: {expected}' in err.splitlines()
    status, out, err = run(analyze_tool, str(bag), json_path='-')
    assert status == 0, err
    assert expected in json.loads(out)['notes']
    assert f'WARNING: {expected}' in err.splitlines()


def test_unlisted_topics_and_shifted_times_are_reported(honest_bag, tmp_path):
    with bags.open_bag(honest_bag) as reader:
        start, end = reader.start_time_ns, reader.end_time_ns
    total, per_topic = counts_of(honest_bag)

    def edit(information):
        entries = information['topics_with_message_count']
        dropped = next(i for i in entries if i['topic_metadata']['name'] == JOINTS)
        entries.remove(dropped)
        information['message_count'] -= dropped['message_count']
        information['starting_time']['nanoseconds_since_epoch'] += 5_000_000_000

    bag = doctored(honest_bag, tmp_path / 'shifted', edit)
    with bags.open_bag(bag) as reader:
        warnings = list(reader.warnings)
    assert len(warnings) == 3, warnings
    assert all(isinstance(w, bags.BagWarning) for w in warnings)
    assert warnings[0].endswith(f'it does not list the recorded topic(s) {JOINTS}')
    assert warnings[1].endswith(f'it lists {total - per_topic[JOINTS]} messages, the file '
                                f'holds {total}')  # the listed topics agree
    assert warnings[2].endswith(f'it gives starting time {start + 5_000_000_000} ns and '
                                f'duration {(end - start) / 1e9:.9g} s, the messages in the '
                                f'file start at {start} ns and span {(end - start) / 1e9:.9g} s')


@pytest.mark.dds
def test_replay_warns_of_edited_counts(honest_bag, tmp_path, monkeypatch):
    from crane_absorber.tools import replay as replay_tool
    total, _ = counts_of(honest_bag)

    def edit(information):
        information['message_count'] = total + 7

    bag = doctored(honest_bag, tmp_path / 'replayed', edit)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domains.shifted(46)))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    status, out, err = run(replay_tool, str(bag), rate=100.0, wait_for_acks=0.0)
    assert status == 0, err
    assert (f'WARNING: {bag / "metadata.yaml"} does not match run_0.mcap: it lists '
            f'{total + 7} messages, the file holds {total}') in err.splitlines()
    assert f'done: published {total} messages' in out, out
