"""
``python -m crane_absorber.reproduce``: the documented entry of the reproduction report.

The report itself lives in :mod:`crane_absorber.report`; this module only keeps the
documented command working.
"""

from crane_absorber.report.reproduce import main

if __name__ == '__main__':
    raise SystemExit(main())
