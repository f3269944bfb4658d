"""
The crane_absorber node in-process, over real DDS (localhost only, one domain per test).

Each test makes a fresh rclpy Context on its own ROS_DOMAIN_ID (10-19, 30, 35-37, 40, 42-44), a
node that subscribes, publishes and calls services the way ``ros2 topic`` / ``ros2 param set``
do, and waits with ``spin_until_future_complete(timeout_sec=...)``. Rates are checked on the
message stamps (median interval), not on the test's own timing.
"""

import collections
import math
import os
from pathlib import Path
import statistics

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from builtin_interfaces.msg import Time  # noqa: E402, I100
from crane_absorber import cases, kernels  # noqa: E402
from crane_absorber.live import settings as live_settings  # noqa: E402
from crane_absorber.live.engine import LiveSim  # noqa: E402
from crane_absorber.live.rig import CraneRig  # noqa: E402
from crane_absorber.ros.node import (  # noqa: E402
    COMMAND_QOS, ConfigError, JOINT_NAMES, LATERAL_JOINT_NAMES, TRAVEL_JOINT_NAMES)
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PointStamped, Twist, Vector3, Vector3Stamped  # noqa: E402
from node_harness import domain  # noqa: E402 (test helper module)
from rcl_interfaces.srv import DescribeParameters  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock as ClockMsg  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64, String  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
TIMEOUT = 10.0
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=50, reliability=ReliabilityPolicy.BEST_EFFORT)


