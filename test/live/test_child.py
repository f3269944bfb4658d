"""
The retune child process (issue 9 item 2): tuning searches off the live process's GIL.

The child computes exactly what the thread would, raises what the function raised, survives
its own death (a new child, then the thread), runs in its own session (a terminal's Ctrl-C
and SIGHUP do not reach it) and ends with its worker. A death is never silent (issue 25):
counted, described (signal or status, what happens next), one log line each, the ``tuning``
diagnostic WARN; the child is restarted with growing delays, the paced thread the last resort.
"""

import os
import signal
import threading
import time

from crane_absorber.errors import check_positive, ParameterError
from crane_absorber.live import retune
from crane_absorber.live import settings as live_settings
from crane_absorber.live.child import Child, ChildDied, exit_reason
from crane_absorber.live.engine import LiveSim
from crane_absorber.live.retune import default_retune, RetuneGrid, RetunePending, RetuneWorker
from crane_absorber.live.rig import OK, WARN
from crane_absorber.tuning import retuning, spectrum
import pytest


def crane():
    return live_settings.build_crane(live_settings.default_settings())[0]


def only_here():
    """Do nothing; the child cannot import this (the test directory is not on its path)."""


def wait_gone(pid, timeout=60.0):            # bounds a hang only
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.02)
    return False


def test_the_child_returns_raises_and_is_replaced_when_it_dies():
    child = Child()
    try:
        assert child.call(divmod, 17, 5) == (3, 2)
        first = child.pid
        assert first != os.getpid()
        assert os.getsid(first) != os.getsid(0)      # its own session: no terminal signals
        with pytest.raises(ParameterError) as raised:
            child.call(check_positive, 'payload.mass', -5.0, 'kg')
        assert raised.value.name == 'payload.mass' and raised.value.value == -5.0
        with pytest.raises(ModuleNotFoundError):
            child.call(only_here)                     # a request it cannot even read
        assert child.pid == first                     # neither ends the child
        assert child.call(divmod, 1, 1) == (1, 0)
        with pytest.raises(ChildDied):
            child.call(os.kill, first, signal.SIGKILL)  # it dies in the middle of a call
        assert child.call(divmod, 9, 4) == (2, 1)
        second = child.pid
        assert second not in (None, first) and child.starts == 2
        os.kill(second, signal.SIGKILL)                 # dies between two calls
        os.waitpid(second, 0)
        assert child.call(divmod, 9, 4) == (2, 1)
        assert child.pid not in (first, second) and child.starts == 3
    finally:
        pid = child.pid
        child.stop()
    assert child.pid is None and wait_gone(pid)


@pytest.mark.slow
def test_a_background_grid_computes_in_the_child_exactly_what_the_foreground_computes():
    model = crane()
    here = RetuneGrid()
    expected = [here.at(model, 'optimal', i, 0.5, 0.0) for i in (40, 41)]
    expected.append(here.at(model, 'den_hartog', 50, 0.5, 0.0))
    worker = RetuneWorker()
    grid = RetuneGrid(worker=worker)
    for mode, index in (('optimal', 40), ('optimal', 41), ('den_hartog', 50)):
        with pytest.raises(RetunePending):
            grid.at(model, mode, index, 0.5, 0.0)
    assert worker.wait(120.0)
    pid = worker.child_pid
    assert pid is not None and pid != os.getpid()
    got = [grid.at(model, 'optimal', i, 0.5, 0.0) for i in (40, 41)]
    got.append(grid.at(model, 'den_hartog', 50, 0.5, 0.0))
    assert got == expected                            # bit for bit, warm start included
    assert worker.process_jobs == 3 and worker.process_failures == 0
    worker.close()
    assert wait_gone(pid)


def wait_until(predicate, timeout=60.0):     # bounds a hang only
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def test_exit_reasons_name_the_signal_or_the_status():
    assert exit_reason(-signal.SIGKILL) == 'killed by SIGKILL'
    assert exit_reason(-signal.SIGSEGV) == 'killed by SIGSEGV'
    assert exit_reason(3) == 'exited with status 3'
    assert exit_reason(None) == 'still running'


def test_a_child_killed_twice_mid_retune_is_reported_each_time_and_restarted(monkeypatch):
    monkeypatch.setattr(retune, 'RESTART_DELAYS', (0.0, 0.05, 30.0))
    worker = RetuneWorker()
    results, killed = [], []
    worker.submit(lambda: results.append(worker.run(time.sleep, 0.3)))
    try:
        for death in (1, 2):
            assert wait_until(lambda: worker.child_pid is not None and worker.busy and
                              worker.child_pid not in killed)
            killed.append(worker.child_pid)
            os.kill(killed[-1], signal.SIGKILL)
            assert wait_until(lambda: worker.process_failures == death)
        assert worker.wait(60.0)
        assert results == [None]                      # the job was done, by a third child
        assert worker.process_jobs == 1 and worker.thread_jobs == 0
        assert worker.child_pid not in killed + [None]
        lines = list(worker.events)                   # one line per death, for the log
        assert len(lines) == 2
        assert all('killed by SIGKILL during a retune' in line for line in lines)
        assert '(death 1); restarted at once (start 2)' in lines[0]
        assert '(death 2); the retune waits for a new one in 0.05 s (start 3)' in lines[1]
        assert worker.last_death == lines[1]
        assert worker.deaths_in_a_row == 0 and worker.degraded()   # within DEATH_HOLD
        monkeypatch.setattr(retune, 'DEATH_HOLD', 0.0)
        assert not worker.degraded()                  # it answered since: recovered
        assert worker.fallback == f'child process {worker.child_pid}'
    finally:
        worker.close()


