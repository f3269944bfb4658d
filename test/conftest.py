"""
Shared test set-up: the helper modules of test/ on sys.path, and DDS domain isolation.

Tests live in sub-folders that mirror the package layout; their helpers (``dds_probe``,
``ros2_run``, ``synthetic_bag``, ``domains``) stay in ``test/`` and are imported by name.
The session claims a block of ROS domain IDs for its DDS tests (see ``domains``) before
anything is collected and holds it to the end; the header names it.
"""

import os
import sys

import pytest

TEST_DIR = os.path.dirname(os.path.abspath(__file__))
if TEST_DIR not in sys.path:
    sys.path.insert(0, TEST_DIR)

import domains  # noqa: E402, I100 (test helper module)


def pytest_configure(config):
    try:
        domains.claim_session()
    except (domains.NoFreeBlock, ValueError) as exc:
        raise pytest.UsageError(str(exc)) from None


def pytest_unconfigure(config):
    domains.release_session()


def pytest_report_header(config):
    return domains.claim_session().describe()
