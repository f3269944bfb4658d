"""Tests of the non-blocking recorder: queue, drops, write errors, crash bound under SIGKILL."""

import importlib.util
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import textwrap
import threading

from crane_absorber import bags
from crane_absorber.bags.recorder import Recorder, RecorderError
from disk_faults import full_disk, wait_for
import pytest

pytest.importorskip('rclpy.serialization')
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
T0 = 1_700_000_000_000_000_000
DT = 10_000_000
RECORD_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8  # MCAP message record: opcode, length, header

# The default telemetry of the simulator, shared by the killed child and the checks.
TELEMETRY = textwrap.dedent('''
    import sys
    import time

    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import Point, PointStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from visualization_msgs.msg import Marker, MarkerArray

    T0 = 1_700_000_000_000_000_000
    DT = 10_000_000
    FLOATS = ['payload/swing_amplitude', 'absorber/swing_amplitude',
              'baseline/swing_amplitude', 'hoist/speed']
    TOPICS = [('joint_states', 'sensor_msgs/msg/JointState'),
              ('payload/position', 'geometry_msgs/msg/PointStamped'),
              ('markers', 'visualization_msgs/msg/MarkerArray'),
              ('diagnostics', 'diagnostic_msgs/msg/DiagnosticArray')] + [
              (name, 'std_msgs/msg/Float64') for name in FLOATS]


    def telemetry(tick):
        """Messages of one 10 ms step: 100 Hz, markers 10 Hz, diagnostics 1 Hz."""
        joints = JointState(name=['payload_swing', 'absorber_swing', 'hoist'],
                            position=[0.001 * tick, -0.002 * tick, 10.0],
                            velocity=[0.1, 0.2, 0.0], effort=[0.0, 0.0, 0.0])
        joints.header.frame_id = 'suspension'
        joints.header.stamp.sec, joints.header.stamp.nanosec = divmod(T0 + tick * DT, 10**9)
        out = [('joint_states', joints)]
        out += [(name, Float64(data=tick + k / 8)) for k, name in enumerate(FLOATS)]
        position = PointStamped()
        position.header.frame_id = 'suspension'
        position.point.x, position.point.z = 0.01 * tick, -10.0
        out.append(('payload/position', position))
        if tick % 10 == 0:
            cable = Marker(ns='cable', type=Marker.LINE_STRIP,
                           points=[Point(), Point(x=0.01 * tick, z=-10.0)])
            out.append(('markers', MarkerArray(markers=[
                cable, Marker(ns='payload', type=Marker.SPHERE),
                Marker(ns='absorber', type=Marker.SPHERE)])))
        if tick % 100 == 0:
            status = DiagnosticStatus(name='crane_absorber: sim', message=f'tick {tick}',
                                      values=[KeyValue(key='rtf', value='1.00')])
            out.append(('diagnostics', DiagnosticArray(status=[status])))
        return out


    def main(parent):
        from crane_absorber.bags.recorder import Recorder
        recorder = Recorder()
        for name, type_name in TOPICS:
            recorder.add_topic(name, type_name)
        recorder.start(parent, name='killed')
        deadline = time.monotonic()
        tick = 0
        while True:
            stats = recorder.stats()  # before this tick's messages are queued
            sys.stdout.write(f'{tick} {stats.written} {stats.dropped} {stats.queued}\\n')
            sys.stdout.flush()
            for name, msg in telemetry(tick):
                recorder.record(name, msg, T0 + tick * DT)
            tick += 1
            deadline += 0.01
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)


    if __name__ == '__main__':
        main(sys.argv[1])
''')


