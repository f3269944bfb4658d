"""
Tests of the replay tool over real DDS (localhost only, ROS domains 51-59).

The replay runs as a subprocess (``python -m crane_absorber.tools.replay``); the test
subscribes from a fresh rclpy Context and checks counts, order, the selection and /clock.
Timing is checked through the /clock values against arrival order, with loose bounds.
"""

import io
import os
from pathlib import Path
import queue
import signal
import subprocess
import sys
import threading
import time

from crane_absorber import bags
from crane_absorber.bags import player
import domains
import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from crane_absorber.tools import replay as replay_tool  # noqa: E402,I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402,I100
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402,I100
from rosgraph_msgs.msg import Clock  # noqa: E402,I100
from sensor_msgs.msg import JointState  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402,I100
import synthetic_bag as syn  # noqa: E402,I100

ROOT = Path(__file__).resolve().parents[2]
JOINTS = '/crane/joint_states'
AMPLITUDE = '/crane/payload/swing_amplitude'
DURATION = 4.0
WAIT = 120.0              # s; bounds a hang only (every wait ends on its condition)


@pytest.fixture(scope='module')
def small_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('replay') / 'run'
    syn.write_bag(path, namespace='/crane', duration=DURATION)
    return path


def bag_stamps(path, topic):
    with bags.open_bag(path) as reader:
        return [m.log_time_ns for m in reader.messages([topic], raw=True)]


