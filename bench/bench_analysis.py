"""
Analysis time for one hour of telemetry against a plain read of the same bag.

Writes one bag of ``--hours`` of the node's telemetry at its default rates (from
``crane_absorber.live.settings.SETTINGS``: joint_states, the three swing-amplitude topics and
payload/position at ``publish.rate``, markers at ``publish.marker_rate``, diagnostics at
``publish.diagnostics_rate``; commands now and then), then times, round-robin, best of
``--rounds``:

* ``analyze``: :func:`crane_absorber.bags.analysis.analyze_bag` (reading, decoding, envelopes,
  spectra, reduction, hoist profile, commands; no plots), the work behind ``analyze BAG``;
* ``AnyReader raw``: rosbags' ``AnyReader`` iterating every message of the bag (bytes only);
* ``AnyReader JointState``: rosbags reading and deserialising only the JointState topic,
  the least a rosbags-based analysis must do;
* ``BagReader raw``: this package's :class:`crane_absorber.bags.reader.BagReader` iterating
  every message (its own walk through the chunk indexes);
* ``fast reader JointState``: :func:`crane_absorber.bags.fast_reader.read_topics` and
  :func:`crane_absorber.bags.cdr.decode_joint_rows` on the JointState topic, the same job as
  ``AnyReader JointState`` (the speed-up over it is printed; it is the figure quoted in
  :mod:`crane_absorber.bags.fast_reader`).

Ratios are to ``analyze`` in this one run. Goal: one hour analysed in under 20 s.

Run: ``python3 bench/bench_analysis.py [--hours 1] [--rounds 3] [--keep DIR]`` (about two
minutes for one hour, most of it writing the bag).
"""

import argparse
import math
from pathlib import Path
import shutil
import sys
import tempfile
import time

from crane_absorber import bags
from crane_absorber.bags import analysis, cdr, fast_reader
from crane_absorber.live import settings as live_settings
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from visualization_msgs.msg import Marker, MarkerArray

T0 = 1_700_000_000_000_000_000
AMPLITUDE_TOPICS = ('payload/swing_amplitude', 'absorber/swing_amplitude',
                    'baseline/swing_amplitude')


def default_rate(name):
    return float(live_settings.SETTINGS_BY_NAME[name].default)


def markers_template():
    """Return a MarkerArray like the node's: cable, payload, absorber (serialised once)."""
    cable = Marker(ns='cable', id=0, type=Marker.LINE_STRIP,
                   points=[Point(), Point(x=0.5, z=-10.0), Point(x=0.6, z=-11.0)])
    payload = Marker(ns='payload', id=1, type=Marker.SPHERE)
    absorber = Marker(ns='absorber', id=2, type=Marker.SPHERE_LIST,
                      points=[Point(x=0.7, z=-10.5), Point(x=0.4, z=-10.5)])
    arm = Marker(ns='absorber', id=3, type=Marker.LINE_LIST,
                 points=[Point(x=0.6, z=-10.0), Point(x=0.7, z=-10.5)])
    for marker in (cable, payload, absorber, arm):
        marker.header.frame_id = 'suspension'
        marker.scale.x = marker.scale.y = marker.scale.z = 0.2
        marker.color.a = 1.0
    return MarkerArray(markers=[cable, payload, absorber, arm])


