"""
The time axis of a recording (crane_absorber.bags.timebase) through load, analyze and the tool.

The bags are runs at real_time_factor 5 (test/sim_time_bag.py) carrying the simulated time in
one way (``/clock``, the JointState header stamps, the ``simulation`` diagnostics) or not at
all.
"""

import contextlib
import io
import json
import math

from crane_absorber import bags
from crane_absorber.bags import analysis, timebase
import numpy as np
import pytest

pytest.importorskip('rclpy.serialization')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
from rosgraph_msgs.msg import Clock  # noqa: E402,I100
from sensor_msgs.msg import JointState  # noqa: E402,I100
from sim_time_bag import (  # noqa: E402,I100
    COMMAND_AT, RATE, RTF, SIM0_NS, SIM_DURATION, sim_ns, WALL0_NS, wall_ns, write_run,
)
import synthetic_bag as syn  # noqa: E402,I100


def payload_frequency(result):
    return result.body('payload').dominant[0].frequency


@pytest.mark.parametrize('source, options', [
    ('clock', {'clock': True}),
    ('header', {'header': 'sim'}),
    ('diagnostics', {'diagnostics': True, 'rtf_value': '5'}),
])
def test_each_source_puts_the_analysis_in_simulated_time(tmp_path, source, options):
    path = write_run(tmp_path / source, **options)
    telemetry = analysis.load(path)
    assert telemetry.time.source == source and telemetry.time_base == 'sim'
    assert telemetry.time.differs and telemetry.time.rate == pytest.approx(RTF, rel=1e-6)
    np.testing.assert_allclose(telemetry.joints.t, np.arange(telemetry.joints.t.size) / RATE,
                               atol=1e-6)
    assert telemetry.duration == pytest.approx(SIM_DURATION, abs=1e-6)
    (command,) = telemetry.commands
    assert command.t == pytest.approx(COMMAND_AT, abs=1e-6)
    assert telemetry.amplitudes['payload'].t[-1] == pytest.approx(SIM_DURATION, abs=1e-6)
    result = analysis.analyze(telemetry)
    assert payload_frequency(result) == pytest.approx(syn.PAYLOAD_FREQUENCY, rel=1e-3)
    # The hoist ramp (0.5 m/s of simulated time from 20 s) is found in simulated time.
    (move,) = result.hoist.moves
    assert move[0] == pytest.approx(syn.RAMP_START, abs=2 / RATE)
    assert result.hoist.max_speed == pytest.approx(syn.HOIST_SPEED)
    assert result.body('payload').envelope_window == pytest.approx(
        1 / syn.PAYLOAD_FREQUENCY, rel=1e-3)
    assert any(note.startswith('time: simulated, from') and 'x5' in note
               for note in result.notes), result.notes
    document = result.to_dict()
    assert document['time']['source'] == source
    assert document['time']['log_duration'] == pytest.approx(SIM_DURATION / RTF, abs=1e-6)


def test_the_order_of_the_sources_is_clock_then_header_then_diagnostics(tmp_path):
    both = analysis.load(write_run(tmp_path / 'all', clock=True, header='sim',
                                   diagnostics=True))
    assert both.time.source == 'clock'
    no_clock = analysis.load(write_run(tmp_path / 'two', header='sim', diagnostics=True))
    assert no_clock.time.source == 'header'
    # Stamps equal to the log times carry no simulated time: the diagnostics are used.
    wall = analysis.load(write_run(tmp_path / 'wall', header='wall', diagnostics=True))
    assert wall.time.source == 'diagnostics'


def test_sources_that_disagree_are_noted(tmp_path):
    path = tmp_path / 'disagree'
    with bags.BagWriter(path, flush_period=3600.0) as writer:
        writer.add_topic('/joint_states', JointState)
        writer.add_topic('/clock', Clock)
        for i in range(200):
            t = i / RATE
            writer.write('/joint_states', syn.joint_state(t, sim_ns(2 * t)), wall_ns(t))
            writer.write('/clock', Clock(clock=syn.stamp(sim_ns(t))), wall_ns(t))
    telemetry = analysis.load(path)
    assert telemetry.time.source == 'clock'
    assert any('time sources disagree' in note for note in telemetry.notes), telemetry.notes


