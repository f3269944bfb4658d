"""
The retune grid: what a retune mode sets on the absorber at a cable length, cached.

A retune mode ('den_hartog', 'optimal', 'paper_den_hartog') is evaluated on a grid of cable
lengths ``origin + k step`` (each grid length once per crane and mode) and interpolated
linearly in between, so the target of the absorber moves continuously with the cable.
'optimal' costs a fraction of a second for the first grid length and a few milliseconds for
each next one, warm-started from its neighbour. The live engine and the offline descent share
one :class:`RetuneGrid` each; no ROS in here.
"""

import math

from crane_absorber import cases
from crane_absorber.errors import ModelError

RETUNE_FAILURES = (ModelError, ValueError, ArithmeticError)
"""What a retune rule raises when it has no answer for a crane at a cable length."""

CACHE_LIMIT = 1000
"""Grid values kept; the cache starts afresh beyond this."""


def default_retune(crane, mode, cable_length, start=None):
    """Call :func:`crane_absorber.tuning.retune`, imported on first use (it pulls in scipy)."""
    from crane_absorber import tuning
    if start is None:
        return tuning.retune(crane, mode, cable_length)
    return tuning.retune(crane, mode, cable_length, start=start)


class RetuneGrid:
    """
    Tuned absorber fields of a retune mode on a grid of cable lengths, cached.

    Parameters
    ----------
    retune : callable, optional
        ``retune(crane, mode, cable_length) -> Crane``; default :func:`default_retune`
        (:func:`crane_absorber.tuning.retune`). Only the default is warm-started.

    Attributes
    ----------
    retunes : int
        Grid values computed.
    failures : int
        Grid values for which the rule had no answer (each is remembered and raised again).
    errors : list of str
        The first five failures, with their grid length.

    """

    def __init__(self, retune=None):
        """Start with an empty cache."""
        self.retune = default_retune if retune is None else retune
        self.retunes = 0
        self.failures = 0
        self.errors = []
        self._cache = {}

    def at(self, crane, mode, index, step, origin):
        """
        Return the absorber fields that ``mode`` sets at grid length ``origin + index step``.

        The fields are the kind's retuned field (:data:`crane_absorber.cases.RETUNED_FIELDS`)
        and, for 'den_hartog' and 'optimal', ``damping``. 'optimal' with the default rule
        starts its local search from the cached optimum at index - 1, else index + 1 (the
        global search when neither is cached): the start depends only on which grid lengths
        were computed before, never on time. Raises what the rule raised when it has no
        answer there (remembered: the rule is not asked again).
        """
        length = origin + index * step
        key = (mode, length, crane)
        cached = self._cache.get(key)
        if isinstance(cached, Exception):
            raise cached
        if cached is not None:
            return cached
        try:
            tuned = self._compute(crane, mode, length, index, step, origin)
        except RETUNE_FAILURES as exc:
            self.failures += 1
            if len(self.errors) < 5:
                self.errors.append(f'retune ({mode}) at l = {length:.3f} m failed: {exc}')
            self._remember(key, exc)
            raise
        field = cases.RETUNED_FIELDS[crane.kind]
        fields = {field: float(getattr(tuned, field))}
        if mode in ('den_hartog', 'optimal'):
            fields['damping'] = float(tuned.damping)
        self._remember(key, fields)
        self.retunes += 1
        return fields

    def _compute(self, crane, mode, length, index, step, origin):
        """Return the retuned absorber at ``length``, warm-started where that is possible."""
        if mode == 'optimal' and self.retune is default_retune:
            for near in (index - 1, index + 1):
                known = self._cache.get((mode, origin + near * step, crane))
                if known is not None and not isinstance(known, Exception):
                    start = crane.with_payload(cable_length=origin + near * step)
                    start = start.with_absorber(**known)
                    return default_retune(crane, mode, length, start=start).absorber
        return self.retune(crane, mode, length).absorber

    def _remember(self, key, value):
        if len(self._cache) > CACHE_LIMIT:
            self._cache.clear()
        self._cache[key] = value

    def target(self, crane, mode, length, step, origin):
        """
        Return the absorber fields of ``mode`` at cable length ``length``, m.

        The grid values at the lengths either side, interpolated linearly (one grid value
        when ``length`` is on the grid). Raises what the rule raised at either of them.
        """
        position = max(0.0, (length - origin) / step)
        index = math.floor(position + 1e-9)
        weight = position - index
        below = self.at(crane, mode, index, step, origin)
        if weight < 1e-9:
            return dict(below)
        above = self.at(crane, mode, index + 1, step, origin)
        return {k: below[k] + weight * (above[k] - below[k]) for k in below}
