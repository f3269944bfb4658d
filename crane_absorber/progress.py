"""
A tiny progress bar on stderr for long studies; silent when stderr is not a terminal.

The library functions of the studies (:mod:`crane_absorber.studies.continuation`,
:mod:`crane_absorber.studies.maps`, :mod:`crane_absorber.studies.descent`) take an optional
``progress`` callable ``progress(done, total)``; a :class:`ProgressBar` is such a callable.
Commands pass one that draws only on a terminal, or always with ``--progress``::

    bar = ProgressBar('map', enabled=None)          # None: draw only on a TTY
    result = maps.steady_map(..., progress=bar)
    bar.close()

Only the standard library is used.
"""

import sys
import time

BAR_WIDTH = 30
"""Characters of the bar itself."""

MIN_INTERVAL = 0.2
"""Seconds between two redraws (the last one is always drawn)."""


class ProgressBar:
    """
    ``label [#######.......] 42/100   12.3 s, 17 s left`` redrawn in place on a stream.

    The time left is the time so far scaled by the work left (``elapsed (total - done) /
    done``); it is not shown before the first unit of work is done.

    Parameters
    ----------
    label : str
        Text in front of the bar.
    stream : file, optional
        Where to draw; default ``sys.stderr``.
    enabled : bool or None
        True: always draw; False: never; None: only when ``stream`` is a terminal.
    clock : callable
        Seconds, monotonic (tests inject their own).

    """

    def __init__(self, label='', stream=None, enabled=None, clock=time.monotonic):
        self.stream = sys.stderr if stream is None else stream
        if enabled is None:
            isatty = getattr(self.stream, 'isatty', None)
            enabled = bool(isatty and isatty())
        self.enabled = bool(enabled)
        self.label = label
        self._clock = clock
        self._start = clock()
        self._last = None
        self._drawn = False
        self._width = 0
        self.done = 0
        self.total = 0

    def __call__(self, done, total):
        """Report ``done`` of ``total`` units of work."""
        self.done, self.total = int(done), int(total)
        if not self.enabled:
            return
        now = self._clock()
        final = self.total > 0 and self.done >= self.total
        if self._last is not None and not final and now - self._last < MIN_INTERVAL:
            return
        self._last = now
        fraction = min(1.0, self.done / self.total) if self.total > 0 else 0.0
        filled = int(round(fraction * BAR_WIDTH))
        bar = '#' * filled + '.' * (BAR_WIDTH - filled)
        elapsed = now - self._start
        text = f'\r{self.label} [{bar}] {self.done}/{self.total} {elapsed:6.1f} s'
        left = time_left(elapsed, self.done, self.total)
        if left is not None:
            text += f', {format_seconds(left)} left'
        # Pad to the longest line so far: a shorter redraw leaves no tail of the last one.
        width = len(text)
        text = text.ljust(self._width)
        self._width = max(self._width, width)
        self.stream.write(text)
        self.stream.flush()
        self._drawn = True

    def close(self):
        """End the bar's line (only if something was drawn)."""
        if self._drawn:
            self.stream.write('\n')
            self.stream.flush()
            self._drawn = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def time_left(elapsed, done, total):
    """Return the seconds left at the rate so far (None before any work or after the end)."""
    if done <= 0 or total <= 0 or done >= total:
        return None
    return elapsed * (total - done) / done


def format_seconds(seconds):
    """Return a duration as '42 s', '3 min 5 s' or '2 h 4 min'."""
    seconds = max(0, int(round(seconds)))
    if seconds < 60:
        return f'{seconds} s'
    minutes, seconds = divmod(seconds, 60)
    if minutes < 60:
        return f'{minutes} min {seconds} s'
    hours, minutes = divmod(minutes, 60)
    return f'{hours} h {minutes} min'


def report(progress, done, total):
    """Call ``progress(done, total)`` if a progress callable was given."""
    if progress is not None:
        progress(done, total)
