"""
The real-time loop's bookkeeping: elapsed time into whole sub-steps, and the rate achieved.

No ROS in here: the node feeds both with its timer's clock.
"""

from collections import deque
import math


class Pacer:
    """
    Converts elapsed time into whole sub-steps: the real-time loop's bookkeeping.

    Each call of :meth:`steps_due` with the current time (s, a monotonic clock or the ROS
    clock) integrates the elapsed interval times the real-time factor into a debt of
    simulated time and returns the whole sub-steps it covers. An interval longer than
    ``max_catch_up`` (a stall, a suspended process) is cut to it: the excess is dropped
    (``dropped_time``) and counted in ``overruns``, so the loop never spirals trying to catch
    up. A clock that goes backwards counts in ``clock_jumps`` and adds nothing.
    """

    def __init__(self, step, real_time_factor=1.0, max_catch_up=0.25):
        """Count sub-steps of ``step`` s; no time has passed yet."""
        self.step = float(step)
        self.real_time_factor = float(real_time_factor)
        self.max_catch_up = float(max_catch_up)
        self.overruns = 0
        self.clock_jumps = 0
        self.dropped_time = 0.0
        self._last = None
        self._debt = 0.0

    def restart(self, now):
        """Start counting from time ``now`` (s) with no debt."""
        self._last = float(now)
        self._debt = 0.0

    def steps_due(self, now):
        """Whole sub-steps due at time ``now`` (s)."""
        if self._last is None:
            self.restart(now)
            return 0
        elapsed = now - self._last
        self._last = now
        if elapsed < 0.0:
            self.clock_jumps += 1
            return 0
        if elapsed > self.max_catch_up:
            self.overruns += 1
            self.dropped_time += elapsed - self.max_catch_up
            elapsed = self.max_catch_up
        self._debt += elapsed * self.real_time_factor
        n = int(math.floor(self._debt / self.step + 1e-9))
        self._debt -= n * self.step
        return n


class RateMeter:
    """Simulated seconds per wall-clock second over a sliding window of ``window`` s."""

    def __init__(self, window=2.0):
        """Measure over the last ``window`` wall-clock seconds."""
        self.window = float(window)
        self._samples = deque()

    def reset(self):
        """Forget every sample (after a reset of the simulated time)."""
        self._samples.clear()

    def add(self, wall, sim_time):
        """Record a (wall-clock s, simulated s) pair; times must not decrease."""
        samples = self._samples
        samples.append((wall, sim_time))
        while len(samples) > 2 and samples[-1][0] - samples[1][0] >= self.window:
            samples.popleft()

    @property
    def value(self):
        """Return the real-time factor achieved over the window (nan before two samples)."""
        if len(self._samples) < 2:
            return math.nan
        (w0, s0), (w1, s1) = self._samples[0], self._samples[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else math.nan
