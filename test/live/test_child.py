"""
The retune child process (issue 9 item 2): tuning searches off the live process's GIL.

The child computes exactly what the thread would, raises what the function raised, survives
its own death (a new child, then the thread), runs in its own session (a terminal's Ctrl-C
and SIGHUP do not reach it) and ends with its worker.
"""

import os
import signal
import time

from crane_absorber.errors import check_positive, ParameterError
from crane_absorber.live import settings as live_settings
from crane_absorber.live.child import Child, ChildDied
from crane_absorber.live.retune import default_retune, RetuneGrid, RetunePending, RetuneWorker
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


def test_a_child_that_keeps_dying_leaves_the_work_to_the_thread(monkeypatch):
    def dies(self, function, *args):
        raise ChildDied('killed in the test')
    monkeypatch.setattr(Child, 'call', dies)
    worker = RetuneWorker()
    assert worker.run(divmod, 7, 2) == (3, 1)
    assert worker.process_failures == 2 and not worker.processes
    assert worker.run(default_retune, crane(), 'den_hartog', 25.0).absorber is not None
    assert worker.process_failures == 2 and worker.process_jobs == 0
    worker.close()
