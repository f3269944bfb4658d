"""
Crash safety of the node's recording: SIGKILL and salvage, SIGTERM, a full disk.

Domains 60-64, localhost discovery only.

* ``kill -9`` of a recording ``sim`` process, then the ``salvage`` command, then
  :func:`crane_absorber.bags.analysis.analyze_bag` on the salvaged bag. The loss is checked
  against the bound the bag layer states (:mod:`crane_absorber.bags.writer`, "Crash bound":
  at most the open chunk, ``chunk_size`` bytes, plus what the recorder still held in its
  queue). The kill
  follows a diagnostics message that reports ``written``, ``buffered`` and ``queued``: the
  messages stamped before it are exactly those, and the ones missing from the salvaged bag
  were in the open chunk or in that queue. Their bytes are computed exactly from the test's
  own copies of the messages (a probe subscribes to every published topic), not from
  timing.
* SIGTERM while recording: exit status 0 and a finished bag (no salvage needed).
* A full disk, by ``ENOSPC`` injected into the bag layer's single write function, in-process:
  ERROR diagnostic and one log line, record.enabled false, the simulation goes on, the bag
  written so far is readable after salvage, and recording can start again once there is room.
* A disk that fills while the bag is being closed (the ``record`` service, and the node's own
  shutdown): ERROR, counted, the service answers failure with the reason and ``salvage``.
* Bag names carry the node's namespace.

Executables: the installed ``sim`` and ``salvage`` (found through the ament index as
``ros2 run`` does) when the package is installed in this interpreter's prefix
(``bash .ci/setup``); otherwise the same tools from the source tree (``python -m
crane_absorber.tools.<name>``), and the test output says which was used.
"""

import errno
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')
pytest.importorskip('mcap')

# After the skips (every module below needs ROS), in one alphabetical third-party group.
from crane_absorber import bags as bag  # noqa: E402, I100
from crane_absorber.bags import analysis  # noqa: E402
from crane_absorber.bags import writer as bag_writer  # noqa: E402
from crane_absorber.ros.node import (  # noqa: E402
    CraneAbsorberNode, JOINT_NAMES, TRAVEL_JOINT_NAMES)
from dds_probe import Probe  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from disk_faults import full_disk  # noqa: E402
import domains  # noqa: E402 (test helper module)
from geometry_msgs.msg import PointStamped  # noqa: E402
from rcl_interfaces.msg import Log  # noqa: E402
from rcl_interfaces.srv import GetParameters  # noqa: E402
from rclpy.parameter import Parameter, parameter_value_to_python  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros2_run import installed_executable, marker_path  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

pytestmark = pytest.mark.dds
REPO = Path(__file__).resolve().parents[2]
PACKAGE = 'crane_absorber'
TIMEOUT = 30.0            # guards against hangs only
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
RECORD_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8   # MCAP message record: opcode, length, header
AMPLITUDE_TOPICS = ('/payload/swing_amplitude', '/absorber/swing_amplitude',
                    '/baseline/swing_amplitude')


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


# --- processes -------------------------------------------------------------------------------

def tool(name):
    """
    (command, environment additions, how) of a package executable.

    The installed one when the package is installed in this interpreter's prefix, found like
    ``ros2 run`` finds it; else the source tree's module.
    """
    found = installed_executable(name)
    if found is None:
        return ([sys.executable, '-m', f'crane_absorber.tools.{name}'],
                {'PYTHONPATH': os.pathsep.join(
                    p for p in (str(REPO), os.environ.get('PYTHONPATH', '')) if p)},
                f'source tree (no {marker_path()})')
    executable, prefix = found
    return [str(executable)], {'AMENT_PREFIX_PATH': str(prefix), 'PYTHONPATH': None}, \
        f'installed {executable}'


def child_env(domain, additions):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domains.shifted(domain)),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    for key, value in additions.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    return env