def test_without_any_simulated_time_the_bag_says_its_time_base_is_not_established(tmp_path):
    for header in ('zero', 'wall'):
        path = write_run(tmp_path / header, header=header)
        result = analysis.analyze_bag(path)
        assert result.time.source == 'log' and not result.time.established
        assert payload_frequency(result) == pytest.approx(RTF * syn.PAYLOAD_FREQUENCY,
                                                          rel=1e-3)
        assert any(note.startswith('time base not established') for note in result.notes)
        with pytest.raises(analysis.AnalysisError, match='no simulated time'):
            analysis.load(path, time_base='sim')
    # A status without sim_time still shows that the run was simulated.
    path = write_run(tmp_path / 'rtf_only', diagnostics='rtf only', rtf_value='5')
    telemetry = analysis.load(path)
    assert not telemetry.time.established


def test_a_bag_of_another_robot_without_simulated_time_gets_no_note(tmp_path):
    path = tmp_path / 'robot'
    with bags.BagWriter(path) as writer:
        writer.add_topic('/joint_states', JointState)
        for i in range(40):
            msg = JointState(name=['elbow'], position=[math.sin(i / 5)])
            msg.header.stamp = syn.stamp(wall_ns(i / 10))
            writer.write('/joint_states', msg, wall_ns(i / 10))
    telemetry = analysis.load(path)
    assert telemetry.time.source == 'log' and telemetry.time.established
    assert not any('time' in note for note in telemetry.notes), telemetry.notes


def test_log_and_header_can_be_forced(tmp_path):
    path = write_run(tmp_path / 'clock', clock=True, header='sim')
    forced = analysis.analyze_bag(path, time_base='log')
    assert forced.time_base == 'log' and forced.duration == pytest.approx(SIM_DURATION / RTF)
    assert payload_frequency(forced) == pytest.approx(RTF * syn.PAYLOAD_FREQUENCY, rel=1e-3)
    assert any(note.startswith('log time as asked') for note in forced.notes), forced.notes
    header = analysis.load(path, time_base='header')
    assert header.time_base == 'header'
    assert header.duration == pytest.approx(SIM_DURATION, abs=1e-6)
    zero = analysis.load(write_run(tmp_path / 'zero', header='zero'), time_base='header')
    assert zero.time_base == 'log'
    assert any('header stamps are zero' in note for note in zero.notes)
    with pytest.raises(analysis.AnalysisError, match='time_base must be one of'):
        analysis.load(path, time_base='wall')


def test_a_sim_time_that_jumps_back_is_not_used(tmp_path):
    path = tmp_path / 'reset'
    with bags.BagWriter(path, flush_period=3600.0) as writer:
        writer.add_topic('/joint_states', JointState)
        writer.add_topic('/clock', Clock)
        for i in range(200):
            t = i / RATE
            writer.write('/joint_states', syn.joint_state(t, wall_ns(t)), wall_ns(t))
            reset = t if i < 100 else t - 5.0        # a reset half way
            writer.write('/clock', Clock(clock=syn.stamp(sim_ns(reset))), wall_ns(t))
    telemetry = analysis.load(path)
    assert telemetry.time.source == 'log' and not telemetry.time.established
    assert any('/clock jumps back' in note for note in telemetry.notes)


def test_a_single_report_uses_its_real_time_factor():
    reports = timebase.SimulationReports(np.array([WALL0_NS + 10**9]), np.array([SIM0_NS]),
                                         ['5'], 1)
    axis = timebase.choose('auto', WALL0_NS, WALL0_NS + 4 * 10**9, reports=reports)
    assert axis.source == 'diagnostics' and axis.rate == pytest.approx(5.0)
    assert axis.ns(WALL0_NS + 2 * 10**9) == SIM0_NS + 5 * 10**9


def run(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = analyze_tool.main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()


def test_the_tool_says_which_time_it_uses(tmp_path):
    path = write_run(tmp_path / 'diagnostics', diagnostics=True)
    status, out, err = run(path)
    assert status == 0, err
    first = out.splitlines()[0]
    assert '60.00 s (time: simulated, from the simulation diagnostics' in first, first
    assert 'x5' in first
    status, out, err = run(path, '--json')
    assert status == 0, err
    document = json.loads(out)
    assert document['duration'] == pytest.approx(SIM_DURATION, abs=1e-6)
    assert document['time']['base'] == 'sim' and document['time']['differs_from_log']
    assert any(n.startswith('time: simulated') for n in document['notes'])
    status, out, err = run(path, '--time', 'log', '--json')   # the old spelling
    assert status == 0, err
    assert json.loads(out)['time_base'] == 'log'
    status, out, err = run(write_run(tmp_path / 'none'), '--time-base', 'sim')
    assert status == 1 and err.startswith('ERROR: no simulated time'), err
