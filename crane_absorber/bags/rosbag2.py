"""
Former single module of the bag layer, kept only as an alias of :mod:`crane_absorber.bags`.

Kept for callers outside the bag layer that still write
``from crane_absorber.bags import rosbag2 as bag`` (``test/ros/test_node.py``,
``test/ros/test_node_process.py``, ``test/ros/test_node_recording.py``) until they import
:mod:`crane_absorber.bags` directly; new code must not use it.
"""

from crane_absorber.bags import *  # noqa: F401,F403 (the alias)
from crane_absorber.bags import __all__  # noqa: F401