def test_a_child_killed_while_idle_is_reported_at_once(monkeypatch):
    monkeypatch.setattr(retune, 'WATCH_INTERVAL', 0.02)
    worker = RetuneWorker()
    try:
        worker.submit(lambda: worker.run(divmod, 7, 2))
        assert worker.wait(60.0)
        pid = worker.child_pid
        os.kill(pid, signal.SIGTERM)
        assert wait_until(lambda: worker.process_failures == 1)   # no job needed to see it
        assert list(worker.events) == [
            'retune process killed by SIGTERM while idle (death 1); a new one starts with '
            'the next retune']
        assert worker.degraded() and worker.child_pid is None
        got = []
        worker.submit(lambda: got.append(worker.run(divmod, 9, 4)))
        assert worker.wait(60.0) and got == [(2, 1)]
        assert worker.child_pid not in (None, pid) and worker.deaths_in_a_row == 0
    finally:
        worker.close()


def test_a_child_that_keeps_dying_leaves_the_work_to_the_paced_thread(monkeypatch):
    def dies(self, function, *args):
        self.last_exit = 'killed by SIGKILL'
        raise ChildDied('killed in the test')
    monkeypatch.setattr(Child, 'call', dies)
    monkeypatch.setattr(retune, 'RESTART_DELAYS', (0.0, 0.01, 0.01, 30.0))
    monkeypatch.setattr(retune, 'THREAD_PAUSE', 1e-4)
    worker = RetuneWorker()
    model = crane()
    expected = default_retune(model, 'optimal', 25.0)
    retuning.cached_optimum.cache_clear()             # computed again, not taken from there
    assert worker.run(default_retune, model, 'optimal', 25.0).absorber == expected.absorber
    assert worker.process_failures == retune.THREAD_AFTER == 4 and worker.thread_jobs == 1
    assert worker.pauses > 0                          # between its frequency responses
    assert 'searching in a thread (paced) until a new one in 30 s' in worker.last_death
    assert len(worker.events) == 4 and worker.degraded()
    assert worker.fallback.startswith('in a thread (paced), a new process in ')
    pauses = worker.pauses
    assert worker.run(divmod, 7, 2) == (3, 1)         # within the delay: no new child tried
    assert worker.process_failures == 4 and worker.thread_jobs == 2
    default_retune(model, 'optimal', 26.0)            # another thread is never paced
    assert worker.pauses == pauses
    worker.close()


def test_the_thread_by_choice_is_not_paced_and_not_degraded():
    worker = RetuneWorker(processes=False)
    assert worker.run(default_retune, crane(), 'optimal', 24.0).absorber is not None
    assert worker.pauses == 0 and worker.thread_jobs == 1 and not worker.degraded()
    assert worker.fallback == 'in a thread' and worker.events.maxlen
    worker.close()


def test_paced_pauses_only_its_own_thread():
    calls = []
    model = crane()
    with spectrum.paced(lambda: calls.append(threading.current_thread().name)):
        spectrum.payload_peak(model, (0.5, 0.8))
        other = threading.Thread(target=spectrum.payload_peak, args=(model, (0.5, 0.8)))
        other.start()
        other.join()
    spectrum.payload_peak(model, (0.5, 0.8))
    assert calls == [threading.current_thread().name]


def tuning_status(sim):
    name, level, message, values = sim.diagnostics()[-1]
    assert name == 'tuning'
    return level, message, dict(values)


def test_the_tuning_diagnostic_warns_of_a_killed_child_and_the_retune_completes():
    settings = {'tuning.mode': 'den_hartog', 'tuning.mass_speed': 10.0,
                'tuning.length_step': 0.5}
    here = LiveSim(settings)                          # the same retunes, in the foreground
    here.submit({'hoist.target_length': 21.0})
    here.run(int(6.0 / here.step))
    sim = LiveSim(settings, background=True)
    try:
        sim.submit({'hoist.target_length': 20.5})     # a grid length for the child
        sim.run(10)
        assert sim.retune_worker.wait(60.0)
        level, message, values = tuning_status(sim)
        assert level == OK and values['retune_process_deaths'] == '0'
        pid = sim.retune_worker.child_pid
        assert values['retune_process'] == f'child process {pid}'
        os.kill(pid, signal.SIGKILL)
        assert wait_until(lambda: sim.retune_worker.process_failures == 1)
        level, message, values = tuning_status(sim)
        assert level == WARN and 'killed by SIGKILL' in message
        assert values['retune_process_deaths'] == '1'
        assert 'killed by SIGKILL' in values['retune_process_last_death']
        sim.submit({'hoist.target_length': 21.0})     # the next grid lengths: a new child
        sim.run(int(3.0 / sim.step))
        assert sim.retune_worker.wait(60.0)
        sim.run(int(3.0 / sim.step))
        assert sim.hoist.length == here.hoist.length == 21.0
        assert sim.target_geometry == here.target_geometry
        assert sim.absorber_state['damping'] == here.absorber_state['damping']
        level, message, values = tuning_status(sim)
        assert level == WARN and values['retune_process_deaths'] == '1'    # DEATH_HOLD
        assert values['retune_process'] == f'child process {sim.retune_worker.child_pid}'
        assert sim.retune_worker.child_pid != pid
    finally:
        sim.close()