class Probe:
    """Subscribers on a fresh Context, spun in a thread; records (arrival, message)."""

    def __init__(self, domain_id, topics):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domains.shifted(domain_id))
        self.node = rclpy.create_node('replay_probe', context=self.context)
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                         reliability=ReliabilityPolicy.RELIABLE)
        self.received = {topic: [] for topic in topics}
        self.lock = threading.Lock()
        for topic, cls in topics.items():
            self.node.create_subscription(cls, topic, self._callback(topic), qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _callback(self, topic):
        def receive(msg):
            with self.lock:
                self.received[topic].append((time.monotonic(), msg))
        return receive

    def _spin(self):
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # shutdown while spinning
                break

    def count(self, topic):
        with self.lock:
            return len(self.received[topic])

    def wait_for(self, counts, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(self.count(t) >= n for t, n in counts.items()):
                return True
            time.sleep(0.02)
        return False

    def close(self):
        rclpy.try_shutdown(context=self.context)
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()


def start_replay(path, domain_id, *args):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domains.shifted(domain_id)),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env['PYTHONPATH'] = os.pathsep.join(
        [str(ROOT)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    return subprocess.Popen(
        [sys.executable, '-u', '-m', 'crane_absorber.tools.replay', str(path), *map(str, args)],
        env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture
def localhost(monkeypatch):
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def clock_ns(msg):
    return msg.clock.sec * 1_000_000_000 + msg.clock.nanosec


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.mark.dds
def test_replay_at_double_rate_keeps_order_and_publishes_clock(small_bag, localhost):
    probe = Probe(51, {JOINTS: JointState, AMPLITUDE: Float64, '/clock': Clock})
    try:
        process = start_replay(small_bag, 51, '--rate', 2, '--topics', JOINTS, AMPLITUDE,
                               '--wait-for-subscribers', 20)
        out, err = process.communicate(timeout=60)
        assert process.returncode == 0, err
        expected = bag_stamps(small_bag, JOINTS)
        received = probe.wait_for({JOINTS: len(expected), AMPLITUDE: len(expected)}, WAIT)
        assert received, (probe.count(JOINTS), probe.count(AMPLITUDE), len(expected), out)
        joints = [m for _, m in probe.received[JOINTS]]
        clocks = [(arrival, clock_ns(m)) for arrival, m in probe.received['/clock']]
    finally:
        probe.close()
    assert len(joints) == len(expected) == int(DURATION * syn.RATE) + 1
    assert [stamp_ns(m) for m in joints] == expected  # all of them, in recorded order
    assert joints[-1].position[2] == syn.hoist(DURATION)[0]
    values = [ns for _, ns in clocks]
    assert values == sorted(values)
    assert values[0] == expected[0] and values[-1] == expected[-1]
    assert set(expected) <= set(values)
    # Bag time advances twice as fast as the wall clock (loose bounds: shared CPUs).
    (first_arrival, first), (last_arrival, last) = clocks[0], clocks[-1]
    ratio = (last - first) / 1e9 / (last_arrival - first_arrival)
    assert 1.2 < ratio < 4.0, ratio
    assert 'published 402 messages' in out


@pytest.mark.dds
def test_selection_by_offset_and_duration_without_clock(small_bag, localhost):
    probe = Probe(52, {JOINTS: JointState, '/clock': Clock})
    try:
        process = start_replay(small_bag, 52, '--rate', 4, '--topics', JOINTS,
                               '--start-offset', 1.0, '--duration', 2.0, '--no-clock',
                               '--wait-for-subscribers', 20)
        out, err = process.communicate(timeout=60)
        assert process.returncode == 0, err
        start = syn.T0_NS
        expected = [ns for ns in bag_stamps(small_bag, JOINTS)
                    if start + 10**9 <= ns <= start + 3 * 10**9]
        assert probe.wait_for({JOINTS: len(expected)}, WAIT), err
        time.sleep(0.2)
        stamps = [stamp_ns(m) for _, m in probe.received[JOINTS]]
        clocks = probe.count('/clock')
    finally:
        probe.close()
    assert len(expected) == 2 * int(syn.RATE) + 1
    assert stamps == expected
    assert clocks == 0


@pytest.mark.dds
def test_loop_until_sigint_exits_cleanly(small_bag, localhost):
    probe = Probe(53, {JOINTS: JointState, '/clock': Clock})
    per_pass = int(syn.RATE) + 1  # one second of joint states
    try:
        process = start_replay(small_bag, 53, '--rate', 4, '--topics', JOINTS, '--loop',
                               '--duration', 1.0, '--wait-for-subscribers', 20)
        reached = probe.wait_for({JOINTS: 2 * per_pass + 5}, WAIT)
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=20)
        stamps = [stamp_ns(m) for _, m in probe.received[JOINTS]]
        clocks = [clock_ns(m) for _, m in probe.received['/clock']]
    finally:
        probe.close()
    assert reached, err
    assert process.returncode == 0, err
    assert 'Traceback' not in err
    assert any(line.startswith('stopped: published') for line in out.splitlines())
    first_pass = bag_stamps(small_bag, JOINTS)[:per_pass]
    assert stamps[:2 * per_pass] == first_pass + first_pass
    assert any(b < a for a, b in zip(clocks, clocks[1:]))  # /clock jumps back per pass


@pytest.mark.dds
def test_sigterm_during_the_delay(small_bag, localhost):
    process = start_replay(small_bag, 54, '--delay', 60)
    first_line = process.stdout.readline()  # printed once the node is up, before the delay
    assert first_line.startswith('replaying'), process.stderr.read()
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=20)
    assert process.returncode == 0, err
    assert out.startswith('stopped: published 0 messages')
    assert 'Traceback' not in err


# --------------------------------------------------------------------------------------------
# Input errors (no DDS needed: checked before rclpy starts)


def run(*args, **kwargs):
    out, err = io.StringIO(), io.StringIO()
    status = replay_tool.command(*args, out=out, err=err, **kwargs)
    return status, out.getvalue(), err.getvalue()


def test_errors(small_bag, tmp_path):
    status, _, err = run(tmp_path / 'missing')
    assert status == 1 and err.startswith('ERROR: ') and 'no bag at' in err
    status, _, err = run(small_bag, topics=['/nope'])
    assert status == 1 and '/nope' in err and JOINTS in err
    status, _, err = run(small_bag, rate=0.0)
    assert status == 1 and '--rate: 0.0 is not allowed: expected a finite number > 0' in err
    status, _, err = run(small_bag, wait_for_acks=-1.0)
    assert status == 1
    assert '--wait-for-acks: -1.0 is not allowed: expected a finite number >= 0' in err
    status, _, err = run(small_bag, start_offset=DURATION + 1)
    assert status == 1 and 'beyond the end' in err
    killed = tmp_path / 'killed'
    syn.write_bag(killed, duration=1.0)
    (killed / 'metadata.yaml').unlink()
    mcap_file = next(killed.glob('*.mcap'))
    mcap_file.write_bytes(mcap_file.read_bytes()[:-200])
    status, _, err = run(killed)
    assert status == 1 and 'salvage' in err and 'Traceback' not in err


SUBSCRIBER = """
import sys, rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node('stalled_subscriber')
qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
subscription = node.create_subscription(JointState, sys.argv[1], lambda msg: None, qos)
print('ready', flush=True)
while subscription.get_publisher_count() == 0:
    rclpy.spin_once(node, timeout_sec=0.05)
print('matched', flush=True)
rclpy.spin(node)
"""


@pytest.mark.dds
@pytest.mark.slow
def test_the_end_waits_for_acknowledgements_and_says_when_they_do_not_come(small_bag,
                                                                           localhost):
    """A subscriber frozen (SIGSTOP) after matching acknowledges nothing: reported, not hidden."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domains.shifted(58)))
    subscriber = subprocess.Popen([sys.executable, '-u', '-c', SUBSCRIBER, JOINTS], env=env,
                                  stdout=subprocess.PIPE, text=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domains.shifted(58))
    node = rclpy.create_node('replay_under_test', context=context)
    lines = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line.strip()) for line in subscriber.stdout],
                     daemon=True).start()
    try:
        assert lines.get(timeout=WAIT) == 'ready'
        with bags.open_bag(small_bag) as reader:
            replay = player.Replay(node, reader, topics=[JOINTS], rate=20.0, duration=1.0,
                                   clock=False)
            assert replay.wait_for_subscribers(WAIT)
            # The subscriber side matches as well before it is frozen.
            assert lines.get(timeout=WAIT) == 'matched'
            subscriber.send_signal(signal.SIGSTOP)
            assert replay.run() == int(syn.RATE) + 1
            assert replay.wait_for_acks(1.0) == [JOINTS]
            subscriber.send_signal(signal.SIGCONT)
            assert replay.wait_for_acks(WAIT) == []
    finally:
        subscriber.send_signal(signal.SIGCONT)
        subscriber.terminate()
        subscriber.wait(timeout=10)
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_replay_qos_follows_the_recorded_profiles():
    from rclpy.qos import DurabilityPolicy
    reliable = dict(bags.DEFAULT_QOS)
    latched = dict(bags.DEFAULT_QOS, durability='transient_local', depth=1)
    best = dict(bags.DEFAULT_QOS, reliability='best_effort', depth=500)
    qos = player.replay_qos([reliable])
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    assert qos.depth == player.MIN_DEPTH
    assert qos.durability == DurabilityPolicy.VOLATILE
    assert player.replay_qos([latched]).durability == DurabilityPolicy.TRANSIENT_LOCAL
    mixed = player.replay_qos([reliable, best])
    assert mixed.reliability == ReliabilityPolicy.BEST_EFFORT and mixed.depth == 500
    assert player.replay_qos([]).reliability == ReliabilityPolicy.RELIABLE


SAMPLE = ROOT / 'bags' / 'sample'


@pytest.mark.dds
@pytest.mark.slow
@pytest.mark.skipif(not SAMPLE.is_dir(), reason='bags/sample not generated yet')
def test_sample_with_recorded_clock_replays_that_clock(localhost):
    with bags.open_bag(SAMPLE) as reader:
        assert '/clock' in reader.topics
        start = reader.start_time_ns
        recorded = [clock_ns(m.message) for m in reader.messages(['/clock'])
                    if m.log_time_ns <= start + 2 * 10**9]
    probe = Probe(55, {'/joint_states': JointState, '/clock': Clock})
    try:
        process = start_replay(SAMPLE, 55, '--rate', 4, '--duration', 2.0, '--topics',
                               '/joint_states', '/clock', '--wait-for-subscribers', 20)
        out, err = process.communicate(timeout=60)
        assert process.returncode == 0, err
        assert probe.wait_for({'/clock': len(recorded)}, WAIT), err
        clocks = [clock_ns(m) for _, m in probe.received['/clock']]
    finally:
        probe.close()
    assert '/clock as recorded' in out
    assert clocks == recorded  # the bag's own /clock, not a second one


@pytest.mark.dds
@pytest.mark.slow
@pytest.mark.skipif(not SAMPLE.is_dir(), reason='bags/sample not generated yet')
def test_a_topic_selection_keeps_the_recorded_clock_unless_no_clock(localhost):
    with bags.open_bag(SAMPLE) as reader:
        start = reader.start_time_ns
        recorded = [clock_ns(m.message) for m in reader.messages(['/clock'])
                    if m.log_time_ns <= start + 10**9]
    probe = Probe(56, {'/joint_states': JointState, '/clock': Clock})
    try:
        process = start_replay(SAMPLE, 56, '--rate', 4, '--duration', 1.0, '--topics',
                               '/joint_states', '--wait-for-subscribers', 20)
        out, err = process.communicate(timeout=60)
        assert process.returncode == 0, err
        assert probe.wait_for({'/clock': len(recorded)}, WAIT), (out, err)
        clocks = [clock_ns(m) for _, m in probe.received['/clock']]
    finally:
        probe.close()
    assert '/clock as recorded' in out and 'kept' in out, out
    assert clocks == recorded
    probe = Probe(57, {'/joint_states': JointState, '/clock': Clock})
    try:
        process = start_replay(SAMPLE, 57, '--rate', 4, '--duration', 1.0, '--no-clock',
                               '--wait-for-subscribers', 20)
        out, err = process.communicate(timeout=60)
        assert process.returncode == 0, err
        assert probe.wait_for({'/joint_states': 10}, WAIT), (out, err)
        time.sleep(0.5)
        assert probe.count('/clock') == 0, out
    finally:
        probe.close()
    assert 'no /clock' in out and '  /clock:' not in out, out
    help_text = subprocess.run([sys.executable, '-m', 'crane_absorber.tools.replay', '--help'],
                               capture_output=True, text=True, cwd=ROOT).stdout
    assert 'keeps /clock' in ' '.join(help_text.split()), help_text


# --------------------------------------------------------------------------------------------
# /clock in simulated time for a bag without one (a run at real_time_factor 5)


@pytest.mark.dds
@pytest.mark.slow
def test_a_bag_without_clock_gets_its_simulated_time_on_clock(tmp_path, localhost):
    import sim_time_bag as run5
    path = run5.write_run(tmp_path / 'rtf5', diagnostics=True, rtf_value='5')
    log_times = bag_stamps(path, '/joint_states')
    probe = Probe(59, {'/joint_states': JointState, '/clock': Clock})
    try:
        process = start_replay(path, 59, '--rate', 6, '--wait-for-subscribers', 20)
        out, err = process.communicate(timeout=60)
        assert process.returncode == 0, err
        assert probe.wait_for({'/joint_states': len(log_times)}, WAIT), (out, err)
        clocks = [clock_ns(m) for _, m in probe.received['/clock']]
    finally:
        probe.close()
    assert "/clock in the recording's time (simulated, from the simulation diagnostics" in out
    assert clocks == sorted(clocks)
    # Every message goes out with /clock at its simulated time (5 s per s of log time).
    simulated = [run5.SIM0_NS + round((ns - run5.WALL0_NS) * run5.RTF) for ns in log_times]
    assert clocks[0] == simulated[0] and abs(clocks[-1] - simulated[-1]) <= 1000
    published = np.array(clocks)
    nearest = np.abs(published[:, None] - np.array(simulated)[None, :]).min(axis=0)
    assert nearest.max() <= 1000, nearest.max()
    assert f'/joint_states: {len(log_times)}' in out


def test_the_clock_time_base_of_a_bag(tmp_path):
    import sim_time_bag as run5
    path = run5.write_run(tmp_path / 'stamped', header='sim')
    with bags.open_bag(path) as reader:
        auto = player.clock_time(reader)
        log = player.clock_time(reader, 'log')
    assert auto.source == 'header'
    assert auto.ns(run5.wall_ns(10.0)) == run5.sim_ns(10.0)
    assert log.base == 'log' and log.ns(run5.wall_ns(10.0)) == run5.wall_ns(10.0)
    syn.write_bag(tmp_path / 'real_time', duration=5.0)  # sim_time at the log time's pace
    with bags.open_bag(tmp_path / 'real_time') as reader:
        assert player.time_base(reader).source == 'diagnostics'
        assert player.clock_time(reader).base == 'log'
        assert player.clock_time(reader, 'sim').ns(reader.start_time_ns) == 0
    none = run5.write_run(tmp_path / 'none')
    status, _, err = run(none, time_base='sim')
    assert status == 1 and err.startswith('ERROR: no simulated time'), err
