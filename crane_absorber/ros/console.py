"""
The node's console story: one INFO line per accepted change, bounded under a flood.

:class:`ChangeLog` writes ``<name> <before> -> <after> (<source>)`` for each accepted command
or parameter change (a topic, the parameter service, a service, the simulation itself), at
most one line per :data:`WINDOW` per source: the changes that come sooner are counted, and
the next line of the source says how many and the last of them
(``topic hoist_length: 1234 more changes in the last 1.0 s, last hoist.target_length 31.5 ->
32``). Nothing is formatted for a change that is only counted; :meth:`ChangeLog.flush`
(called by the tick while something is pending) writes the count of a window that ended.
"""

import math
import time

from crane_absorber.errors import shown

WINDOW = 1.0
"""Shortest wall-clock time between two lines of one source, s."""

SERVICES = ('absorber/lock', 'record', 'reset')
"""The node's services that change parameters (their changes name them as services)."""

PARAMETER_SERVICE = 'parameter service'
"""The source of a ``ros2 param set`` (rclpy's SetParameters service)."""


def source_label(source):
    """Return how a change's source is named in its line (see :meth:`ParameterGate.change`)."""
    if source is None:
        return PARAMETER_SERVICE
    if source == 'simulation':
        return 'the simulation'
    if source == 'recording':
        return 'the recorder'
    if source in SERVICES:
        return f'service {source}'
    if ' ' in source:
        return source
    return f'topic {source}'


def value_text(value):
    """Return a parameter value as the console shows it (numbers by %g, strings bounded)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return f'{value:.6g}'
    if value is None:
        return 'unset'
    return shown(value)


def change_text(changes, before):
    """Return ``name before -> after`` of each changed name, comma separated."""
    return ', '.join(f'{name} {value_text(before.get(name))} -> {value_text(value)}'
                     for name, value in changes.items())


class ChangeLog:
    """
    One INFO line per accepted change, at most one a :data:`WINDOW` per source.

    Parameters
    ----------
    info : callable
        Writes one line (the node's ``get_logger().info``).
    clock : callable, optional
        Wall-clock seconds (default ``time.monotonic``).
    window : float, optional
        Default :data:`WINDOW`.

    """

    def __init__(self, info, clock=time.monotonic, window=WINDOW):
        self._info = info
        self._clock = clock
        self.window = window
        self._sources = {}       # source -> [window start, changes counted, last (c, b)]
        self.pending = False     # some source has counted changes not yet written

    def changed(self, source, changes, before):
        """
        Note an accepted change of ``source``: ``changes`` {name: value}, ``before`` likewise.

        Names whose value did not change are left out; nothing is written when none did.
        """
        changes = {n: v for n, v in changes.items() if before.get(n, changes) != v}
        if not changes:
            return
        now = self._clock()
        state = self._sources.get(source)
        if state is not None and now - state[0] < self.window:
            state[1] += 1
            state[2] = (changes, before)       # formatted only if it is the last one
            self.pending = True
            return
        label = source_label(source)
        if state is not None and state[1]:
            self._summary(label, state[1] + 1, now - state[0], (changes, before))
        else:
            self._info(f'{change_text(changes, before)} ({label})')
        self._sources[source] = [now, 0, None]

    def _summary(self, label, count, span, last):
        self._info(f'{label}: {count} more changes in the last {span:.1f} s, last '
                   f'{change_text(*last)}')

    def flush(self):
        """Write the count of each source whose window ended with changes counted."""
        now = self._clock()
        pending = False
        for source, state in self._sources.items():
            if not state[1]:
                continue
            if now - state[0] >= self.window:
                self._summary(source_label(source), state[1], now - state[0], state[2])
                state[:] = [now, 0, None]
            else:
                pending = True
        self.pending = pending


def forcing_text(settings):
    """Return the start-up summary's forcing: amplitude, frequency, direction (or none)."""
    amplitude, frequency = settings['force.amplitude'], settings['force.frequency']
    if amplitude <= 0.0 or frequency <= 0.0:
        return 'no harmonic force'
    period = 2.0 * math.pi / frequency
    return (f'harmonic force {amplitude:g} N at {frequency:g} rad/s (period {period:.3g} s), '
            f"{settings['force.direction']}")


def served_text(publishers, subscriptions, services):
    """Return the start-up summary's topics and services: resolved names, sorted."""
    def names(handles):
        return ', '.join(sorted({h.topic_name if hasattr(h, 'topic_name') else h.srv_name
                                 for h in handles}))

    return (f'publishing {names(publishers)}; commands on {names(subscriptions)}; '
            f'services {names(services)}')


__all__ = ['ChangeLog', 'change_text', 'forcing_text', 'served_text', 'source_label',
           'value_text', 'WINDOW']
