"""
Recording throughput: crane_absorber's BagWriter vs mcap-ros2-support vs rosbags.

All three write the same messages (the simulator's default telemetry: JointState, four
Float64 and a PointStamped per 10 ms step, a MarkerArray every 10 steps, a DiagnosticArray
every 100 steps) into a ros2-profile MCAP with zstd-compressed chunks.  Each timing includes
serialising the messages from the writer's own message objects (rclpy messages for ours,
mcap-ros2-support's decoded objects and rosbags dataclasses, converted before the clock
starts).  The
best of five round-robin rounds is printed as messages/s, payload MB/s and time ratios to ours,
all measured in this one run.

Run: ``python3 bench/bench_recorder.py [--steps 3000]`` (well under a minute).
"""

import argparse
from pathlib import Path
import shutil
import sys
import tempfile
import time

from crane_absorber import bags
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from visualization_msgs.msg import Marker, MarkerArray

T0 = 1_700_000_000_000_000_000
DT = 10_000_000
FLOATS = ('payload/swing_amplitude', 'absorber/swing_amplitude', 'baseline/swing_amplitude',
          'hoist/speed')
TYPES = {'joint_states': 'sensor_msgs/msg/JointState',
         'payload/position': 'geometry_msgs/msg/PointStamped',
         'markers': 'visualization_msgs/msg/MarkerArray',
         'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}
TYPES.update(dict.fromkeys(FLOATS, 'std_msgs/msg/Float64'))


def telemetry(steps):
    """Return ``[(topic, log time ns, rclpy message)]`` for ``steps`` 10 ms steps."""
    out = []
    for step in range(steps):
        stamp = T0 + step * DT
        joints = JointState(name=['payload_swing', 'absorber_swing', 'hoist'],
                            position=[0.001 * step, -0.002 * step, 10.0],
                            velocity=[0.1, 0.2, 0.0], effort=[0.0, 0.0, 0.0])
        joints.header.frame_id = 'suspension'
        joints.header.stamp.sec, joints.header.stamp.nanosec = divmod(stamp, 10**9)
        out.append(('joint_states', stamp, joints))
        out += [(name, stamp, Float64(data=step + k / 8)) for k, name in enumerate(FLOATS)]
        position = PointStamped()
        position.header.frame_id = 'suspension'
        position.point.x, position.point.z = 0.01 * step, -10.0
        out.append(('payload/position', stamp, position))
        if step % 10 == 0:
            cable = Marker(ns='cable', type=Marker.LINE_STRIP,
                           points=[Point(), Point(x=0.01 * step, z=-10.0)])
            out.append(('markers', stamp, MarkerArray(markers=[
                cable, Marker(ns='payload', type=Marker.SPHERE),
                Marker(ns='absorber', type=Marker.SPHERE)])))
        if step % 100 == 0:
            status = DiagnosticStatus(name='crane_absorber: sim', message='ok',
                                      values=[KeyValue(key='rtf', value='1.00')])
            out.append(('diagnostics', stamp, DiagnosticArray(status=[status])))
    return out


def write_ours(directory, messages, chunk_size=bags.DEFAULT_CHUNK_SIZE):
    path = directory / 'ours'
    with bags.BagWriter(path, chunk_size=chunk_size, compression='zstd') as writer:
        for topic, type_name in TYPES.items():
            writer.add_topic(topic, type_name)
        for topic, stamp, msg in messages:
            writer.write(topic, msg, stamp)
    return path


def write_recorder(directory, messages):
    """Through the Recorder (queue + writer thread), as the node records; until stop()."""
    from crane_absorber.bags.recorder import Recorder
    recorder = Recorder(queue_size=len(messages) + 1)
    for topic, type_name in TYPES.items():
        recorder.add_topic(topic, type_name)
    path = recorder.start(directory, name='recorder')
    start = time.perf_counter()
    for topic, stamp, msg in messages:
        recorder.record(topic, msg, stamp)
    write_recorder.caller_seconds = time.perf_counter() - start
    stats = recorder.stop()
    if stats.written != len(messages):
        raise RuntimeError(f'recorder wrote {stats.written} of {len(messages)}: {stats}')
    return path


def mcap_ros2_messages(messages):
    """Return the same messages as mcap-ros2-support's own objects (it decodes our bag)."""
    from mcap_ros2.reader import read_ros2_messages
    directory = Path(tempfile.mkdtemp(prefix='bench_recorder_'))
    try:
        path = write_ours(directory, messages)
        return [(m.channel.topic, m.log_time_ns, m.ros_msg)
                for m in read_ros2_messages(str(path / 'ours_0.mcap'))]
    finally:
        shutil.rmtree(directory)


def write_mcap_ros2(directory, messages):
    from mcap_ros2.writer import Writer
    path = directory / 'mcap_ros2.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        schemas = {t: writer.register_msgdef(t, bags.message_definition(t))
                   for t in set(TYPES.values())}
        for topic, stamp, msg in messages:
            writer.write_message(topic, schemas[TYPES[topic]], msg, log_time=stamp)
        writer.finish()
    return path


