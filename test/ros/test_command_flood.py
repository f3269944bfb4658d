"""
Oversized commands: rejected unread by their length, recorded cut with their true size.

A flood of them leaves the recording, the memory and the loop bounded.

Localhost only, ROS domain 2 (in-process, then a ``sim`` process from the source tree).
"""

import os
from pathlib import Path
import signal
import subprocess
import sys

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')
pytest.importorskip('mcap')

from crane_absorber import bags  # noqa: E402, I100
from crane_absorber.bags import analysis  # noqa: E402
from crane_absorber.bags.recorder import BUDGET_BYTES  # noqa: E402
from crane_absorber.errors import CdrError  # noqa: E402
from crane_absorber.live.settings import MAX_STRING_LENGTH  # noqa: E402
from crane_absorber.ros import commands  # noqa: E402
from crane_absorber.ros.node import MAX_COMMAND_BYTES  # noqa: E402
from dds_probe import Probe  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
import domains  # noqa: E402 (test helper module)
from geometry_msgs.msg import Vector3Stamped  # noqa: E402
from node_harness import domain  # noqa: E402 (test helper module)
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from std_msgs.msg import Header, String  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
BIG = 1_000_000                      # characters of a flood's strings
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def vector_message(frame_id, vector=(1.5, -2.0, 0.25), stamp=(12, 345)):
    msg = Vector3Stamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    msg.header.frame_id = frame_id
    msg.vector.x, msg.vector.y, msg.vector.z = vector
    return msg