class Sim:
    """A recording sim process; output in files so a full pipe never blocks it."""

    def __init__(self, domain, tmp_path, args):
        command, additions, self.how = tool('sim')
        print(f'sim: {self.how}')
        self.bags = tmp_path / 'bags'
        self.err = tmp_path / 'sim.err'
        with open(tmp_path / 'sim.out', 'w') as out, open(self.err, 'w') as err:
            self.process = subprocess.Popen(
                command + ['--ros-args', '-p', 'record.enabled:=true',
                           '-p', f'record.directory:={self.bags}'] + list(args),
                env=child_env(domain, additions), stdout=out, stderr=err,
                stdin=subprocess.DEVNULL, cwd=str(tmp_path))

    def stderr(self):
        return self.err.read_text()

    def bag(self):
        (directory,) = self.bags.iterdir()
        return directory

    def kill(self):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


def recording_status(array):
    for status in array.status:
        if status.name.endswith(': recording'):
            return status, {kv.key: kv.value for kv in status.values}
    raise KeyError('recording')


def span_s(messages):
    return (stamp_ns(messages[-1].header.stamp) - stamp_ns(messages[0].header.stamp)) * 1e-9


def check_counts(directory):
    """metadata.yaml, the MCAP summary and the messages themselves agree; return the counts."""
    with bag.open_bag(directory, require_metadata=True) as reader:
        summary = {name: info.message_count for name, info in reader.topics.items()}
        counted = dict.fromkeys(summary, 0)
        for message in reader.messages(raw=True):
            counted[message.topic] += 1
        metadata = reader.metadata
    listed = {item['topic_metadata']['name']: item['message_count']
              for item in metadata['topics_with_message_count']}
    assert listed == summary == counted
    assert metadata['message_count'] == sum(counted.values())
    assert metadata['files'][0]['message_count'] == sum(counted.values())
    return counted


# --- SIGKILL -----------------------------------------------------------------------------------

