"""
How every command ends: a result, or one ``ERROR:`` line and its exit status, never a traceback.

:func:`guarded` wraps each command's ``main(argv)`` (the console scripts and ``python -m
crane_absorber.reproduce`` call it). What escapes a command's own handling is mapped here:

=============================================  =============================================
raised                                          printed on stderr, exit status
=============================================  =============================================
``SystemExit`` (argparse: usage error, --help)  argparse's own lines, its status (2, 0)
``KeyboardInterrupt`` (Ctrl-C)                  ``interrupted``, 130
:class:`~crane_absorber.errors.DivergenceError`  ``ERROR: a swing ran away: ...`` with the
                                                command's cure (a smaller force, a smaller
                                                step), 1
any other ``CraneAbsorberError``                ``ERROR: <message>``, 1
``MemoryError``                                 ``ERROR: out of memory ...``, 1
``OSError`` (a full disk, a closed pipe, ...)   ``ERROR: <message>``, 1
anything else (a bug)                           ``ERROR: internal error: <type>: <message>
                                                (please report; run with
                                                CRANE_ABSORBER_DEBUG=1 for the traceback)``,
                                                1; with the variable set, the traceback
                                                first
=============================================  =============================================

Every message is one line (line breaks folded) of at most :data:`MESSAGE_LIMIT` characters.
"""

import functools
import os
import sys
import traceback

from crane_absorber.errors import CraneAbsorberError, cut, DivergenceError

FAILED = 1
"""Exit status of every ``ERROR:`` line."""

INTERRUPTED = 130
"""Exit status after Ctrl-C."""

DEBUG_VARIABLE = 'CRANE_ABSORBER_DEBUG'
"""Set to 1: an internal error prints its traceback before its ``ERROR:`` line."""

MESSAGE_LIMIT = 2000
"""The longest ``ERROR:`` message printed (characters; longer ones are cut)."""

DEFAULT_CURE = ('a smaller force or a smaller time step (more --steps-per-period, where the '
                'command has it) keeps the swing bounded')
"""What a :class:`DivergenceError` line suggests when the command names no cure of its own."""


def one_line(text):
    """Return ``text`` on one line (line breaks and runs of blanks folded), bounded."""
    return cut(' '.join(str(text).split()), MESSAGE_LIMIT)


def debugging(environ=None):
    """Return True if :data:`DEBUG_VARIABLE` asks for tracebacks."""
    value = (os.environ if environ is None else environ).get(DEBUG_VARIABLE, '')
    return value.strip().lower() not in ('', '0', 'false', 'no')


def divergence_line(exc, cure=None, where=None):
    """
    Return the ``ERROR:`` line of a :class:`DivergenceError`: the point, the time, the cure.

    ``where``: the crane's point in the command's terms (e.g. ``'f1 = 10'``), when known.
    """
    at = f' at {where}' if where else ''
    return one_line(f'ERROR: a swing ran away{at}: {exc}; {cure or DEFAULT_CURE}')


def error_line(exc, cure=None):
    """Return the ``ERROR:`` line of an exception a command did not handle itself."""
    if isinstance(exc, DivergenceError):
        return divergence_line(exc, cure)
    if isinstance(exc, CraneAbsorberError):
        return one_line(f'ERROR: {exc}')
    if isinstance(exc, MemoryError):
        return ('ERROR: out of memory: the study is too large for this machine (fewer '
                'points, periods or steps)')
    if isinstance(exc, OSError):
        return one_line(f'ERROR: {exc}')
    return one_line(f'ERROR: internal error: {type(exc).__name__}: {exc} (please report; run '
                    f'with {DEBUG_VARIABLE}=1 for the traceback)')


def guarded(main=None, *, cure=None):
    """
    Wrap a command's ``main(argv)`` so that it ends as this module's table says.

    Used as ``@guarded`` or ``@guarded(cure='a smaller --f1 ...')``; ``cure``: what the
    divergence line suggests.
    """
    if main is None:
        return functools.partial(guarded, cure=cure)

    @functools.wraps(main)
    def wrapper(*args, **kwargs):
        try:
            return main(*args, **kwargs)
        except KeyboardInterrupt:
            print('interrupted', file=sys.stderr)
            return INTERRUPTED
        except Exception as exc:   # SystemExit passes: argparse's usage errors exit 2
            internal = not isinstance(exc, (CraneAbsorberError, MemoryError, OSError))
            if internal and debugging():
                traceback.print_exc(file=sys.stderr)
            try:
                print(error_line(exc, cure), file=sys.stderr, flush=True)
            except OSError:     # stderr itself is gone: nothing more to say
                pass
            return FAILED
    return wrapper
