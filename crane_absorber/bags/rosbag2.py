"""
Former single module of the bag layer, kept only as an alias of :mod:`crane_absorber.bags`.

Kept for callers outside the bag layer that still write
``from crane_absorber.bags import rosbag2 as bag`` (``test/ros/test_node.py``,
``test/ros/test_node_process.py``, ``test/ros/test_node_recording.py``) until they import
:mod:`crane_absorber.bags` directly; new code must not use it.  ``_write_fd``, which
``test/ros/test_node_recording.py`` replaces to simulate a full disk, reads and replaces
:func:`crane_absorber.bags.writer.write_fd`.
"""

import sys
import types

from crane_absorber.bags import *  # noqa: F401,F403 (the alias)
from crane_absorber.bags import __all__  # noqa: F401
from crane_absorber.bags import writer


class _Alias(types.ModuleType):
    """This module, with ``_write_fd`` forwarded to the writer's ``write_fd``."""

    @property
    def _write_fd(self):
        """Return :func:`crane_absorber.bags.writer.write_fd`."""
        return writer.write_fd

    @_write_fd.setter
    def _write_fd(self, function):
        writer.write_fd = function


sys.modules[__name__].__class__ = _Alias