def write_hour(path, hours, rate, marker_rate, diagnostics_rate):
    """Write the telemetry bag; return (messages, seconds taken)."""
    started = time.perf_counter()
    seconds = hours * 3600.0
    steps = int(seconds * rate)
    joints = JointState(name=['payload_swing', 'absorber_swing', 'hoist'])
    joints.header.frame_id = 'suspension'
    position = PointStamped()
    position.header.frame_id = 'suspension'
    markers = serialize_message(markers_template())
    marker_every = max(1, int(round(rate / marker_rate))) if marker_rate > 0 else 0
    diagnostics_every = max(1, int(round(rate / diagnostics_rate)))
    wp, wa = 2 * math.pi * 0.16, 2 * math.pi * 0.17
    with bags.BagWriter(path, flush_period=3600.0) as writer:
        writer.add_topic('/joint_states', JointState)
        for name in AMPLITUDE_TOPICS:
            writer.add_topic('/' + name, Float64)
        writer.add_topic('/payload/position', PointStamped)
        writer.add_topic('/markers', MarkerArray)
        writer.add_topic('/diagnostics', DiagnosticArray)
        writer.add_topic('/hoist_length', Float64)
        for step in range(steps):
            t = step / rate
            ns = T0 + int(round(t * 1e9))
            stamp = joints.header.stamp
            stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)
            length = 10.0 + 5.0 * math.sin(2 * math.pi * t / 600.0)
            decay = 0.05 * (1.0 + math.cos(2 * math.pi * t / 300.0))
            joints.position = [decay * math.sin(wp * t), 4 * decay * math.sin(wa * t), length]
            joints.velocity = [decay * wp * math.cos(wp * t), 4 * decay * wa * math.cos(wa * t),
                               5.0 * 2 * math.pi / 600.0 * math.cos(2 * math.pi * t / 600.0)]
            joints.effort = [0.0, 0.0, 0.0]
            writer.write('/joint_states', serialize_message(joints), ns)
            for k, name in enumerate(AMPLITUDE_TOPICS):
                writer.write('/' + name, serialize_message(Float64(data=decay * (1 + k))), ns)
            position.header.stamp = stamp
            position.point.x, position.point.z = length * math.sin(joints.position[0]), -length
            writer.write('/payload/position', serialize_message(position), ns)
            if marker_every and step % marker_every == 0:
                writer.write('/markers', markers, ns)
            if step % diagnostics_every == 0:
                status = DiagnosticStatus(name='crane_absorber: inputs', message='ok', values=[
                    KeyValue(key='rejected_commands', value=str(step // (600 * int(rate)))),
                    KeyValue(key='last_rejection', value='hoist_length: out of range')])
                writer.write('/diagnostics', DiagnosticArray(status=[status]), ns)
            if step % (120 * int(rate)) == 0:
                writer.write('/hoist_length', Float64(data=length), ns)
        count = writer.message_count
    return count, time.perf_counter() - started


def run_analysis(path):
    result = analysis.analyze_bag(path)
    return result.body('payload').samples


def run_anyreader_raw(path):
    from rosbags.highlevel import AnyReader
    count = 0
    with AnyReader([Path(path)]) as reader:
        for _ in reader.messages():
            count += 1
    return count


def run_anyreader_joints(path):
    from rosbags.highlevel import AnyReader
    count = 0
    with AnyReader([Path(path)]) as reader:
        connections = [c for c in reader.connections if c.msgtype == analysis.JOINT_STATE_TYPE]
        for connection, _, raw in reader.messages(connections=connections):
            reader.deserialize(raw, connection.msgtype)
            count += 1
    return count


def run_bagreader_raw(path):
    count = 0
    with bags.open_bag(path) as reader:
        for _ in reader.messages(raw=True):
            count += 1
    return count


def run_fast_reader_joints(path):
    with bags.open_bag(path) as reader:
        topic = next(name for name, info in reader.topics.items()
                     if info.type == analysis.JOINT_STATE_TYPE)
        raw = fast_reader.read_topics(reader, [topic])[topic]
    stamp_ns, _, _ = cdr.decode_joint_rows(raw)
    return stamp_ns.size


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--hours', type=float, default=1.0)
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--keep', metavar='DIR',
                        help='keep (or reuse, if it exists) the bag at DIR')
    args = parser.parse_args(argv)
    rate = default_rate('publish.rate')
    marker_rate = default_rate('publish.marker_rate')
    diagnostics_rate = default_rate('publish.diagnostics_rate')
    scratch = None
    if args.keep:
        path = Path(args.keep)
    else:
        scratch = Path(tempfile.mkdtemp(prefix='bench_analysis_'))
        path = scratch / 'telemetry'
    try:
        if path.exists():
            print(f'reusing {path}')
        else:
            count, took = write_hour(path, args.hours, rate, marker_rate, diagnostics_rate)
            print(f'wrote {count} messages ({args.hours:g} h: telemetry at {rate:g} Hz, '
                  f'markers at {marker_rate:g} Hz, diagnostics at {diagnostics_rate:g} Hz) '
                  f'in {took:.1f} s')
        size = sum(p.stat().st_size for p in path.iterdir()) / 1e6
        print(f'bag: {path}, {size:.1f} MB')
        cases = [('analyze', run_analysis), ('AnyReader raw', run_anyreader_raw),
                 ('AnyReader JointState', run_anyreader_joints),
                 ('BagReader raw', run_bagreader_raw),
                 ('fast reader JointState', run_fast_reader_joints)]
        best = {name: math.inf for name, _ in cases}
        for _ in range(args.rounds):
            for name, function in cases:
                started = time.perf_counter()
                function(path)
                best[name] = min(best[name], time.perf_counter() - started)
        reference = best['analyze']
        print(f'{"case":<22} {"best s":>8} {"ratio to analyze":>17}')
        for name, _ in cases:
            print(f'{name:<22} {best[name]:8.2f} {best[name] / reference:17.2f}')
        speedup = best['AnyReader JointState'] / best['fast reader JointState']
        print(f'fast reader: JointState read and decoded {speedup:.1f} times as fast as '
              f'rosbags AnyReader')
        per_hour = reference / args.hours
        verdict = 'meets' if per_hour < 20.0 else 'misses'
        print(f'analysis: {per_hour:.2f} s per hour of telemetry ({verdict} the 20 s goal)')
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