@pytest.mark.slow
def test_kill_9_then_salvage_then_analysis(tmp_path):
    """
    Kill a recording node, salvage its bag and analyse it, checking the loss bound.

    One scenario end to end (over 80 lines): each step works on what the previous one left
    (the process, its diagnostics, the unfinished bag), so it stays one test.
    """
    domain = 61
    probe = Probe(domain)
    sim = None
    try:
        received = {'/joint_states': probe.collect(JointState, '/joint_states'),
                    '/payload/position': probe.collect(PointStamped, '/payload/position'),
                    '/markers': probe.collect(MarkerArray, '/markers'),
                    '/diagnostics': probe.collect(DiagnosticArray, '/diagnostics')}
        # Subscribed so that the amplitude topics have a listener, as in a real graph.
        for topic in AMPLITUDE_TOPICS:
            probe.collect(Float64, topic)
        sim = Sim(domain, tmp_path, ['-p', 'payload.initial_angle:=0.05',
                                     '-p', 'real_time_factor:=2.0',
                                     '-p', 'publish.diagnostics_rate:=10.0'])
        joints, diagnostics = received['/joint_states'], received['/diagnostics']
        assert probe.spin_until(lambda: sim.process.poll() is not None or (
            len(joints) > 1 and span_s(joints) >= 3.0)), sim.stderr()
        assert sim.process.poll() is None, sim.stderr()
        # The trigger: the next diagnostics report, after 3 s of recording.
        seen = len(diagnostics)
        assert probe.spin_until(lambda: len(diagnostics) > seen)
        sim.process.send_signal(signal.SIGKILL)
        killed_ns = time.time_ns()
        sim.process.wait(timeout=TIMEOUT)
        assert sim.process.returncode == -signal.SIGKILL
        probe.spin_for(0.3)          # callbacks of messages that arrived before the kill
    finally:
        probe.close()
        if sim is not None:
            sim.kill()
    trigger = diagnostics[seen]
    trigger_ns = stamp_ns(trigger.header.stamp)
    # `written`: in complete chunks on disk; `buffered`: handed to the writer, in its open
    # chunk; together what the writer had been handed at the trigger.
    written = int(recording_status(trigger)[1]['written']) + \
        int(recording_status(trigger)[1]['buffered'])
    queued = int(recording_status(trigger)[1]['queued'])
    assert written > 300

    directory = sim.bag()
    assert not (directory / 'metadata.yaml').exists()
    with pytest.raises(bag.UnfinishedBagError):
        bag.open_bag(directory)
    command, additions, how = tool('salvage')
    print(f'salvage: {how}')
    result = subprocess.run(command + [str(directory)], env=child_env(domain, additions),
                            capture_output=True, text=True, timeout=TIMEOUT,
                            stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    assert 'recovered' in result.stdout and 'ERROR' not in result.stderr, result.stdout
    assert list(directory.glob('*.mcap.corrupt'))          # the damaged original is kept
    counts = check_counts(directory)

    with bag.open_bag(directory) as reader:
        recovered = [(m.topic, m.log_time_ns, m.message) for m in reader.messages(raw=True)]
    last_ns = max(t for _, t, _ in recovered)
    assert last_ns <= killed_ns
    # Everything stamped before the trigger (bar the trigger itself) had been recorded by
    # then: handed to the writer (`written` + `buffered`), queued (`queued`, the trigger
    # tick's messages as the writer thread waits for the GIL) or, at most one, in the writer
    # thread's hand.
    before = [(topic, t) for topic, t, _ in recovered
              if t < trigger_ns or (t == trigger_ns and topic != '/diagnostics')]
    lost = written + queued - len(before)
    assert lost >= -1, (written, queued, len(before))
    # The lost ones: the stamped messages the probe got and the bag lacks, exact bytes; the
    # rest of the count are Float64 amplitudes (unstamped), of one fixed size.
    in_bag = set(before)
    lost_bytes = 0
    lost_stamped = 0
    for topic, messages in received.items():
        for msg in messages:
            stamp = stamp_ns(msg.markers[0].header.stamp if topic == '/markers'
                             else msg.header.stamp)
            if stamp > trigger_ns or (stamp == trigger_ns and topic == '/diagnostics'):
                continue
            if (topic, stamp) not in in_bag:
                lost_stamped += 1
                lost_bytes += len(bag.serialize(msg)) + RECORD_OVERHEAD
    lost_floats = max(lost - lost_stamped, 0)
    lost_bytes += lost_floats * (len(bag.serialize(Float64())) + RECORD_OVERHEAD)
    largest = max(len(data) for _, _, data in recovered) + RECORD_OVERHEAD
    print(f'kill -9: {written} messages written and {queued} queued at the trigger, '
          f'{len(recovered)} '
          f'recovered; lost before the trigger: {lost} messages ({lost_stamped} stamped, '
          f'{lost_floats} Float64), {lost_bytes} bytes, '
          f'{(trigger_ns - last_ns) * 1e-9:.3f} s of log time; '
          f'kill {(killed_ns - last_ns) * 1e-9:.3f} s after the last recovered message; '
          f'last received joint_states '
          f'{(stamp_ns(joints[-1].header.stamp) - last_ns) * 1e-9:.3f} s after it')
    assert lost_stamped <= max(lost, 0) + 1
    # The open chunk closes once it exceeds chunk_size (so by at most one message); the queue
    # and the message in hand at the trigger add at most queued + 1 messages.
    assert lost_bytes <= bag.DEFAULT_CHUNK_SIZE + (queued + 2) * largest
    # Nothing invented: every recovered joint_states message is one the node published.
    published = {stamp_ns(m.header.stamp) for m in joints}
    bag_joints = [t for topic, t, _ in recovered if topic == '/joint_states']
    assert counts['/joint_states'] == len(bag_joints) > 100
    assert {t for t in bag_joints if t >= stamp_ns(joints[0].header.stamp)} <= published

    # The salvaged bag is analysed like any finished one.
    telemetry = analysis.load(directory)
    assert telemetry.joints.names == list(JOINT_NAMES + TRAVEL_JOINT_NAMES)
    assert telemetry.joints.t.size == counts['/joint_states']
    assert set(telemetry.amplitudes) == {'payload', 'absorber', 'baseline'}
    assert not any('metadata' in note for note in telemetry.notes)
    result = analysis.analyze_bag(directory)
    assert result.joint_topic == '/joint_states'
    payload = result.body('payload_swing')
    assert payload is not None and result.body('absorber_swing') is not None
    assert payload.samples == counts['/joint_states']
    assert 0.0 < payload.peak <= 0.05 + 1e-6
    assert result.time.log_duration == pytest.approx(       # simulated time: 2x as long
        (last_ns - min(t for _, t, _ in recovered)) * 1e-9, abs=1e-6)


# --- SIGTERM -----------------------------------------------------------------------------------

@pytest.mark.slow
def test_sigterm_while_recording_finishes_the_bag(tmp_path):
    domain = 62
    probe = Probe(domain)
    sim = None
    try:
        joints = probe.collect(JointState, '/joint_states')
        sim = Sim(domain, tmp_path, ['-p', 'real_time_factor:=5.0'])
        assert probe.spin_until(lambda: sim.process.poll() is not None or (
            len(joints) > 1 and span_s(joints) >= 1.5)), sim.stderr()
        sim.process.send_signal(signal.SIGTERM)
        status = sim.process.wait(timeout=TIMEOUT)
        probe.spin_for(0.2)
    finally:
        probe.close()
        if sim is not None:
            sim.kill()
    assert status == 0, sim.stderr()[-3000:]
    assert 'Traceback' not in sim.stderr() and 'recording finished' in sim.stderr()
    directory = sim.bag()
    assert (directory / 'metadata.yaml').is_file()
    assert not list(directory.glob('*.corrupt'))
    counts = check_counts(directory)            # opens with require_metadata=True
    with bag.open_bag(directory) as reader:
        recorded = {m.log_time_ns for m in reader.messages(['/joint_states'], raw=True)}
    # Nothing published was lost: every joint_states message the probe got is in the bag.
    assert {stamp_ns(m.header.stamp) for m in joints} <= recorded
    assert counts['/joint_states'] >= len(joints) > 100
    assert bag.salvage(directory).action == 'already-complete'


def test_a_recording_that_did_not_end_whole_makes_the_exit_status_1(tmp_path):
    """Bag directory deleted under a recording sim, then SIGTERM: ERROR line and status 1."""
    domain = 65
    probe = Probe(domain)
    sim = None
    try:
        joints = probe.collect(JointState, '/joint_states')
        sim = Sim(domain, tmp_path, ['-p', 'real_time_factor:=5.0'])
        assert probe.spin_until(lambda: sim.process.poll() is not None or (
            len(joints) > 1 and span_s(joints) >= 0.5)), sim.stderr()
        shutil.rmtree(sim.bag())
        # The writer notices the missing file at its next flush (at most a second).
        assert probe.spin_until(lambda: sim.process.poll() is not None
                                or 'record.enabled is now false' in sim.stderr()), sim.stderr()
        sim.process.send_signal(signal.SIGTERM)
        status = sim.process.wait(timeout=TIMEOUT)
    finally:
        probe.close()
        if sim is not None:
            sim.kill()
    assert status == 1, sim.stderr()[-3000:]
    assert 'Traceback' not in sim.stderr() and 'recording finished' not in sim.stderr()


# --- full disk -------------------------------------------------------------------------------

def test_full_disk_stops_recording_with_an_error_and_the_sim_goes_on(tmp_path, monkeypatch):
    """
    Fill the disk under a recording node: ERROR, one log line, the simulation goes on.

    One scenario end to end (over 80 lines): the failure, the diagnostics that report it and
    the recording that starts again once there is room follow one another on one node.
    """
    domain = 60
    probe = Probe(domain)
    node = None
    try:
        joints = probe.collect(JointState, '/joint_states')
        diagnostics = probe.collect(DiagnosticArray, '/diagnostics')
        logs = probe.collect(Log, '/rosout')
        overrides = {'record.enabled': True, 'record.directory': str(tmp_path),
                     'publish.diagnostics_rate': 10.0, 'payload.initial_angle': 0.05}
        node = CraneAbsorberNode(
            context=probe.context,
            parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        probe.executor.add_node(node)
        (first,) = tmp_path.iterdir()
        # Complete chunks on disk first.
        assert probe.spin_until(lambda: diagnostics)
        start = int(recording_status(diagnostics[0])[1]['bytes'])
        assert probe.spin_until(lambda: int(recording_status(
            diagnostics[-1])[1]['bytes']) > start)

        failures = full_disk(monkeypatch)
        injected_ns = time.time_ns()
        reason = os.strerror(errno.ENOSPC)
        # (A report may show the recorder's own ERROR before the node has stopped it.)
        assert probe.spin_until(lambda: diagnostics and recording_status(
            diagnostics[-1])[1]['failures'] == '1')
        assert failures['failed']
        status, values = recording_status(diagnostics[-1])
        assert status.level == DiagnosticStatus.ERROR
        assert reason in status.message and str(first) in status.message
        assert values['state'] == 'error' and values['failures'] == '1'
        assert reason in values['last_error']
        assert node.get_parameter('record.enabled').value is False
        response = probe.call(GetParameters, '/crane_absorber/get_parameters',
                              GetParameters.Request(names=['record.enabled']))
        assert parameter_value_to_python(response.values[0]) is False

        # The simulation goes on, and the error is logged once (not every tick).
        count, t = len(joints), node.sim.t
        assert probe.spin_until(lambda: len(joints) > count + 100 and node.sim.t > t + 1.0)
        errors = [m for m in logs if m.name == 'crane_absorber' and m.level == Log.ERROR]
        assert len(errors) == 1, [m.msg for m in errors]
        assert str(first) in errors[0].msg and reason in errors[0].msg
        assert 'record.enabled is now false' in errors[0].msg
        assert recording_status(diagnostics[-1])[0].level == DiagnosticStatus.ERROR

        # An explicit stop acknowledges the failure; once there is room, recording restarts.
        response = probe.call(SetBool, '/record', SetBool.Request(data=False))
        assert response.success and 'write error' in response.message
        seen = len(diagnostics)
        assert probe.spin_until(lambda: len(diagnostics) > seen and recording_status(
            diagnostics[-1])[0].level != DiagnosticStatus.ERROR)
        assert recording_status(diagnostics[-1])[1]['failures'] == '1'
        monkeypatch.undo()
        response = probe.call(SetBool, '/record', SetBool.Request(data=True))
        assert response.success, response.message
        second = Path(response.message.split('recording into ')[1])
        assert second != first and second.parent == tmp_path
        count = len(joints)
        assert probe.spin_until(lambda: len(joints) > count + 30)
        assert probe.call(SetBool, '/record', SetBool.Request(data=False)).success
        assert len([m for m in logs if m.name == 'crane_absorber'
                    and m.level == Log.ERROR]) == 1
    finally:
        if node is not None:
            probe.executor.remove_node(node)
            node.destroy_node()
        probe.close()

    # What was written before the disk filled up is readable (the close after the error
    # failed too, so the file is a clean prefix for salvage) and analysable.
    if not (first / 'metadata.yaml').exists():
        with pytest.raises(bag.UnfinishedBagError):
            bag.open_bag(first)
        assert bag.salvage(first).action == 'rewritten'
    counts = check_counts(first)
    assert counts['/joint_states'] > 0
    with bag.open_bag(first) as reader:
        kept = [m.log_time_ns for m in reader.messages(['/joint_states'], raw=True)]
    assert kept[-1] <= injected_ns          # complete chunks from before the disk filled up
    published = {stamp_ns(m.header.stamp) for m in joints}
    assert {t for t in kept if t >= stamp_ns(joints[0].header.stamp)} <= published
    assert analysis.load(first).joints.names == list(JOINT_NAMES + TRAVEL_JOINT_NAMES)
    assert check_counts(second)['/joint_states'] >= 30


def fail_from_the_stop(monkeypatch, recorder):
    """ENOSPC for every write after ``recorder`` was asked to stop: the close hits a full disk."""
    real = bag_writer.write_fd
    session = recorder._session   # white box: the stop request is the trigger

    def write(fd, data):
        if not session.accepting:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(bag_writer, 'write_fd', write)


def recording_node(probe, tmp_path, **more):
    overrides = {'record.enabled': True, 'record.directory': str(tmp_path),
                 'publish.diagnostics_rate': 10.0, **more}
    node = CraneAbsorberNode(
        context=probe.context,
        parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
    probe.executor.add_node(node)
    return node


def test_disk_full_while_closing_is_not_a_clean_finish(tmp_path, monkeypatch):
    domain = 63
    probe = Probe(domain)
    node = None
    try:
        diagnostics = probe.collect(DiagnosticArray, '/diagnostics')
        logs = probe.collect(Log, '/rosout')
        node = recording_node(probe, tmp_path)
        (first,) = tmp_path.iterdir()
        assert probe.spin_until(lambda: diagnostics and int(recording_status(
            diagnostics[-1])[1]['written']) > 0)
        fail_from_the_stop(monkeypatch, node._recorder)
        response = probe.call(SetBool, '/record', SetBool.Request(data=False))
        reason = os.strerror(errno.ENOSPC)
        assert not response.success, response.message
        assert reason in response.message and 'salvage' in response.message
        assert str(first) in response.message
        assert response.message.count(reason) == 1
        assert node.get_parameter('record.enabled').value is False
        seen = len(diagnostics)
        assert probe.spin_until(lambda: len(diagnostics) > seen + 1)
        status, values = recording_status(diagnostics[-1])
        assert status.level == DiagnosticStatus.ERROR and reason in status.message
        assert values['state'] == 'error' and values['failures'] == '1'
        assert probe.spin_until(lambda: any(
            m.level == Log.ERROR and 'did not end whole' in m.msg for m in logs))
        assert not any('recording finished' in m.msg for m in logs)
        # The next recording, once there is room, ends whole and clears the ERROR.
        monkeypatch.undo()
        assert probe.call(SetBool, '/record', SetBool.Request(data=True)).success
        response = probe.call(SetBool, '/record', SetBool.Request(data=False))
        assert response.success and 'recording stopped' in response.message
    finally:
        if node is not None:
            probe.executor.remove_node(node)
            node.destroy_node()
        probe.close()
    monkeypatch.undo()
    assert bag.salvage(first).action == 'rewritten'
    assert check_counts(first)['/joint_states'] > 0


def test_disk_full_at_shutdown_is_an_error_and_counted(tmp_path, monkeypatch, capfd):
    domain = 64
    probe = Probe(domain)
    node = recording_node(probe, tmp_path, **{'publish.diagnostics_rate': 1.0})
    try:
        assert probe.spin_until(lambda: node._recorder.stats().written > 0)
        fail_from_the_stop(monkeypatch, node._recorder)
    finally:
        probe.executor.remove_node(node)
        node.destroy_node()          # what Ctrl-C and SIGTERM do
        probe.close()
    assert node._record_failures == 1
    err = capfd.readouterr().err
    assert 'did not end whole' in err and 'salvage' in err and 'recording finished' not in err


def test_bag_names_carry_the_namespace(tmp_path):
    probe = Probe(63)
    nodes = []
    try:
        for _ in range(2):
            nodes.append(CraneAbsorberNode(
                context=probe.context, namespace='/crane5', parameter_overrides=[
                    Parameter('record.enabled', value=True),
                    Parameter('record.directory', value=str(tmp_path))]))
    finally:
        for node in nodes:
            node.destroy_node()
        probe.close()
    names = sorted(p.name for p in tmp_path.iterdir())
    assert len(names) == 2 and all(n.startswith('crane5_crane_absorber_') for n in names)
    for name in names:
        assert (tmp_path / name / 'metadata.yaml').exists()
