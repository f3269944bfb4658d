"""
``python -m crane_absorber.reproduce``: the documented entry of the reproduction report.

The report itself lives in :mod:`crane_absorber.report` (the command in
:mod:`crane_absorber.report.cli`); this module only keeps the documented command working,
and ends it as every command ends (:func:`crane_absorber.tools._exits.guarded`: one
``ERROR:`` line, never a traceback).
"""

from crane_absorber.report import cli
from crane_absorber.tools._exits import guarded

main = guarded(cli.main)

if __name__ == '__main__':
    raise SystemExit(main())
