"""
Command-line tools of crane_absorber (each module has main(argv=None) -> int).

When the process is the ``sim`` command, its start-up signal handlers are installed here,
before any tool module's imports (see :mod:`._start_signals`).
"""

from crane_absorber.tools import _start_signals as _start

_start.install_for_sim()
