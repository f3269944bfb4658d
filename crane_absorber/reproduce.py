"""
``python -m crane_absorber.reproduce``: the documented entry of the reproduction report.

The report itself lives in :mod:`crane_absorber.report` (the command in
:mod:`crane_absorber.report.cli`); this module only keeps the documented command working.
"""

from crane_absorber.report.cli import main

if __name__ == '__main__':
    raise SystemExit(main())
