"""
The live engine never waits (issue 9): background retunes, bounded echoes, honest figures.

Each test injects a retune rule that blocks until the test releases it: a sub-step or a
check that waited for it would hang until the rule's own timeout instead of returning.
"""

import threading

from crane_absorber import tuning
from crane_absorber.errors import ParameterError
from crane_absorber.live import settings as live_settings
from crane_absorber.live.engine import LiveSim
from crane_absorber.live.retune import RetuneGrid, RetuneWorker
import pytest


class BlockedRetune:
    """h1 = 0.5 + 0.1 l, damping 100 + l, computed only once the test releases it."""

    def __init__(self):
        self.release = threading.Event()
        self.lengths = []
        self.threads = set()

    def __call__(self, crane, mode, cable_length):
        self.threads.add(threading.current_thread().name)
        assert self.release.wait(20.0), 'never released'
        self.lengths.append(cable_length)
        return crane.with_absorber(arm_length=0.5 + 0.1 * cable_length,
                                   damping=100.0 + cable_length)


def test_a_mode_switch_never_waits_for_its_retune():
    rule = BlockedRetune()
    sim = LiveSim({'tuning.mass_speed': 10.0}, retune=rule, background=True)
    manual = sim.absorber_state
    sim.submit({'tuning.mode': 'den_hartog'})       # returns: the check does not compute
    sim.run(500)                                     # and neither do the sub-steps
    assert not rule.release.is_set() and rule.lengths == []
    assert sim.settings['tuning.mode'] == 'den_hartog'
    assert sim.absorber_state == manual              # its last tuning, meanwhile
    assert sim.retune_waiting
    rule.release.set()
    assert sim.retune_worker.wait(20.0)
    sim.run(500)
    assert threading.current_thread().name not in rule.threads
    assert sim.absorber_state['arm_length'] == pytest.approx(2.5)
    assert sim.absorber_state['damping'] == pytest.approx(120.0)
    assert not sim.retune_waiting
    sim.close()


def test_a_hoist_queues_its_grid_lengths_ahead_and_follows_them():
    rule = BlockedRetune()
    rule.release.set()
    sim = LiveSim({'tuning.mode': 'den_hartog', 'tuning.mass_speed': 0.5,
                   'tuning.length_step': 0.5, 'hoist.max_speed': 1.0,
                   'hoist.max_acceleration': 1.0}, retune=rule, background=True)
    assert rule.lengths == [20.0]                    # the start waits for its first tuning
    rule.release.clear()
    sim.submit({'hoist.target_length': 22.0})
    sim.run(200)
    rule.release.set()
    assert sim.retune_worker.wait(20.0)
    assert rule.lengths == [20.0, 20.5, 21.0, 21.5, 22.0]    # queued in the hoist's order
    sim.run(int(8.0 / sim.step))
    assert sim.hoist.length == 22.0
    assert sim.absorber_state['arm_length'] == pytest.approx(2.7)
    assert sim.absorber_state['damping'] == pytest.approx(122.0)
    sim.close()


def test_a_failure_found_in_the_background_holds_the_absorber_and_warns():
    def failing(crane, mode, cable_length):
        raise tuning.TuningError('payload.cable_length', cable_length, 'needs l >= 30 m')
    sim = LiveSim(retune=failing, background=True)
    before = sim.absorber_state
    sim.submit({'tuning.mode': 'den_hartog'})
    assert sim.retune_worker.wait(20.0)
    sim.run(100)
    assert sim.absorber_state == before
    assert sim.retune_failures >= 1
    assert 'needs l >= 30 m' in sim.last_retune_error
    # Now that the failure is known, the same switch is refused at once, with the reason.
    sim.submit({'tuning.mode': 'manual'})
    sim.run(1)
    with pytest.raises(ParameterError, match='needs l >= 30 m'):
        sim.submit({'tuning.mode': 'den_hartog'})
    sim.close()


def test_without_background_the_grid_waits_as_before():
    rule = BlockedRetune()
    rule.release.set()
    grid = RetuneGrid(rule)
    assert not grid.background
    sim = LiveSim({'tuning.mode': 'den_hartog'}, retune=rule)
    assert sim.retune_worker is None
    sim.submit({'hoist.target_length': 21.0})
    sim.run(int(6.0 / sim.step))
    assert 21.0 in rule.lengths and not sim.retune_waiting


def test_a_worker_that_crashes_reports_a_failure_not_a_hang():
    def broken(crane, mode, cable_length):
        raise RuntimeError('bug in the rule')
    grid = RetuneGrid(broken, worker=RetuneWorker())
    crane = live_settings.build_crane(live_settings.default_settings())[0]
    grid.prefetch(crane, 'den_hartog', 20.0, 20.0, 0.5, 5.0)
    assert grid.worker.wait(20.0)
    with pytest.raises(ValueError, match='bug in the rule'):
        grid.target(crane, 'den_hartog', 20.0, 0.5, 5.0)
    grid.worker.close()


def test_a_huge_finite_force_is_reported_as_it_is():
    sim = LiveSim()
    with pytest.raises(ParameterError) as caught:
        sim.submit_input('external_force', (1e300, 0.0, 0.0))
    assert '(got 1e+300 N)' in str(caught.value)
    assert 'inf' not in str(caught.value)


def test_string_settings_have_a_maximum_length_and_echoes_are_bounded():
    huge = 'x' * 1_000_000
    with pytest.raises(ParameterError) as caught:
        live_settings.check_value('tuning.mode', huge)
    assert f'at most {live_settings.MAX_STRING_LENGTH} characters' in str(caught.value)
    assert len(str(caught.value)) < 500
    with pytest.raises(ParameterError, match='at most'):
        live_settings.check_value('record.directory', '/' + 'd' * 5000)
    live_settings.check_value('record.directory', '/' + 'd' * 1000)
    sim = LiveSim()
    sim.note_rejection('tuning/mode', 'tuning.mode = ' + huge)
    assert len(sim.last_rejection) < 1000
    assert all(len(reason) < 1000 for reason in sim.last_reasons.values())
    assert sim.rejected['tuning/mode'] == 1