def stamp_s(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def latest_status(diagnostics, section):
    for status in diagnostics[-1].status:
        if status.name.endswith(': ' + section):
            return status, {kv.key: kv.value for kv in status.values}
    raise KeyError(section)


def wait_for_diagnostics(ros, diagnostics, predicate):
    """Wait for a diagnostics message that satisfies predicate(array)."""
    return ros.spin_until(lambda: diagnostics and predicate(diagnostics[-1]))


def status_values(array, section):
    for status in array.status:
        if status.name.endswith(': ' + section):
            return status, {kv.key: kv.value for kv in status.values}
    raise KeyError(section)


# --- topics ------------------------------------------------------------------------------------

@domain(10)
def test_every_topic_at_its_rate_with_its_content(ros):
    joints = ros.collect(JointState, '/joint_states')
    amplitudes = {name: ros.collect(Float64, f'/{name}/swing_amplitude')
                  for name in ('payload', 'absorber', 'baseline')}
    position = ros.collect(PointStamped, '/payload/position')
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics')
    markers = ros.collect(MarkerArray, '/markers')
    node = ros.start(**{'payload.initial_angle': 0.05})
    # Six reports: the median of five periods, so one report delayed by a loaded machine's
    # start-up (seen: 1.33 s) does not decide the rate.
    assert ros.spin_until(lambda: len(diagnostics) >= 6)

    # Rates, from the stamps: joint_states 100 Hz, position 20 Hz, amplitudes and markers
    # 10 Hz, diagnostics 1 Hz.
    def median_period(messages):
        stamps = [stamp_s(m.header.stamp) for m in messages]
        return statistics.median(b - a for a, b in zip(stamps, stamps[1:]))

    assert median_period(joints) == pytest.approx(0.01, rel=0.25)
    assert median_period(position) == pytest.approx(0.05, rel=0.25)
    assert median_period([m.markers[0] for m in markers]) == pytest.approx(0.1, rel=0.25)
    assert median_period(diagnostics) == pytest.approx(1.0, rel=0.25)
    # 10 Hz: a tenth of joint_states, within what a loaded machine's subscriber drops of
    # either (seen: 51 amplitudes beside 412 joint states).
    for name, received in amplitudes.items():
        assert len(received) == pytest.approx(len(joints) / 10, rel=0.3, abs=3), name

    # Content.
    last = joints[-1]
    assert tuple(last.name) == JOINT_NAMES + TRAVEL_JOINT_NAMES
    assert len(last.position) == len(last.velocity) == len(last.effort) == 5
    assert tuple(last.position[3:]) == tuple(last.velocity[3:]) == (0.0, 0.0)   # no travel
    assert last.position[2] == pytest.approx(20.0)
    assert last.velocity[2] == 0.0
    assert all(math.isfinite(v) for v in list(last.position) + list(last.velocity))
    assert abs(last.position[0]) <= 0.05 + 1e-6
    assert amplitudes['payload'][-1].data == pytest.approx(0.05, rel=0.02)
    assert amplitudes['baseline'][-1].data == pytest.approx(0.05, rel=0.02)
    assert amplitudes['absorber'][-1].data > 0.0
    point = position[-1]
    assert point.header.frame_id == 'suspension'
    assert math.hypot(point.point.x, point.point.z) == pytest.approx(20.0)
    assert point.point.z < 0.0 and point.point.y == 0.0
    array = markers[-1]
    assert {m.id for m in array.markers} == {0, 1, 2, 3}
    assert all(m.header.frame_id == 'suspension' for m in array.markers)
    spheres = next(m for m in array.markers if m.id == 2)
    assert len(spheres.points) == 3
    keys = {}
    for status in diagnostics[-1].status:
        assert status.hardware_id == '/crane_absorber'
        keys[status.name.split(': ')[1]] = {kv.key for kv in status.values}
    assert {'simulation', 'inputs', 'amplitude', 'numerics', 'tuning', 'recording'} <= set(keys)
    assert {'real_time_factor_achieved', 'overruns', 'sim_time', 'ticks'} <= keys['simulation']
    assert {'rejected_commands'} <= keys['inputs']
    assert {'limit.payload_amplitude', 'limit.absorber_amplitude'} <= keys['amplitude']
    assert {'divergences', 'state_finite'} <= keys['numerics']
    assert {'state', 'written', 'dropped'} <= keys['recording']
    status, values = latest_status(diagnostics, 'numerics')
    assert status.level == DiagnosticStatus.OK and values['state_finite'] == 'True'
    _, values = latest_status(diagnostics, 'simulation')
    assert float(values['real_time_factor_achieved']) == pytest.approx(1.0, rel=0.3)
    _, before = status_values(diagnostics[-2], 'simulation')
    assert 0 < int(before['ticks']) < int(values['ticks'])     # counted since the start
    assert values['command_inbox'] == ('arrival flags' if kernels.available()
                                       else 'every topic polled every tick')

    # QoS as documented: telemetry reliable, streamed inputs best effort.
    for topic in ('/joint_states', '/diagnostics', '/markers', '/payload/position'):
        infos = [i for i in ros.probe.get_publishers_info_by_topic(topic)
                 if i.node_name == 'crane_absorber']
        assert infos and infos[0].qos_profile.reliability == ReliabilityPolicy.RELIABLE, topic
    for topic, reliability in (('/external_force', ReliabilityPolicy.BEST_EFFORT),
                               ('/suspension/acceleration', ReliabilityPolicy.BEST_EFFORT),
                               ('/hoist_length', ReliabilityPolicy.RELIABLE),
                               ('/tuning/arm_length', ReliabilityPolicy.RELIABLE),
                               ('/tuning/mode', ReliabilityPolicy.RELIABLE)):
        infos = ros.probe.get_subscriptions_info_by_topic(topic)
        assert infos and infos[0].qos_profile.reliability == reliability, topic
    assert node.sim.rejected == {}


@domain(11)
def test_parameters_are_declared_with_descriptors(ros):
    node = ros.start()
    names = [s.name for s in live_settings.settings_for_kind('tri_pendulum')]
    response = ros.call(DescribeParameters, '/crane_absorber/describe_parameters',
                        DescribeParameters.Request(names=names))
    assert len(response.descriptors) == len(names)
    for spec, descriptor in zip(live_settings.settings_for_kind('tri_pendulum'),
                                response.descriptors):
        assert descriptor.name == spec.name
        assert descriptor.description.startswith(spec.description[:20])
        assert descriptor.read_only == spec.read_only
        if spec.value_type is float:
            (span,) = descriptor.floating_point_range
            assert (span.from_value, span.to_value) == (spec.low, spec.high)
            if spec.unit:
                assert f'[{spec.unit}]' in descriptor.description
    assert node.get_parameter('hoist.target_length').value == 20.0


# --- commands ----------------------------------------------------------------------------------

@domain(12)
def test_hoist_by_topic_and_by_the_set_parameters_service(ros):
    joints = ros.collect(JointState, '/joint_states')
    node = ros.start(real_time_factor=10.0, **{'hoist.max_speed': 1.0,
                                               'hoist.max_acceleration': 0.5})
    hoist = ros.publisher(Float64, '/hoist_length')
    assert ros.spin_until(lambda: joints)
    assert ros.spin_until(lambda: hoist.get_subscription_count() > 0)
    hoist.publish(Float64(data=23.0))
    assert ros.spin_until(lambda: joints[-1].position[2] == 23.0 and
                          joints[-1].velocity[2] == 0.0)
    speeds = [abs(m.velocity[2]) for m in joints]
    assert 0.5 < max(speeds) <= 1.0 + 1e-9
    assert node.get_parameter('hoist.target_length').value == 23.0
    lengths = [m.position[2] for m in joints]
    assert all(b >= a - 1e-12 for a, b in zip(lengths, lengths[1:]))   # no overshoot

    (result,) = ros.set_parameters('/crane_absorber', **{'hoist.target_length': 21.5})
    assert result.successful
    assert ros.spin_until(lambda: joints[-1].position[2] == 21.5 and
                          joints[-1].velocity[2] == 0.0)
    assert ros.get_parameter('/crane_absorber', 'hoist.target_length') == 21.5


def counting(counts, name, function):
    """Wrap ``function`` so that every call counts in ``counts[name]``."""
    def wrapper(*args, **kwargs):
        counts[name] += 1
        return function(*args, **kwargs)
    return wrapper


@domain(30)
def test_a_hoist_length_message_is_checked_once_and_rebuilds_nothing(ros, monkeypatch):
    joints = ros.collect(JointState, '/joint_states')
    node = ros.start(real_time_factor=10.0, **{'hoist.max_speed': 2.0,
                                               'hoist.max_acceleration': 1.0})
    hoist = ros.publisher(Float64, '/hoist_length')
    assert ros.spin_until(lambda: joints)
    assert ros.spin_until(lambda: hoist.get_subscription_count() > 0)
    counts = collections.Counter()
    monkeypatch.setattr(LiveSim, 'check', counting(counts, 'LiveSim.check', LiveSim.check))
    monkeypatch.setattr(live_settings, 'check_value',
                        counting(counts, 'check_value', live_settings.check_value))
    monkeypatch.setattr(cases, 'from_fields', counting(counts, 'crane', cases.from_fields))
    monkeypatch.setattr(CraneRig, 'rebuild', counting(counts, 'rebuild', CraneRig.rebuild))
    hoist.publish(Float64(data=22.0))
    assert ros.spin_until(lambda: joints[-1].position[2] == 22.0 and
                          joints[-1].velocity[2] == 0.0)
    # The value alone on arrival, its fit with the other settings at the tick: one each.
    assert counts == {'LiveSim.check': 1, 'check_value': 1}
    assert ros.get_parameter('/crane_absorber', 'hoist.target_length') == 22.0
    assert node.sim.settings['hoist.target_length'] == 22.0
    # The set_parameters service (ros2 param set): one check as well.
    counts.clear()
    (result,) = ros.set_parameters('/crane_absorber', **{'hoist.target_length': 21.0})
    assert result.successful
    assert ros.spin_until(lambda: joints[-1].position[2] == 21.0)
    assert counts == {'LiveSim.check': 1, 'check_value': 1}
    # A rejected message (beyond the hoist limits: a cross check): counted once, nothing
    # queued.
    counts.clear()
    hoist.publish(Float64(data=400.0))
    assert ros.spin_until(lambda: node.sim.rejected['hoist_length'] == 1)
    assert counts == {'LiveSim.check': 1, 'check_value': 1}
    # A value refused on its own (not finite): refused on arrival, never checked further.
    counts.clear()
    hoist.publish(Float64(data=math.nan))
    assert ros.spin_until(lambda: node.sim.rejected['hoist_length'] == 2)
    assert counts == {'check_value': 1}
    assert ros.get_parameter('/crane_absorber', 'hoist.target_length') == 21.0


@domain(13)
def test_tuning_by_topic_and_by_the_set_parameters_service(ros):
    node = ros.start(**{'tuning.mass_speed': 10.0})
    mode = ros.publisher(String, '/tuning/mode')
    arm = ros.publisher(Float64, '/tuning/arm_length')
    assert ros.spin_until(lambda: mode.get_subscription_count() and arm.get_subscription_count())
    mode.publish(String(data='den_hartog'))
    assert ros.spin_until(lambda: node.sim.settings['tuning.mode'] == 'den_hartog')
    assert node.get_parameter('tuning.mode').value == 'den_hartog'
    # The retuned arm length differs from the manual one and is reached (fast mass speed),
    # once the background worker has computed it.
    assert ros.spin_until(lambda: not node.sim.retune_waiting and
                          not node.sim.geometry_moving)
    tuned = node.sim.absorber_state['arm_length']
    from crane_absorber import tuning
    crane = live_settings.build_crane(node.sim.settings)[0]
    assert tuned == pytest.approx(tuning.retune(crane, 'den_hartog', 20.0).absorber.arm_length)

    # In a retune mode the arm length is not set by hand: the topic is rejected with a reason.
    arm.publish(Float64(data=2.9))
    assert ros.spin_until(lambda: node.sim.rejected['tuning/arm_length'] == 1)
    assert 'tuning.mode' in node.sim.last_rejection
    (result,) = ros.set_parameters('/crane_absorber', **{'absorber.arm_length': 2.9})
    assert not result.successful and 'manual' in result.reason

    (result,) = ros.set_parameters('/crane_absorber', **{'tuning.mode': 'manual'})
    assert result.successful
    arm.publish(Float64(data=2.9))
    assert ros.spin_until(lambda: node.get_parameter('absorber.arm_length').value == 2.9)
    assert ros.spin_until(lambda: node.sim.absorber_state['arm_length'] == 2.9)
    (result,) = ros.set_parameters('/crane_absorber', **{'absorber.damping': 250.0})
    assert result.successful
    assert ros.spin_until(lambda: node.sim.absorber_state['damping'] == 250.0)


@domain(14)
def test_every_rejection_path_leaves_the_state_unchanged(ros):
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics')
    node = ros.start(**{'publish.diagnostics_rate': 10.0})
    pubs = {topic: ros.publisher(Float64, topic) for topic in
            ('/hoist_length', '/tuning/arm_length', '/tuning/damping', '/tuning/arm_mass',
             '/tuning/side_arm_length')}
    mode = ros.publisher(String, '/tuning/mode')
    vectors = {topic: ros.publisher(Vector3Stamped, topic, BEST_EFFORT) for topic in
               ('/external_force', '/suspension/acceleration')}
    everything = list(pubs.values()) + list(vectors.values()) + [mode]
    assert ros.spin_until(lambda: all(p.get_subscription_count() for p in everything))
    assert ros.spin_until(lambda: diagnostics)
    before = dict(node.sim.settings)
    params_before = {n: node.get_parameter(n).value for n in before}

    bad_floats = [math.nan, math.inf, -math.inf, -1.0, 1e12]
    expected = {}
    for topic, publisher in pubs.items():
        for value in bad_floats:
            publisher.publish(Float64(data=value))
        expected[topic.lstrip('/')] = len(bad_floats)
    pubs['/hoist_length'].publish(Float64(data=45.0))           # beyond hoist.max_length
    pubs['/tuning/arm_length'].publish(Float64(data=1.5))       # below side_arm_length
    expected['hoist_length'] += 1
    expected['tuning/arm_length'] += 1
    mode.publish(String(data='turbo'))
    expected['tuning/mode'] = 1

    now = node.get_clock().now()
    future = Time(sec=now.seconds_nanoseconds()[0] + 60)
    for topic, publisher in vectors.items():
        for vector in [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (1e12, 0.0, 0.0)]:
            msg = Vector3Stamped()
            msg.vector.x, msg.vector.y, msg.vector.z = vector
            publisher.publish(msg)
        msg = Vector3Stamped()
        msg.header.stamp = future
        msg.vector.x = 1.0
        publisher.publish(msg)
        expected[topic.lstrip('/')] = 4
    assert ros.spin_until(lambda: all(node.sim.rejected[k] == v for k, v in expected.items())), \
        dict(node.sim.rejected)
    for topic in ('external_force', 'suspension/acceleration'):
        assert 'future' in node.sim.last_reasons[topic]

    # Parameters through the service: NaN, wrong type, read-only, unknown, cross-field.
    cases = {
        'payload.mass': math.nan, 'force.frequency': -2.0, 'hoist.max_speed': 5,
        'step': 0.01, 'absorber.kind': 'none', 'absorber.damping_mode': 'sideways',
        'absorber.side_arm_length': 3.0, 'real_time_factor': math.inf, 'use_sim_time': True,
    }
    for name, value in cases.items():
        (result,) = ros.set_parameters('/crane_absorber', **{name: value})
        assert not result.successful, name
        # rclpy's own checks (range, type, read-only) come first; they name the value or type.
        assert name in result.reason or 'type' in result.reason, (name, result.reason)
        assert 'restart' in result.reason or name != 'use_sim_time', result.reason
        assert node.sim.rejected[name] == 1, name
    results = ros.set_parameters('/crane_absorber', **{'payload.mas': 1.0})
    assert not results[0].successful

    # Everything is as before, and the diagnostics say what happened.
    ros.spin_for(0.3)
    assert node.sim.settings == before
    assert {n: node.get_parameter(n).value for n in before} == params_before
    assert node.sim.inputs == {'external_force': (0.0, 0.0),
                               'suspension_acceleration': (0.0, 0.0)}
    total = sum(expected.values()) + len(cases)
    assert wait_for_diagnostics(ros, diagnostics, lambda a: int(
        status_values(a, 'inputs')[1]['rejected_commands']) == total)
    _, values = status_values(diagnostics[-1], 'inputs')
    for source, count in expected.items():
        assert values[f'rejected.{source}'] == str(count)
    _, values = status_values(diagnostics[-1], 'numerics')
    assert values['state_finite'] == 'True' and values['divergences'] == '0'


@domain(15)
def test_divergence_resets_to_a_safe_state_with_an_error(ros):
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics')
    joints = ros.collect(JointState, '/joint_states')
    node = ros.start(**{'publish.diagnostics_rate': 10.0, 'hoist.target_length': 24.0})
    force = ros.publisher(Vector3Stamped, '/external_force', BEST_EFFORT)
    assert ros.spin_until(lambda: force.get_subscription_count() and joints)
    msg = Vector3Stamped()
    msg.vector.x = 9e5                      # accepted (below limits.external_force) but wild
    force.publish(msg)
    assert wait_for_diagnostics(
        ros, diagnostics,
        lambda a: status_values(a, 'numerics')[0].level == DiagnosticStatus.ERROR)
    status, values = status_values(diagnostics[-1], 'numerics')
    assert values['divergences'] == '1'
    assert 'diverged' in status.message
    assert node.sim.inputs['external_force'] == (0.0, 0.0)
    length = node.sim.hoist.length
    assert ros.spin_until(lambda: node.get_parameter('hoist.target_length').value == length)
    assert 20.0 < length < 24.0
    count = len(joints)
    assert ros.spin_until(lambda: len(joints) > count + 5)
    assert all(abs(v) < 0.05 for v in joints[-1].position[:2])
    assert joints[-1].position[2] == length


# --- services ----------------------------------------------------------------------------------

@domain(16)
def test_reset_lock_and_record_services(ros, tmp_path):
    joints = ros.collect(JointState, '/joint_states')
    node = ros.start(real_time_factor=5.0, **{'force.amplitude': 3000.0,
                                              'record.directory': str(tmp_path)})
    assert ros.spin_until(lambda: node.sim.t > 5.0)

    response = ros.call(SetBool, '/absorber/lock', SetBool.Request(data=True))
    assert response.success, response.message
    assert node.get_parameter('absorber.locked').value is True
    assert ros.spin_until(lambda: node.sim.settings['absorber.locked'])
    relative = node.sim.state[1] - node.sim.state[0]
    t = node.sim.t
    assert ros.spin_until(lambda: node.sim.t > t + 2.0)
    assert node.sim.state[1] - node.sim.state[0] == pytest.approx(relative, abs=1e-9)
    assert ros.call(SetBool, '/absorber/lock', SetBool.Request(data=False)).success

    response = ros.call(SetBool, '/record', SetBool.Request(data=True))
    assert response.success, response.message
    assert node.get_parameter('record.enabled').value is True
    hoist = ros.publisher(Float64, '/hoist_length')
    assert ros.spin_until(lambda: hoist.get_subscription_count())
    hoist.publish(Float64(data=21.0))
    count = len(joints)
    assert ros.spin_until(lambda: len(joints) > count + 20)
    again = ros.call(SetBool, '/record', SetBool.Request(data=True))
    assert again.success                     # already recording: nothing changes
    response = ros.call(SetBool, '/record', SetBool.Request(data=False))
    assert response.success, response.message
    bags = list(tmp_path.iterdir())
    assert len(bags) == 1 and (bags[0] / 'metadata.yaml').is_file()
    from crane_absorber.bags import open_bag
    with open_bag(bags[0]) as bag:
        topics = bag.topics
        assert {'/joint_states', '/payload/swing_amplitude', '/absorber/swing_amplitude',
                '/baseline/swing_amplitude', '/payload/position', '/markers',
                '/hoist_length'} <= set(topics)
        assert topics['/joint_states'].message_count >= 20
        assert topics['/hoist_length'].message_count == 1
        assert topics['/joint_states'].offered_qos_profiles[0]['reliability'] == 'reliable'

    response = ros.call(Trigger, '/reset', Trigger.Request())
    assert response.success
    count = len(joints)
    assert ros.spin_until(lambda: len(joints) > count)
    assert node.sim.t < 5.0
    assert joints[-1].position[2] < 20.5          # back at the initial cable length
    assert node.sim.settings['hoist.target_length'] == 21.0   # settings are kept

    # A directory that cannot be made refuses the recording, with the reason.
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    (result,) = ros.set_parameters('/crane_absorber',
                                   **{'record.directory': str(blocker / 'bags')})
    assert result.successful
    response = ros.call(SetBool, '/record', SetBool.Request(data=True))
    assert not response.success
    assert str(blocker) in response.message
    assert node.get_parameter('record.enabled').value is False
    assert node.sim.rejected['record'] == 1


# --- time ----------------------------------------------------------------------------------

@domain(18)
def test_sim_time_is_deterministic_and_namespaces_do_not_interfere(ros):
    names = ('/a', '/b', '/c')
    joints = {ns: ros.collect(JointState, f'{ns}/joint_states') for ns in names}
    for ns in names:
        ros.start(namespace=ns, use_sim_time=True, **{'payload.initial_angle': 0.02})
    clock = ros.publisher(ClockMsg, '/clock')
    assert ros.spin_until(lambda: clock.get_subscription_count() >= 3)
    now = [100.0]

    def tick():       # a clock source repeats its time until it moves on
        clock.publish(ClockMsg(clock=Time(sec=int(now[0]),
                                          nanosec=int(round((now[0] % 1) * 1e9)))))

    ros.probe.create_timer(0.05, tick)
    for k in range(40):
        t = now[0] = 100.0 + 0.1 * k
        tick()
        assert ros.spin_until(lambda: all(
            m and abs(stamp_s(m[-1].header.stamp) - t) < 1e-6 for m in joints.values())), k
        if k == 10:
            for ns in names:
                target = 21.0 if ns != '/c' else 22.0
                results = ros.set_parameters(f'{ns}/crane_absorber', **{
                    'hoist.target_length': target, 'force.amplitude': 2000.0})
                assert all(r.successful for r in results)

    def trajectory(ns):
        return [(stamp_s(m.header.stamp), tuple(m.position), tuple(m.velocity))
                for m in joints[ns]]

    a, b, c = (trajectory(ns) for ns in names)
    assert a == b
    assert a != c
    assert a[-1][1][2] > 20.0 and c[-1][1][2] > a[-1][1][2]
    # The simulated time follows the external clock: 0.1 s per clock step.
    node = ros.nodes[0]
    assert node.sim.t == pytest.approx(3.9, abs=node.sim.step)


@domain(17)
def test_publish_clock_makes_the_sim_the_time_source(ros):
    clocks = ros.collect(ClockMsg, '/clock')
    joints = ros.collect(JointState, '/joint_states')
    node = ros.start(publish_clock=True, as_fast_as_possible=True)
    assert ros.spin_until(lambda: len(clocks) > 20 and len(joints) > 20)
    times = [stamp_s(m.clock) for m in clocks]
    assert all(b > a for a, b in zip(times, times[1:]))
    stamps = {stamp_s(m.header.stamp) for m in joints}
    assert stamps <= set(times)
    # As fast as possible: simulated time runs ahead of wall time.
    assert ros.spin_until(lambda: node.sim.t > 30.0, timeout=20.0)
    span = node.sim.t
    assert times[-1] <= span


# --- configuration --------------------------------------------------------------------------

@domain(19)
def test_invalid_parameters_fail_at_declaration_with_the_name(ros, tmp_path):
    with pytest.raises(ConfigError, match='payload.mass'):
        ros.start(**{'payload.mass': -3.0})
    with pytest.raises(ConfigError, match='absorber.arm_length'):
        ros.start(**{'absorber.arm_length': 1.0})
    with pytest.raises(ConfigError, match='hoist.max_speed'):
        ros.start(**{'hoist.max_speed': 1})
    with pytest.raises(ConfigError, match='publish_clock'):
        ros.start(publish_clock=True, use_sim_time=True)
    with pytest.raises(ConfigError, match='tuning.mode'):
        ros.start(**{'absorber.kind': 'cable', 'tuning.mode': 'optimal'})


@pytest.mark.parametrize('name', ['default', 'case1', 'case2', 'case3', 'payload_only', 'spatial',
                                  'spatial_two_units'])
def test_config_files_are_valid(name):
    from crane_absorber.tools import sim
    params = sim.load_config(REPO / 'config' / f'{name}.yaml')
    settings = live_settings.complete_settings(params)
    live = LiveSim(settings)
    live.run(400)
    assert all(math.isfinite(v) for v in live.state)
    assert set(params) == {s.name for s in live_settings.settings_for_kind(
        settings['absorber.kind'])}, 'config files document every setting'


def test_interface_doc_lists_every_parameter_topic_and_service():
    text = (REPO / 'docs' / 'ros_interface.md').read_text()
    for spec in live_settings.SETTINGS:
        assert f'| `{spec.name}` |' in text, spec.name
    for name in ('joint_states', 'payload/swing_amplitude', 'absorber/swing_amplitude',
                 'baseline/swing_amplitude', 'payload/position', 'diagnostics', 'markers',
                 'hoist_length', 'tuning/mode', 'external_force', 'suspension/acceleration',
                 'suspension/cmd_vel', 'suspension/position', 'reset', 'absorber/lock',
                 'record'):
        assert f'| `{name}` |' in text, name


# --- the loop never waits (issue 9) -----------------------------------------------------------

class BlockedRetune:
    """A retune rule that answers only once released (or after its own timeout)."""

    def __init__(self, timeout=120.0):         # bounds a hang only: the test releases it
        import threading
        self.release = threading.Event()
        self.timeout = timeout
        self.calls = 0

    def __call__(self, crane, mode, cable_length, start=None):
        self.calls += 1
        self.release.wait(self.timeout)
        return crane.with_absorber(arm_length=0.5 + 0.1 * cable_length,
                                   damping=100.0 + cable_length)


@domain(35)
def test_a_mode_switch_returns_at_once_and_the_loop_keeps_its_rate(ros, monkeypatch):
    from crane_absorber.live import retune
    rule = BlockedRetune()
    monkeypatch.setattr(retune, 'default_retune', rule)
    monkeypatch.setattr(retune, 'CHILD_PROCESS', False)   # the rule cannot leave the process
    joints = ros.collect(JointState, '/joint_states')
    node = ros.start(**{'tuning.mass_speed': 10.0})
    manual = node.sim.absorber_state
    assert ros.spin_until(lambda: joints)
    (result,) = ros.set_parameters('/crane_absorber', **{'tuning.mode': 'optimal'})
    assert result.successful
    assert not rule.release.is_set()
    count = len(joints)
    assert ros.spin_until(lambda: len(joints) >= count + 20)
    assert not rule.release.is_set()           # the telemetry flowed while it computed
    assert node.sim.settings['tuning.mode'] == 'optimal'
    assert node.sim.absorber_state == manual    # its last tuning meanwhile
    assert node.sim.retune_waiting
    rule.release.set()
    assert ros.spin_until(lambda: not node.sim.retune_waiting and
                          not node.sim.geometry_moving)
    assert node.sim.absorber_state['arm_length'] == pytest.approx(2.5)
    assert node.sim.absorber_state['damping'] == pytest.approx(120.0)


@domain(36)
def test_a_command_flood_is_coalesced_and_the_last_command_wins(ros):
    node = ros.start(**{'hoist.max_speed': 2.0, 'hoist.max_acceleration': 1.0})
    hoist = ros.publisher(Float64, '/hoist_length')
    assert ros.spin_until(lambda: hoist.get_subscription_count() > 0)
    counts = collections.Counter()
    node._record_input = counting(counts, 'received', node._record_input)
    node._set = counting(counts, 'set', node._set)
    node.sim.run = counting(counts, 'tick', node.sim.run)
    for i in range(2000):
        hoist.publish(Float64(data=21.0 + 0.5 * (i % 2)))
    hoist.publish(Float64(data=23.0))
    assert ros.spin_until(lambda: node.sim.pending['hoist.target_length'] == 23.0)
    assert node.get_parameter('hoist.target_length').value == 23.0
    assert counts['set'] <= counts['tick'] + 1          # at most one per topic and tick
    assert counts['set'] < counts['received']
    assert node.sim.rejected['hoist_length'] == 0


@domain(40)
def test_commands_are_taken_by_the_tick_not_run_by_the_executor(ros):
    """A burst between two ticks costs the tick at most the topic's depth; the last wins."""
    node = ros.start()
    assert not [s for s in node.subscriptions if s.topic_name.endswith('hoist_length')]
    assert ros.spin_until(lambda: [
        info.node_name for info in ros.probe.get_subscriptions_info_by_topic('/hoist_length')
    ] == ['crane_absorber'])                       # the graph shows it under the node
    hoist = ros.publisher(Float64, '/hoist_length')
    assert ros.spin_until(lambda: hoist.get_subscription_count() > 0)
    node._timer.cancel()                           # no tick takes anything meanwhile
    for i in range(500):
        hoist.publish(Float64(data=21.0 + 0.5 * (i % 2)))
    hoist.publish(Float64(data=23.0))
    ros.spin_until(lambda: False, timeout=1.0)     # delivery into the node's history
    taken = node._subs['hoist_length']
    assert taken.taken == 0
    node._tick()
    depth = COMMAND_QOS.depth
    assert 0 < taken.taken <= depth, taken.taken
    assert node.get_parameter('hoist.target_length').value == 23.0
    node._tick()
    assert taken.taken <= depth                     # nothing else was waiting


@domain(42)
def test_cmd_vel_moves_the_trolley_and_bridge_and_a_bad_speed_changes_nothing(ros):
    positions = ros.collect(PointStamped, '/suspension/position')
    node = ros.start(**{'travel.command_timeout': 0.3})
    drive = ros.publisher(Twist, '/suspension/cmd_vel')
    assert ros.spin_until(lambda: drive.get_subscription_count() > 0 and positions)
    assert positions[-1].header.frame_id == 'crane'
    assert (positions[-1].point.x, positions[-1].point.y) == (0.0, 0.0)
    drive.publish(Twist(linear=Vector3(x=math.nan, y=0.5)))
    assert ros.spin_until(lambda: node.sim.rejected['suspension/cmd_vel'] == 1)
    assert 'suspension/cmd_vel.linear.x = nan' in node.sim.last_reasons['suspension/cmd_vel']
    assert not node.sim.travel.moving
    drive.publish(Twist(linear=Vector3(x=0.4, y=-0.2)))
    assert ros.spin_until(lambda: node.sim.travel.velocity[0] > 0.1)
    assert ros.spin_until(lambda: not node.sim.travel.moving)     # the command timed out
    last = positions[-1].point
    assert last.x > 0.0 and last.y < 0.0
    assert node.sim.travel.timeouts == 1
    assert node.sim.rejected['suspension/cmd_vel'] == 1


@domain(37)
def test_rejections_are_bounded_and_rate_limited_per_topic(ros):
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics')
    node = ros.start(**{'publish.diagnostics_rate': 10.0})
    warnings = []
    logger = node.get_logger()
    warning = logger.warning

    def keep(message, **kwargs):
        warnings.append(message)
        return warning(message, **kwargs)
    logger.warning = keep
    mode = ros.publisher(String, '/tuning/mode')
    assert ros.spin_until(lambda: mode.get_subscription_count() > 0)
    mode.publish(String(data='x' * 1_000_000))
    for i in range(30):
        mode.publish(String(data=f'bad{i}'))
        ros.spin_for(0.01)
    assert ros.spin_until(lambda: node.sim.rejected['tuning/mode'] == 31), node.sim.rejected
    rejected = [w for w in warnings if w.startswith('rejected tuning/mode')]
    assert 1 <= len(rejected) <= 2, rejected
    assert all(len(w) < 1000 for w in rejected)
    assert 'at most 1024 characters' in rejected[0]
    assert wait_for_diagnostics(ros, diagnostics, lambda a: status_values(
        a, 'inputs')[1]['rejected.tuning/mode'] == '31')
    assert all(len(status.message) < 1000 and all(len(kv.value) < 1000 for kv in status.values)
               for status in diagnostics[-1].status)
    assert node.sim.settings['tuning.mode'] == 'manual'


# --- the spatial model (issue 11 item 5) --------------------------------------------------------

def median_period(messages):
    stamps = [stamp_s(m.header.stamp) for m in messages]
    return statistics.median(b - a for a, b in zip(stamps, stamps[1:]))


@domain(43)
def test_a_spatial_sim_takes_wind_from_45_degrees_and_travel_and_publishes_both_sways(ros):
    joints = ros.collect(JointState, '/joint_states')
    position = ros.collect(PointStamped, '/payload/position')
    suspension = ros.collect(PointStamped, '/suspension/position')
    axes = {name: ros.collect(Vector3Stamped, f'/{name}/swing_amplitude_axes')
            for name in ('payload', 'baseline')}
    radius = ros.collect(Float64, '/payload/swing_amplitude')
    markers = ros.collect(MarkerArray, '/markers')
    node = ros.start(**{'model.spatial': True, 'force.heading': math.pi / 4,
                        'force.amplitude': 3000.0, 'payload.initial_angle': 0.02,
                        'travel.command_timeout': 0.0})
    drive = ros.publisher(Twist, '/suspension/cmd_vel')
    assert ros.spin_until(lambda: drive.get_subscription_count() > 0 and len(joints) >= 100)
    # The first second, the wind alone (from rest, 0.02 rad along x): at resonance the forced
    # swing grows as sin(wt) - wt cos(wt) > 0 for wt < 4.49 in both axes, and the start along
    # x stays positive for a quarter period (2.2 s): x and y in phase. Once the trolley and the
    # bridge travel (other accelerations along x and y) and the unit damps x only, any window
    # may show them out of phase.
    wind_only = list(joints[:100])
    drive.publish(Twist(linear=Vector3(x=0.4, y=0.3)))
    assert ros.spin_until(lambda: node.sim.travel.trolley.speed > 0.0 and
                          node.sim.travel.bridge.speed > 0.0)
    assert ros.spin_until(lambda: len(joints) > 300 and len(axes['baseline']) > 5 and
                          markers)
    assert median_period(joints[-200:]) == pytest.approx(0.01, rel=0.25)       # 100 Hz
    last = joints[-1]
    # One unit: no absorber_swing_lateral (not a joint of the crane's URDF).
    assert tuple(last.name) == JOINT_NAMES + LATERAL_JOINT_NAMES[:1] + TRAVEL_JOINT_NAMES
    assert len(last.position) == len(last.velocity) == len(last.effort) == 6
    assert last.position[4] > 0.0 and last.position[5] > 0.0       # trolley and bridge
    assert last.velocity[4] > 0.0 and last.velocity[5] > 0.0
    # Both sway angles move: the wind at 45 deg and the travel along +x and +y.
    lateral = [m.position[3] for m in joints[-200:]]
    swing = [m.position[0] for m in joints[-200:]]
    assert max(map(abs, lateral)) > 1e-3 and max(map(abs, swing)) > 1e-3
    assert sum(m.position[0] * m.position[3] for m in wind_only) > 0.0    # in phase
    assert suspension[-1].point.x > 0.0 and suspension[-1].point.y > 0.0
    point = position[-1].point
    assert math.sqrt(point.x ** 2 + point.y ** 2 + point.z ** 2) == pytest.approx(20.0)
    assert point.y != 0.0 and point.z < 0.0
    vector = axes['payload'][-1].vector
    assert vector.x > 0.0 and vector.y > 0.0 and vector.z == 0.0
    assert axes['baseline'][-1].vector.y > 0.0
    assert axes['payload'][-1].header.frame_id == 'suspension'
    assert radius[-1].data >= max(vector.x, vector.y) * (1.0 - 1e-9)
    spheres = next(m for m in markers[-1].markers if m.id == 2)
    assert len(spheres.points) == 3 and any(p.y != 0.0 for p in spheres.points)


@domain(44)
def test_spatial_inputs_along_y_act_and_the_lock_is_refused_with_the_reason(ros):
    node = ros.start(**{'model.spatial': True, 'force.amplitude': 0.0,
                        'payload.damping': 2.0e6})
    force = ros.publisher(Vector3Stamped, '/external_force', BEST_EFFORT)
    assert ros.spin_until(lambda: force.get_subscription_count() > 0)
    weight = 5000.0 * 9.81 + 3 * 300.0 * 9.81
    force.publish(Vector3Stamped(vector=Vector3(y=0.05 * weight)))
    assert ros.spin_until(lambda: node.sim.inputs['external_force'][1] > 0.0)
    # Pushed towards +y (REP 103): the lateral sway settles at +atan(0.05).
    assert ros.spin_until(lambda: abs(node.sim.telemetry().payload_lateral -
                                      math.atan(0.05)) < 1e-3)
    assert node.sim.telemetry().payload_y > 0.0
    before = node.sim.settings['absorber.locked']
    response = ros.call(SetBool, '/absorber/lock', SetBool.Request(data=True))
    assert not response.success
    assert 'absorber.locked' in response.message
    assert 'spatial model has no locked absorber' in response.message
    assert node.sim.settings['absorber.locked'] is before is False and not node.sim.locked
    assert ros.get_parameter('/crane_absorber', 'absorber.locked') is False
    (result,) = ros.set_parameters('/crane_absorber', **{'force.heading': 99.0})
    assert not result.successful and 'force.heading' in result.reason


@domain(44)
def test_the_planar_node_publishes_its_axis_amplitudes_along_x_only(ros):
    joints = ros.collect(JointState, '/joint_states')
    axes = ros.collect(Vector3Stamped, '/payload/swing_amplitude_axes')
    radius = ros.collect(Float64, '/payload/swing_amplitude')
    node = ros.start(**{'payload.initial_angle': 0.05})
    assert ros.spin_until(lambda: len(axes) > 3 and len(radius) > 3)
    assert tuple(joints[-1].name) == JOINT_NAMES + TRAVEL_JOINT_NAMES and not node.sim.spatial
    assert axes[-1].vector.y == 0.0 and axes[-1].vector.x == pytest.approx(0.05, rel=0.02)
    (result,) = ros.set_parameters('/crane_absorber', **{'force.heading': 0.5})
    assert not result.successful and 'model.spatial false' in result.reason
