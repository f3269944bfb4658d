"""
The sim executable leaves without the interpreter's teardown, its output and status kept.

:func:`crane_absorber.tools.sim.run` ends the process with ``os._exit`` once the node is
destroyed and ROS shut down (the teardown took 0.4-0.6 s of one core and put the
one-second exit on SIGINT at risk). What it must still do: flush what Python and C wrote
and keep the exit status. The node's own exits are in test/ros/test_node_process.py.
"""

import os
from pathlib import Path
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parents[2]

CHILD = """
import ctypes, sys
from crane_absorber.tools.sim import leave
sys.stdout.write('python-out ')
sys.stderr.write('python-err ')
ctypes.CDLL(None).printf(b'c-out')
leave(3)
"""


def test_leave_flushes_python_and_c_output_and_keeps_the_status():
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop('PYTHONUNBUFFERED', None)        # stdout to a pipe: Python and C both buffer
    done = subprocess.run([sys.executable, '-c', CHILD], capture_output=True, env=env,
                          timeout=60)
    assert done.returncode == 3
    assert done.stdout == b'python-out c-out'
    assert done.stderr == b'python-err '


def test_the_installed_sim_executable_enters_through_run():
    script = Path(sys.prefix) / 'bin' / 'sim'
    if not script.exists():
        pytest.skip(f'no installed sim in {sys.prefix}')
    text = script.read_text()
    assert 'from crane_absorber.tools.sim import run' in text and 'run()' in text, text