def hardly_compressible(size):
    """Return ``size`` hex digits of random bytes (the bag's zstd cannot squeeze them away)."""
    return os.urandom(size // 2 + 1).hex()[:size]


# --- the CDR reading of oversized messages (no DDS) -------------------------------------------

def test_the_bound_holds_the_longest_valid_commands_and_the_parts_match_rclpy():
    longest = '\u20ac' * MAX_STRING_LENGTH                        # 3 bytes a character
    widest = '\U0001f600' * MAX_STRING_LENGTH                      # 4 bytes a character
    for text in (longest, widest):
        assert len(serialize_message(String(data=text))) <= MAX_COMMAND_BYTES[String]
        assert len(serialize_message(vector_message(text))) <= \
            MAX_COMMAND_BYTES[Vector3Stamped]
    text = 'é' * 3000 + 'x' * 2000
    size, prefix = commands.string_parts(serialize_message(String(data=text)))
    assert size == len(text.encode('utf-8')) == 8000
    assert text.startswith(prefix) and len(prefix.encode('utf-8')) <= commands.KEEP_BYTES
    for frame_id in ('', 'a', 'ab' * 4000):
        sec, nanosec, size, prefix, vector = commands.stamped_vector_parts(
            serialize_message(vector_message(frame_id)))
        assert (sec, nanosec, vector) == (12, 345, (1.5, -2.0, 0.25))
        assert size == len(frame_id) and frame_id.startswith(prefix)


def test_a_cut_string_states_its_true_size_and_bad_bytes_are_a_cdr_error():
    text = commands.truncated('y' * 5000, 5000)
    assert text == '[truncated by crane_absorber: 5000 bytes] ' + 'y' * commands.KEEP_BYTES
    assert commands.truncated_size(text) == 5000
    assert commands.truncated_size('x' + text) is None
    assert commands.truncated_size('y' * 50) is None and commands.truncated_size(3) is None
    cut = commands.truncated('€' * 2000, 6000)       # cut on a character boundary
    assert cut.endswith(' ' + '€' * (commands.KEEP_BYTES // 3))
    for data in (b'', b'\x01\x02\x00\x00abcd', b'\x00\x01\x00\x00\xff\xff\xff\x7fabc'):
        with pytest.raises(CdrError):
            commands.string_parts(data)
        with pytest.raises(CdrError):
            commands.stamped_vector_parts(data)


# --- the node, in-process ---------------------------------------------------------------------

def statuses(array, suffix):
    for status in array.status:
        if status.name.endswith(': ' + suffix):
            return status, {kv.key: kv.value for kv in status.values}
    raise KeyError(suffix)


@domain(2)
def test_oversized_commands_are_rejected_unread_and_recorded_cut(ros, tmp_path):
    node = ros.start(**{'record.enabled': True, 'record.directory': str(tmp_path)})
    mode = ros.publisher(String, '/tuning/mode', COMMAND_QOS)
    force = ros.publisher(Vector3Stamped, '/external_force', COMMAND_QOS)
    assert ros.spin_until(lambda: mode.get_subscription_count() and
                          force.get_subscription_count())
    subscription = node._subs['tuning/mode']
    deserialised = []
    callback = subscription.callback
    subscription.callback = lambda msg: (deserialised.append(msg), callback(msg))
    mode.publish(String(data='z' * BIG))
    assert ros.spin_until(lambda: node.sim.rejected['tuning/mode'] == 1)
    assert not deserialised and subscription.oversized_count == 1      # rejected by length
    reason = node.sim.last_reasons['tuning/mode']
    assert reason.startswith("tuning.mode = 'zzz")
    assert "' + ... (a string of 1000000 bytes, not read) is not allowed" in reason
    assert reason.endswith('at most 1024 characters')
    assert len(reason) < 400
    mode.publish(String(data='w' * 2000))            # within the bound: read, then rejected
    assert ros.spin_until(lambda: node.sim.rejected['tuning/mode'] == 2)
    assert len(deserialised) == 1
    now = node.get_clock().now().seconds_nanoseconds()
    force.publish(vector_message('f' * 10_000, (7.0, 0.0, 0.0), now))
    assert ros.spin_until(lambda: node.sim.rejected['external_force'] == 1)
    assert 'external_force.header.frame_id' in node.sim.last_reasons['external_force']
    assert node.sim.inputs['external_force'][0] == 0.0           # not applied
    mode.publish(String(data='optimal'))                          # the topic still works
    assert ros.spin_until(lambda: node.sim.settings['tuning.mode'] == 'optimal')
    path = node._record_path
    node._stop_recording()
    with bags.open_bag(path) as reader:
        stored = {}
        for message in reader.messages(raw=True):
            stored.setdefault(message.topic, []).append(message.message)
    modes = [deserialize_message(d, String).data for d in stored['/tuning/mode']]
    assert [commands.truncated_size(text) for text in modes] == [BIG, 2000, None]
    assert modes[0].endswith('] ' + 'z' * commands.KEEP_BYTES) and modes[2] == 'optimal'
    assert all(len(d) < 2 * commands.KEEP_BYTES for d in stored['/tuning/mode'])
    (forced,) = [deserialize_message(d, Vector3Stamped) for d in stored['/external_force']]
    assert commands.truncated_size(forced.header.frame_id) == 10_000
    assert (forced.vector.x, forced.header.stamp.sec) == (7.0, now[0])


# --- a flood on a recording sim process -------------------------------------------------------

def rss_bytes(pid):
    with open(f'/proc/{pid}/status') as status:
        for line in status:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) * 1024
    raise AssertionError(f'no VmRSS for {pid}')


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


FLOOD_RSS_GROWTH = 30 * 2**20
"""Most the node's RSS may grow over the flood after its first oversized messages, bytes."""


@pytest.mark.slow
@pytest.mark.dds
def test_a_flood_of_1_mb_strings_leaves_the_bag_the_memory_and_the_loop_bounded(tmp_path):
    """
    800 strings of 1 MB on tuning/mode while recording.

    The bag stores each cut (about 1 kB) and the topic at most at its budget; the node's RSS
    stays flat after the first ones (the middleware's buffers grown to the size); the loop
    keeps a rate near a bare rclpy node's (``bench/bench_flood.py --bare``: a subscription to
    tuning/mode and a 100 Hz timer) under the same flood: each rate is its own count of ticks
    against its own clock (the stamps of what it publishes, the counts in them), over the
    flood, so the machine's load weighs on both. The goal is 2x (the bench's); the test asks
    4x: with a load of 10 on two cores the node, which does more per tick, came to 0.49 of the
    bare node's rate once in four runs, and before the bound it was at 0.2-0.3.
    """
    number = 2
    bag_dir = tmp_path / 'bags'
    env = dict(os.environ, ROS_DOMAIN_ID=str(domains.shifted(number)),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
               PYTHONPATH=os.pathsep.join(
                   p for p in (str(REPO), os.environ.get('PYTHONPATH', '')) if p))
    probe = Probe(number)
    bare = subprocess.Popen([sys.executable, str(REPO / 'bench' / 'bench_flood.py'), '--bare'],
                            env=env, stdin=subprocess.DEVNULL)
    with open(tmp_path / 'sim.err', 'w') as err:
        sim = subprocess.Popen(
            [sys.executable, '-m', 'crane_absorber.tools.sim', '--ros-args',
             '-p', 'record.enabled:=true', '-p', f'record.directory:={bag_dir}',
             '-p', 'publish.diagnostics_rate:=10.0', '-p', 'publish.status_period:=0.0'],
            env=env, stdout=subprocess.DEVNULL, stderr=err, stdin=subprocess.DEVNULL)
    try:
        diagnostics = probe.collect(DiagnosticArray, '/diagnostics')
        bare_ticks = probe.collect(Header, '/bare/ticks')
        mode = probe.node.create_publisher(String, '/tuning/mode', COMMAND_QOS)

        def rejected():
            return int(statuses(diagnostics[-1], 'inputs')[1].get('rejected.tuning/mode', 0)) \
                if diagnostics else 0

        def flood(count):
            """Publish; return the node's highest RSS seen meanwhile (every 10th message)."""
            peak = 0
            for i in range(count):
                mode.publish(String(data=text))
                if i % 10 == 0:
                    probe.executor.spin_once(timeout_sec=0.0)
                    peak = max(peak, rss_bytes(sim.pid))
            return peak

        assert probe.spin_until(lambda: sim.poll() is not None or (
            diagnostics and bare_ticks and mode.get_subscription_count() >= 2)), \
            (tmp_path / 'sim.err').read_text()
        text = hardly_compressible(BIG)
        flood(40)                                     # the middleware's buffers grow here
        assert probe.spin_until(lambda: rejected() >= 1)
        rss_start = rss_bytes(sim.pid)
        seen = len(diagnostics)
        assert probe.spin_until(lambda: len(diagnostics) > seen)
        first = diagnostics[-1]
        rss_peak = flood(800)
        seen = len(diagnostics)
        assert probe.spin_until(lambda: len(diagnostics) > seen)
        last = diagnostics[-1]
        rss_peak = max(rss_peak, rss_bytes(sim.pid))
        assert probe.spin_until(lambda: stamp_ns(bare_ticks[-1].stamp) >=
                                stamp_ns(last.header.stamp))       # the bare node's count then
        sim.send_signal(signal.SIGINT)
        assert sim.wait(timeout=60) == 0, (tmp_path / 'sim.err').read_text()
    finally:
        for process in (sim, bare):
            if process.poll() is None:
                process.kill()
                process.wait()
        probe.close()
    print(f'RSS {rss_start / 2**20:.1f} MB, at most {rss_peak / 2**20:.1f} MB over the flood')
    assert rss_peak - rss_start < FLOOD_RSS_GROWTH
    loop = statuses(first, 'simulation')[1], statuses(last, 'simulation')[1]
    ticks = int(loop[1]['ticks']) - int(loop[0]['ticks'])
    span = (stamp_ns(last.header.stamp) - stamp_ns(first.header.stamp)) * 1e-9
    start, end = stamp_ns(first.header.stamp), stamp_ns(last.header.stamp)
    before = [m for m in bare_ticks if stamp_ns(m.stamp) <= start][-1]     # around the flood
    after = [m for m in bare_ticks if stamp_ns(m.stamp) >= end][0]
    bare_rate = (int(after.frame_id) - int(before.frame_id)) / (
        (stamp_ns(after.stamp) - stamp_ns(before.stamp)) * 1e-9)
    print(f'over the flood: the node {ticks / span:.1f} Hz, the bare rclpy node '
          f'{bare_rate:.1f} Hz')
    assert ticks > 0 and ticks / span >= 0.25 * bare_rate
    taken = [int(statuses(report, 'inputs')[1]['rejected.tuning/mode'])
             for report in (first, last)]
    assert taken[1] - taken[0] >= 10                  # the flood reached the node's loop
    (bag,) = bag_dir.iterdir()
    with bags.open_bag(bag) as reader:
        stored = [(m.log_time_ns, len(m.message)) for m in reader.messages(raw=True)
                  if m.topic == '/tuning/mode']
    assert stored and all(size < 2 * commands.KEEP_BYTES for _, size in stored)
    span = (stored[-1][0] - stored[0][0]) * 1e-9
    assert sum(size for _, size in stored) <= BUDGET_BYTES * (span + 1.0)
    result = analysis.analyze_bag(bag).to_dict()
    values = [c['value'] for c in result['commands']['list'] if c['topic'] == '/tuning/mode']
    assert len(values) == len(stored)
    assert {commands.truncated_size(v) for v in values} == {BIG}
    assert all(text.startswith(v.split('] ', 1)[1].rstrip('.')) for v in values)
    assert any('a string of 1000000 bytes' in r['last'] for r in result['rejected']['reports'])
