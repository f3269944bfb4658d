"""The ``ros`` fixture of the in-process node tests: a harness on the test's own domain."""

from node_harness import Ros
import pytest


@pytest.fixture
def ros(request):
    """Yield a :class:`node_harness.Ros` on domain ``request.param`` (see ``domain``)."""
    harness = Ros(request.param)
    yield harness
    harness.close()
