"""A SIGINT taken before the spin loop's handlers are in place still ends the loop."""

import signal

from crane_absorber.ros import signals
from crane_absorber.ros.node import spin


class _Context:
    def ok(self):
        return True


class _Node:
    context = _Context()

    def get_name(self):
        return 'crane_absorber'


class _Executor:
    def __init__(self, pending=None, after=None):
        self.calls = 0
        self.pending = pending
        self.after = after

    def spin_once(self, timeout_sec=None):
        self.calls += 1
        if self.after is not None and self.calls == self.after:
            self.pending.append(signal.SIGINT)   # the earlier handler takes a signal
        assert self.calls < 100, 'the loop did not end on the pending signal'


def _restore(saved):
    for signum, handler in saved.items():
        signal.signal(signum, handler)


def test_a_pending_signal_counts_as_received_and_the_list_is_read_live():
    saved = {s: signal.getsignal(s) for s in signals.SIGNALS}
    try:
        pending = []
        stop = signals.ShutdownSignals(pending=pending)
        assert not stop.requested
        pending.append(signal.SIGINT)
        assert stop.requested
    finally:
        _restore(saved)


def test_spin_does_not_spin_after_a_signal_taken_before_it_started():
    saved = {s: signal.getsignal(s) for s in signals.SIGNALS}
    try:
        executor = _Executor()
        stop = spin(_Node(), executor, pending=[signal.SIGINT])
        assert executor.calls == 0 and stop.requested
    finally:
        _restore(saved)


def test_spin_ends_on_a_signal_the_earlier_handler_takes_while_it_runs():
    saved = {s: signal.getsignal(s) for s in signals.SIGNALS}
    try:
        pending = []
        executor = _Executor(pending, after=3)
        spin(_Node(), executor, pending=pending)
        assert executor.calls == 3
    finally:
        _restore(saved)
