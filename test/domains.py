"""
ROS domain IDs of the DDS tests, shifted so that concurrent suites on one host do not meet.

Every test that touches DDS names a fixed domain number (documented per file); the number
actually used is ``(number + CRANE_TEST_DOMAIN_SHIFT) % 233``. With the variable unset the
numbers are used as written. Two checkouts testing at once set different shifts (e.g. 0, 70
and 140), and every process a test starts inherits the shifted ID through ROS_DOMAIN_ID.
"""

import os

MAX_DOMAIN_ID = 232


def shifted(number):
    """Return the ROS_DOMAIN_ID to use for the test domain ``number``."""
    shift = int(os.environ.get('CRANE_TEST_DOMAIN_SHIFT', '0') or 0)
    return (int(number) + shift) % (MAX_DOMAIN_ID + 1)
