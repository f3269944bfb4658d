"""
The execution layer's old name, kept importable: the module is :mod:`crane_absorber.execution`.

Where a study's chunks run is core (the tuning curves and every study run chunks through it),
so it lives at the top of the package; ``crane_absorber.studies.execution`` is the very same
module object (one entry in ``sys.modules``), so an attribute set through either name (a
timeout, a test's monkeypatch) is seen through both.
"""

import sys

from crane_absorber import execution

sys.modules[__name__] = execution
