"""
Shared test set-up: the helper modules of test/ on sys.path, and DDS domain isolation.

Tests live in sub-folders that mirror the package layout; their helpers (``dds_probe``,
``ros2_run``, ``synthetic_bag``, ``domains``) stay in ``test/`` and are imported by name.
"""

import os
import sys

TEST_DIR = os.path.dirname(os.path.abspath(__file__))
if TEST_DIR not in sys.path:
    sys.path.insert(0, TEST_DIR)
