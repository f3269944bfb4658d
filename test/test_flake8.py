"""
Lint with flake8 the way ament_python packages do (ament_flake8 and its configuration).

Checked: the package, the tests, the benchmarks and setup.py. The linter runs in a fresh
interpreter: flake8 forks worker processes, and a fork of this test process (which has DDS
threads running once a ROS test ran) crashes.
"""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = ['crane_absorber', 'test', 'bench', 'setup.py']
RUN = """
import sys
from ament_flake8.main import main_with_errors
rc, errors = main_with_errors(argv=sys.argv[1:])
print('Found %d code style errors / warnings:' % len(errors))
print('\\n'.join(errors))
sys.exit(rc)
"""


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    result = subprocess.run([sys.executable, '-c', RUN, *PATHS], cwd=str(ROOT),
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-20000:] + result.stderr[-5000:]
