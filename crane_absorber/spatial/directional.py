"""
The wind-heading study's old name, kept importable: see :mod:`crane_absorber.studies.directional`.

A study (it chooses its design point by a tuning rule), so it lives in ``studies``; this name
is the very same module object (one entry in ``sys.modules``), and ``python -m
crane_absorber.spatial.directional`` still prints its table. Nothing in the package imports
this name.
"""

import sys

from crane_absorber.studies import directional

if __name__ == '__main__':
    directional.main()
else:
    sys.modules[__name__] = directional
