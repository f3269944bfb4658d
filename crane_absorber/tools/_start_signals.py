"""
SIGINT, SIGTERM and SIGHUP while the ``sim`` command starts: one line, status 0, at once.

:func:`install` is the first thing the ``sim`` executable does (:func:`.sim.run`, before the
heavy imports: numpy, numba, rclpy). Until the node's spin loop takes the signals over
(:mod:`crane_absorber.ros.signals`) a signal ends the process within milliseconds, whatever
the start is doing (importing, compiling the kernels, initialising ROS, building the node):
one line on stderr, C's and Python's output flushed, the files the start made removed, then
``os._exit(0)``. Nothing else needs undoing then: no bag is open, the node has published
nothing it must take back.

Once a recording may be open (``record.enabled`` true at start) the start calls
:meth:`StartSignals.defer`: a signal is then noted, the node is built to the end, and the
``sim`` command ends it as a shutdown does (the bag finished); a second signal ends the
process at once. This module imports the standard library only.
"""

import os
import signal
import sys

SIGNALS = tuple(getattr(signal, name) for name in ('SIGINT', 'SIGTERM', 'SIGHUP')
                if hasattr(signal, name))
"""The signals that stop the start, as they stop the running node."""

NAME = 'crane_absorber'
"""Who stops, in the line."""


def start_line(signum):
    """Return the one line of a start stopped by ``signum``."""
    return f'[{NAME}] {signal.Signals(signum).name} during start-up: stopped'


def flush_output():
    """Flush Python's and C's stdout and stderr (the exit skips the interpreter's teardown)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (AttributeError, ImportError, OSError):
        pass


class StartSignals:
    """
    The start's signal handlers: exit at once, or note the signal once deferred.

    Parameters
    ----------
    immediate : bool
        Exit at the first signal (the ``sim`` executable); False: only note it (``main``
        called in a process of its own choosing, e.g. a test, where exiting is not ours to do).

    """

    def __init__(self, immediate=True):
        self.immediate = immediate
        self.received = []        # a live list: the spin loop reads it (``pending``)
        self.paths = set()        # files to remove on an exit at once
        self.installed = False

    def install(self):
        """Install the handlers (main thread only; elsewhere nothing changes); return self."""
        try:
            for signum in SIGNALS:
                signal.signal(signum, self._handle)
            self.installed = True
        except ValueError:        # not the main thread
            pass
        return self

    def defer(self):
        """From now on note the first signal instead of exiting: a recording may be open."""
        self.immediate = False

    @property
    def requested(self):
        """Return True once a signal arrived."""
        return bool(self.received)

    def exit_now(self, signum):
        """Print the one line, remove the start's files, flush and leave with status 0."""
        try:
            os.write(2, (start_line(signum) + '\n').encode())
        except OSError:
            pass
        for path in tuple(self.paths):
            try:
                os.unlink(path)
            except OSError:
                pass
        flush_output()
        os._exit(0)

    def _handle(self, signum, frame):
        self.received.append(signum)
        if self.immediate or len(self.received) > 1:
            self.exit_now(signum)


_CURRENT = []


def install():
    """Install the exit-at-once handlers of the ``sim`` executable; return them."""
    handlers = StartSignals(immediate=True).install()
    if handlers.installed:
        _CURRENT[:] = [handlers]
    return handlers


def current():
    """Return the handlers :func:`install` installed in this process, or None."""
    return _CURRENT[0] if _CURRENT else None


PROGRAMS = ('sim',)
"""Script names of the sim command (``<venv>/bin/sim``, ``lib/crane_absorber/sim``)."""

MODULE = 'crane_absorber.tools.sim'
"""The sim command's module, for ``python -m``."""

_VALUED_OPTIONS = ('-W', '-X', '--check-hash-based-pycs')


def program(argv=None):
    """
    Return ``('script', path)``, ``('module', name)`` or ``('other', '')`` of the process.

    Read from the interpreter's own command line (``sys.orig_argv``), known before anything
    runs: the program is the first argument that is not an interpreter option.
    """
    argv = list(getattr(sys, 'orig_argv', ()) if argv is None else argv)[1:]
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg == '-m':
            return ('module', argv[i + 1]) if i + 1 < len(argv) else ('other', '')
        if arg.startswith('-m') and len(arg) > 2:
            return 'module', arg[2:]
        if arg == '-c' or arg.startswith('-c') or arg == '-':
            return 'other', ''
        if arg in _VALUED_OPTIONS:
            i += 2
            continue
        if arg.startswith('-'):
            i += 1
            continue
        return 'script', arg
    return 'other', ''


def install_for_sim(argv=None):
    """
    Install the handlers if this process is the sim command; return them or None.

    Called by ``crane_absorber/tools/__init__.py``, the first of the package that the sim
    executable runs (before the heavy imports of ``tools/sim.py``); any other program, a test
    importing the tools included, is left alone.
    """
    kind, name = program(argv)
    if (kind == 'script' and os.path.basename(name) in PROGRAMS) or \
            (kind == 'module' and name == MODULE):
        return current() or install()
    return None


__all__ = ['SIGNALS', 'StartSignals', 'current', 'flush_output', 'install', 'install_for_sim',
           'program', 'start_line']