def rosbags_messages(messages):
    from rosbags.typesys import get_typestore, Stores
    typestore = get_typestore(Stores.ROS2_JAZZY)
    converted = [(topic, stamp, typestore.deserialize_cdr(serialize_message(msg),
                                                          TYPES[topic]))
                 for topic, stamp, msg in messages]
    return typestore, converted


def write_rosbags(directory, prepared):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
    typestore, messages = prepared
    path = directory / 'rosbags'
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        connections = {topic: writer.add_connection(topic, type_name, typestore=typestore)
                       for topic, type_name in TYPES.items()}
        for topic, stamp, msg in messages:
            writer.write(connections[topic], stamp,
                         typestore.serialize_cdr(msg, TYPES[topic]))
    return path


def disk_size(path):
    path = Path(path)
    return path.stat().st_size if path.is_file() else sum(
        p.stat().st_size for p in path.rglob('*') if p.is_file())


def timed(function, argument):
    directory = Path(tempfile.mkdtemp(prefix='bench_recorder_'))
    try:
        start = time.perf_counter()
        path = function(directory, argument)
        elapsed = time.perf_counter() - start
        return elapsed, disk_size(path)
    finally:
        shutil.rmtree(directory)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--steps', type=int, default=3000,
                        help='10 ms telemetry steps to record (default 3000 = 30 s)')
    parser.add_argument('--repeats', type=int, default=5,
                        help='rounds; each round runs every writer once (default 5)')
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        print('ERROR: --steps and --repeats must be >= 1', file=sys.stderr)
        return 1
    messages = telemetry(args.steps)
    payload = sum(len(serialize_message(m)) for _, _, m in messages)
    prepared = rosbags_messages(messages)
    dynamic = mcap_ros2_messages(messages)
    writers = [
        ('crane_absorber BagWriter (64 KiB chunks)', write_ours, messages),
        ('crane_absorber BagWriter (1 MiB chunks)',
         lambda d, m: write_ours(d, m, chunk_size=1 << 20), messages),
        ('crane_absorber Recorder (queue + thread)', write_recorder, messages),
        ('mcap-ros2-support Writer (1 MiB chunks)', write_mcap_ros2, dynamic),
        ('rosbags rosbag2 Writer, MCAP storage', write_rosbags, prepared),
    ]
    # Round robin, best of the rounds: load from other processes hits every writer alike.
    best = {}
    caller = None
    for round_index in range(args.repeats):
        shift = round_index % len(writers)  # rotate the order: no writer always goes first
        for name, function, argument in writers[shift:] + writers[:shift]:
            elapsed, size = timed(function, argument)
            if name not in best or elapsed < best[name][0]:
                best[name] = (elapsed, size)
            if function is write_recorder:
                seconds = write_recorder.caller_seconds
                caller = seconds if caller is None else min(caller, seconds)
    rows = [(name, best[name]) for name, _, _ in writers]
    ours = rows[0][1][0]
    print(f'{len(messages)} messages, {payload / 1e6:.2f} MB of CDR payload '
          f'({args.steps} steps = {args.steps / 100:.0f} s of default telemetry), '
          f'best of {args.repeats}')
    print(f"{'writer':44s} {'msgs/s':>10s} {'MB/s':>7s} {'file kB':>8s} {'time vs ours':>13s}")
    for name, (elapsed, size) in rows:
        print(f'{name:44s} {len(messages) / elapsed:10.0f} {payload / elapsed / 1e6:7.2f} '
              f'{size / 1e3:8.1f} {elapsed / ours:12.2f}x')
    per_message = caller / len(messages)
    per_step = caller / args.steps
    print(f'Recorder.record() on the caller thread: {per_message * 1e6:.1f} us per message, '
          f'{per_step * 1e6:.0f} us per 10 ms step ({per_step / 0.01:.1%} of the step)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
