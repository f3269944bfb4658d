"""
The checks of the commands of :class:`~crane_absorber.live.engine.LiveSim`; no ROS in here.

A command is checked once, against the settings as they will be once every queued command
has been applied (:meth:`CommandChecks.check`), and a rejected one is counted for the
diagnostics (:meth:`CommandChecks.note_rejection`). :class:`CommandChecks` is the part of
:class:`~crane_absorber.live.engine.LiveSim` that does it; the engine re-exports
:data:`REASON_LIMIT`.
"""

from crane_absorber.errors import cut, ParameterError
from crane_absorber.live import settings as table
from crane_absorber.live.retune import RETUNE_FAILURES
from crane_absorber.live.settings import SETTINGS_BY_NAME

REASON_LIMIT = 400
"""Longest rejection reason kept for the diagnostics, characters (then ``...``)."""


class CommandChecks:
    """
    The command checks of :class:`~crane_absorber.live.engine.LiveSim` (one of its bases).

    They read the engine's ``pending``, ``settings``, ``kind``, ``hoist`` and ``_grid``, and
    count rejections in its ``rejected``, ``last_reasons`` and ``last_rejection``.
    """

    def check(self, changes, checked=()):
        """
        Validate setting changes against the settings as they will be (:attr:`pending`).

        That is, once every queued change has been applied. Returns the changes with values
        converted to their types; raises :class:`ParameterError` naming the first offending
        value. Nothing changes. The crane is built only for changes that can change it.
        ``checked`` names changes whose value alone was already checked (by
        :func:`~crane_absorber.live.settings.check_value`, e.g. a topic command on arrival):
        only their fit with the other settings is checked here.
        """
        out = {}
        for name, value in changes.items():
            spec = SETTINGS_BY_NAME.get(name)
            if spec is None or name not in self.pending:
                raise ParameterError(name, value,
                                     f'a setting of absorber.kind {self.kind!r} '
                                     '(this name is not one)')
            if name not in checked:
                value = table.check_value(name, value)
            if spec.read_only and value != self.pending[name]:
                raise ParameterError(name, value,
                                     f'{self.pending[name]!r}: it is read-only (set it in '
                                     'the parameters file and restart)')
            out[name] = value
        merged = dict(self.pending, **out)
        try:
            table.check_consistency(merged, changed=out)
        except ParameterError as exc:
            if exc.name in out or not out:
                raise
            name = next(iter(out))
            raise ParameterError(name, out[name], f'a value that fits the other settings, '
                                                  f'but then {exc}') from None
        mode = merged['tuning.mode']
        if mode != 'manual':
            self._check_retune(out, merged, mode)
        return out

    def _check_retune(self, out, merged, mode):
        """Refuse hand changes of what ``mode`` sets, and a crane that ``mode`` cannot tune."""
        controlled = table.controlled_by(self.kind, mode)
        for name in out:
            if name in controlled and out[name] != self.pending[name]:
                raise ParameterError(name, out[name],
                                     f'no change while tuning.mode is {mode!r}, which '
                                     'sets it; set tuning.mode to manual first')
        if any(n.startswith(table.CRANE_PREFIXES) for n in out):
            crane = table.build_crane(merged)[0]
            length = self.hoist.length
            grid, step = self._grid, self.settings['tuning.length_step']
            origin = self.settings['hoist.min_length']
            if grid.background and not grid.cached(crane, mode, length, step, origin):
                grid.prefetch(crane, mode, length, length, step, origin)   # never waits
                return
            try:
                self._grid.target(crane, mode, length, self.settings['tuning.length_step'],
                                  self.settings['hoist.min_length'])
            except ParameterError:
                raise
            except RETUNE_FAILURES as exc:
                raise ParameterError('tuning.mode', mode,
                                     f'a mode that can tune this absorber at cable length '
                                     f'{length:.3f} m ({exc})') from None

    def note_rejection(self, source, reason):
        """Count a rejected command or parameter from ``source`` (a topic or parameter)."""
        reason = cut(reason, REASON_LIMIT)
        source = cut(source, REASON_LIMIT)
        self.rejected[source] += 1
        if len(self.last_reasons) > 100 and source not in self.last_reasons:
            self.last_reasons.clear()
        self.last_reasons[source] = reason
        self.last_rejection = f'{source}: {reason}'
