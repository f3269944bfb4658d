"""Find a package executable the way ``ros2 run`` does, for the process tests."""

import os
from pathlib import Path
import sys

PACKAGE = 'crane_absorber'


def marker_path():
    """Where the ament index marker of the package is in this interpreter's prefix."""
    return Path(sys.prefix, 'share', 'ament_index', 'resource_index', 'packages', PACKAGE)


def installed_executable(name):
    """
    Return ``(executable, prefix)`` of tool ``name`` of the package in this prefix.

    The prefix is resolved with ``ament_index_python.get_package_prefix`` on
    AMENT_PREFIX_PATH (with ``sys.prefix`` in front), and the executable is
    ``<prefix>/lib/crane_absorber/<name>``, as ``ros2 run`` looks for it. Returns None when
    the package is not installed here (no ament index marker in ``sys.prefix``); raises
    AssertionError when it is installed but the executable is missing or not executable.
    """
    if not marker_path().is_file():
        return None
    from ament_index_python.packages import get_package_prefix
    search = os.environ.get('AMENT_PREFIX_PATH', '')
    os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join(p for p in (sys.prefix, search) if p)
    try:
        prefix = Path(get_package_prefix(PACKAGE))
    finally:
        if search:
            os.environ['AMENT_PREFIX_PATH'] = search
        else:
            del os.environ['AMENT_PREFIX_PATH']
    executable = prefix / 'lib' / PACKAGE / name
    assert executable.is_file() and os.access(executable, os.X_OK), executable
    return executable, prefix