def load_telemetry(tmp_path):
    script = tmp_path / 'telemetry_child.py'
    script.write_text(TELEMETRY)
    spec = importlib.util.spec_from_file_location('telemetry_child', script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return script, module


def read_all(path, raw=False):
    with bags.open_bag(path) as reader:
        return [(m.topic, m.log_time_ns, m.message) for m in reader.messages(raw=raw)]


# -- SIGKILL ---------------------------------------------------------------------------------


def test_sigkill_loses_at_most_the_open_chunk(tmp_path):
    script, telemetry = load_telemetry(tmp_path)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(REPO)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
    child = subprocess.Popen([sys.executable, str(script), str(tmp_path)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=env)
    trigger = None
    try:
        for line in child.stdout:
            tick, written, dropped, queued = map(int, line.split())
            # ~2 s in, at a step where the writer thread has drained the queue.
            if tick >= 200 and queued == 0:
                trigger = tick
                break
            if tick > 3000:
                break
    finally:
        child.send_signal(signal.SIGKILL)
        rest, errors = child.communicate(timeout=30)
    assert child.returncode == -signal.SIGKILL
    assert trigger is not None, errors
    lines = [list(map(int, line.split())) for line in rest.splitlines() if line.strip()]
    last_tick = lines[-1][0] if lines else trigger
    assert all(dropped == 0 for _, _, dropped, _ in lines)

    killed = tmp_path / 'killed'
    assert not (killed / 'metadata.yaml').exists()
    with pytest.raises(bags.UnfinishedBagError):
        bags.open_bag(killed)
    report = bags.salvage(killed)
    assert report.action == 'rewritten'
    got = read_all(killed)

    # Ticks after the last reported one may have been queued too: allow for them.
    sent = [(name, T0 + tick * DT, msg)
            for tick in range(last_tick + 2) for name, msg in telemetry.telemetry(tick)]
    assert 0 < len(got) <= len(sent)
    for (topic, log_time, message), (name, log_time_0, original) in zip(got, sent):
        assert (topic.lstrip('/'), log_time) == (name, log_time_0)
        assert message == original
    # Lost: the open chunk (<= chunk_size bytes + one record) and what was queued after the
    # trigger step, when the queue was empty.
    before_trigger = [m for m in sent if m[1] < T0 + trigger * DT]
    lost = before_trigger[len(got):]
    lost_bytes = sum(len(serialize_message(m[2])) + RECORD_OVERHEAD for m in lost)
    largest = max(len(serialize_message(m[2])) + RECORD_OVERHEAD for m in sent)
    assert lost_bytes <= bags.DEFAULT_CHUNK_SIZE + largest


# -- normal operation ------------------------------------------------------------------------


def test_record_stop_and_read_back(tmp_path):
    recorder = Recorder()
    assert recorder.stats().state == 'idle'
    assert recorder.record('/f', Float64(data=1.0), T0) is False  # idle: ignored
    recorder.add_topic('/f', 'std_msgs/msg/Float64', qos_profiles={'depth': 3})
    path = recorder.start(tmp_path)
    assert re.fullmatch(r'crane_absorber_\d{8}_\d{6}', path.name)
    assert recorder.stats().state == 'recording'
    with pytest.raises(RecorderError, match='already recording'):
        recorder.start(tmp_path)
    for i in range(300):
        assert recorder.record('/f', Float64(data=i / 3), T0 + i * DT)
        assert recorder.record('/js', JointState(name=['hoist'], position=[i * 1.0]),
                               T0 + i * DT)  # registered at its first record
    stats = recorder.stop()
    assert stats.state == 'idle' and stats.written == 600 and stats.dropped == 0
    assert stats.bytes == (path / f'{path.name}_0.mcap').stat().st_size
    assert recorder.stop() == stats  # idempotent
    assert recorder.record('/f', Float64(), T0) is False
    got = read_all(path)
    assert [m.data for t, _, m in got if t == '/f'] == [i / 3 for i in range(300)]
    assert [m.position[0] for t, _, m in got if t == '/js'] == [float(i) for i in range(300)]
    with bags.open_bag(path, require_metadata=True) as reader:
        topics = reader.topics
    assert topics['/js'].type == 'sensor_msgs/msg/JointState'
    assert topics['/f'].offered_qos_profiles[0]['depth'] == 3
    # A second recording gets its own bag.
    second = recorder.start(tmp_path)
    assert second != path
    recorder.record('/f', Float64(data=5.0), T0)
    recorder.stop()
    assert [m.data for _, _, m in read_all(second)] == [5.0]


def test_concurrent_producers(tmp_path):
    recorder = Recorder(queue_size=10_000)
    path = recorder.start(tmp_path, name='threads')
    accepted = {}

    def produce(k):
        accepted[k] = sum(recorder.record(f'/p{k}', Float64(data=float(i)), T0 + i * DT)
                          for i in range(400))

    threads = [threading.Thread(target=produce, args=(k,)) for k in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    stats = recorder.stop()
    assert sum(accepted.values()) == stats.written == 1600 and stats.dropped == 0
    got = read_all(path)
    for k in range(4):
        assert [m.data for t, _, m in got if t == f'/p{k}'] == [float(i) for i in range(400)]


class StalledWriter(bags.BagWriter):
    """A writer on a disk that hangs until released."""

    release = None

    def write(self, *args, **kwargs):
        StalledWriter.release.wait()
        return super().write(*args, **kwargs)


def test_record_never_blocks_and_counts_drops(tmp_path):
    StalledWriter.release = threading.Event()
    recorder = Recorder(queue_size=10, writer_factory=StalledWriter)
    path = recorder.start(tmp_path, name='stalled')
    results = []
    producer = threading.Thread(target=lambda: results.extend(
        recorder.record('/f', Float64(data=float(i)), T0 + i * DT) for i in range(500)))
    producer.start()
    producer.join(timeout=20.0)
    assert not producer.is_alive(), 'record() blocked on a stalled writer'
    accepted = sum(results)
    assert 10 <= accepted <= 11  # the queue, plus the message the writer holds
    assert recorder.stats().dropped == 500 - accepted
    StalledWriter.release.set()
    stats = recorder.stop()
    assert stats.written == accepted and stats.dropped == 500 - accepted
    assert len(read_all(path)) == accepted


def test_unwritable_directory_sets_error_state(tmp_path):
    blocker = tmp_path / 'not_a_dir'
    blocker.write_text('')
    recorder = Recorder()
    with pytest.raises(bags.BagWriteError, match='not_a_dir'):
        recorder.start(blocker)
    stats = recorder.stats()
    assert stats.state == 'error' and 'not_a_dir' in stats.last_error
    assert recorder.record('/f', Float64(), T0) is False
    recorder.start(tmp_path, name='ok')
    assert recorder.stats().state == 'recording' and recorder.stats().last_error == ''
    recorder.stop()


# -- write errors ----------------------------------------------------------------------------


def record_until_error(recorder, count=20_000):
    sent = []
    for i in range(count):
        msg = JointState(name=['payload_swing'], position=[i * 0.5])
        if recorder.record('/js', msg, T0 + i * DT):
            sent.append(msg)
        if recorder.stats().state == 'error':
            break
    wait_for(lambda: recorder.stats().state == 'error')
    return sent


def test_disk_full_stops_with_error_and_salvage_recovers(tmp_path, monkeypatch):
    recorder = Recorder(chunk_size=2048)
    path = recorder.start(tmp_path, name='full')
    full_disk(monkeypatch, after=8)
    sent = record_until_error(recorder)
    stats = recorder.stats()
    assert 'No space left on device' in stats.last_error
    assert 'salvage' in stats.last_error
    # The simulation side keeps calling: nothing blocks, everything is counted as dropped.
    dropped = stats.dropped
    assert not any(recorder.record('/js', JointState(), T0) for _ in range(1000))
    assert recorder.stats().dropped == dropped + 1000
    monkeypatch.undo()  # space is freed again
    recorder.stop()
    assert recorder.stats().last_error == stats.last_error
    report = bags.salvage(path)
    got = [m for _, _, m in read_all(path)]
    assert 0 < report.messages == len(got) <= stats.written
    assert got == sent[:len(got)]


def test_transient_write_error_closes_the_bag_properly(tmp_path, monkeypatch):
    recorder = Recorder(chunk_size=2048)
    path = recorder.start(tmp_path, name='blip')
    full_disk(monkeypatch, after=8, times=1)
    sent = record_until_error(recorder)
    stats = recorder.stop()
    assert stats.last_error.startswith('recording stopped: ')
    # The close after the error succeeded: a finished bag with every message written.
    assert (path / 'metadata.yaml').exists()
    got = [m for _, _, m in read_all(path)]
    assert len(got) == stats.written
    assert got == sent[:stats.written]


def test_messages_are_copied_and_bad_ones_rejected(tmp_path):
    recorder = Recorder()
    recorder.add_topic('/f', Float64)
    path = recorder.start(tmp_path, name='copies')
    reused = Float64()
    for i in range(5):
        reused.data = float(i)  # one object, changed after every record()
        assert recorder.record('/f', reused, T0 + i * DT)
    assert recorder.record('/f', JointState(), T0) is False  # wrong type for the topic
    assert 'carries std_msgs/msg/Float64' in recorder.stats().last_error
    assert recorder.record('/g', object(), T0) is False  # not a message
    assert recorder.record('/h', b'\x00\x01\x00\x00', T0) is False  # bytes, undeclared
    assert recorder.record('/f', Float64(), -5) is False  # negative stamp
    assert recorder.record('/f', bags.serialize(Float64(data=9.0)), T0 + 5 * DT)  # declared
    stats = recorder.stop()
    assert stats.rejected == 4 and stats.dropped == 0 and stats.written == 6
    assert [m.data for _, _, m in read_all(path)] == [0.0, 1.0, 2.0, 3.0, 4.0, 9.0]


def test_interpreter_exit_without_stop_finishes_the_bag(tmp_path):
    script = textwrap.dedent(f"""
        from std_msgs.msg import Float64
        from crane_absorber.bags.recorder import Recorder
        recorder = Recorder()
        recorder.start({str(tmp_path)!r}, name='forgotten')
        for i in range(50):
            recorder.record('/f', Float64(data=float(i)), {T0} + i * {DT})
    """)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(REPO)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
    subprocess.run([sys.executable, '-c', script], check=True, env=env, timeout=60)
    path = tmp_path / 'forgotten'
    with bags.open_bag(path, require_metadata=True) as reader:
        assert [m.message.data for m in reader.messages()] == [float(i) for i in range(50)]
