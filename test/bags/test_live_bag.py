"""
Tests of a bag whose recorder is alive, then killed: the writer's lock, salvage and analyze.

A child process records through :class:`~crane_absorber.bags.recorder.Recorder` (as the node
does) and keeps recording until it is killed with SIGKILL.  While it lives, ``salvage``
refuses the bag and changes nothing, ``analyze`` reads what is on disk and says that the bag
is still being recorded; after the kill, ``salvage`` takes the lock, finishes the bag and
removes the lock file.
"""

import io
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import textwrap

from crane_absorber import bags
from crane_absorber.bags import lock as bag_lock
import pytest

pytest.importorskip('rclpy.serialization')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
from crane_absorber.tools import salvage as salvage_tool  # noqa: E402,I100

REPO = Path(__file__).resolve().parents[2]

RECORDING = textwrap.dedent("""
    import sys
    import time

    from sensor_msgs.msg import JointState

    from crane_absorber.bags.recorder import Recorder

    T0 = 1_700_000_000_000_000_000
    DT = 10_000_000

    recorder = Recorder(flush_period=0.05)
    recorder.add_topic('/crane/joint_states', 'sensor_msgs/msg/JointState')
    recorder.start(sys.argv[1], name='live')
    tick = 0
    told = False
    while True:
        msg = JointState(name=['payload_swing', 'absorber_swing', 'hoist'],
                         position=[0.01 * (tick % 50), -0.01 * (tick % 50), 10.0])
        recorder.record('/crane/joint_states', msg, T0 + tick * DT)
        tick += 1
        if not told and recorder.stats().written >= 100:
            print('on disk', flush=True)
            told = True
        time.sleep(0.002)
""")


def run(main, *args, **options):
    out, err = io.StringIO(), io.StringIO()
    status = main.command(*args, out=out, err=err, **options)
    return status, out.getvalue(), err.getvalue()


@pytest.fixture
def recording(tmp_path):
    """Start the recording child; yield (process, bag directory); kill it at the end."""
    script = tmp_path / 'recording.py'
    script.write_text(RECORDING)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(REPO)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
    child = subprocess.Popen([sys.executable, str(script), str(tmp_path / 'bags')],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=env)
    try:
        line = child.stdout.readline()
        assert line.strip() == 'on disk', child.stderr.read() if child.poll() else line
        yield child, tmp_path / 'bags' / 'live'
    finally:
        if child.poll() is None:
            child.send_signal(signal.SIGKILL)
        child.communicate(timeout=30)


def listing(directory):
    """Return the names and inode numbers (not the sizes: the recorder still appends)."""
    return sorted((p.name, p.stat().st_ino) for p in directory.iterdir())


def test_salvage_refuses_a_live_recording_and_finishes_it_after_kill_9(recording):
    child, bag = recording
    mcap_file = bag / 'live_0.mcap'
    lock_file = bag / 'live_0.mcap.lock'
    assert sorted(p.name for p in bag.iterdir()) == ['live_0.mcap', 'live_0.mcap.lock']
    assert bag_lock.holder(mcap_file) == f'process {child.pid} (recording)'
    before = listing(bag)

    status, out, err = run(salvage_tool, [str(bag)])
    assert status == 1 and out == ''
    assert err.startswith('ERROR: ') and err.count('\n') == 1, err
    assert str(bag) in err and f'process {child.pid} (recording)' in err, err
    assert 'nothing was changed' in err
    assert listing(bag) == before          # no .corrupt, no metadata.yaml, same file
    with pytest.raises(bags.BagInUseError):
        bags.salvage(mcap_file)            # the bare file too

    # analyze reads the complete chunks so far and says the bag is still being recorded.
    status, out, err = run(analyze_tool, str(bag), json_path='-')
    assert status == 0, err
    notes = json.loads(out)['notes']
    live = [n for n in notes if 'still being recorded' in n]
    assert len(live) == 1 and f'process {child.pid} (recording)' in live[0], notes
    assert f'WARNING: {live[0]}' in err.splitlines()
    assert json.loads(out)['bodies'][0]['samples'] >= 100

    child.send_signal(signal.SIGKILL)
    child.communicate(timeout=30)
    assert child.returncode == -signal.SIGKILL
    assert lock_file.exists()              # left behind by the kill, but nobody holds it
    assert bag_lock.holder(mcap_file) is None
    with pytest.raises(bags.UnfinishedBagError, match='salvage'):
        bags.open_bag(bag)

    status, out, err = run(salvage_tool, [str(bag)])
    assert status == 0, err
    assert 'recovered' in out
    assert sorted(p.name for p in bag.iterdir()) == [
        'live_0.mcap', 'live_0.mcap.corrupt', 'metadata.yaml']
    with bags.open_bag(bag, require_metadata=True) as reader:
        assert reader.warnings == [] and reader.recording is None
        count = reader.message_count
        assert count >= 100
    status, out, err = run(analyze_tool, str(bag), json_path='-')
    assert status == 0 and 'WARNING' not in err, err
    assert not [n for n in json.loads(out)['notes'] if 'recorded' in n]
    rosbags = pytest.importorskip('rosbags.highlevel')
    with rosbags.AnyReader([bag]) as reader:
        assert reader.message_count == count


def test_a_clean_close_removes_the_lock_and_a_second_salvage_waits_for_none(tmp_path):
    from sensor_msgs.msg import JointState
    path = tmp_path / 'closed'
    with bags.BagWriter(path) as writer:
        assert (path / 'closed_0.mcap.lock').is_file()
        writer.add_topic('/joint_states', JointState)
        writer.write('/joint_states', JointState(name=['payload_swing'], position=[0.1]), 1)
    assert sorted(p.name for p in path.iterdir()) == ['closed_0.mcap', 'metadata.yaml']
    # A lock held by this process (another open file description) is refused as well.
    held = bag_lock.take(path / 'closed_0.mcap', 'test')
    try:
        with pytest.raises(bags.BagInUseError, match=f'process {os.getpid()} \\(salvage\\)'):
            bags.salvage(path)
    finally:
        held.release()
    assert bags.salvage(path).action == 'already-complete'
    assert sorted(p.name for p in path.iterdir()) == ['closed_0.mcap', 'metadata.yaml']
    # A lock file left next to a finished bag is invisible to the readers.
    (path / 'closed_0.mcap.lock').write_text('pid 1\nrecording\n')
    with bags.open_bag(path) as reader:
        assert reader.message_count == 1 and reader.warnings == []
    rosbags = pytest.importorskip('rosbags.highlevel')
    with rosbags.AnyReader([path]) as reader:
        assert reader.message_count == 1
