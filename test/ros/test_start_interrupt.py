"""
Ctrl-C while the node is being built ends the sim cleanly (domain 34, localhost only).

rclpy's SIGINT handler shuts ROS down at once; what the node's construction does next (a
publisher, a timer) then fails on the invalid context. The sim must take that for the end
the user asked for: status 0, no traceback and no "internal error". (A log line the node
writes after the shutdown still makes rcl print that it could not publish it to /rosout.)
"""

import os
from pathlib import Path
import signal
import subprocess
import sys

import domains  # test helper module
import pytest

pytestmark = pytest.mark.dds

REPO = Path(__file__).resolve().parents[2]
DOMAIN = 34
HANG_LIMIT = 120.0           # s: a hang only; every wait ends on its condition


def _env():
    env = dict(os.environ, ROS_DOMAIN_ID=str(domains.shifted(DOMAIN)),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO), env.get('PYTHONPATH', '')) if p)
    return env


@pytest.mark.parametrize('after_lines', [1, 2])
def test_sigint_while_the_node_is_built_exits_0_without_a_traceback(after_lines):
    # The node logs 'simulating ...' and the config line while it is being built and before
    # it spins: a SIGINT on either line lands in the construction or just after it.
    process = subprocess.Popen([sys.executable, '-m', 'crane_absorber.tools.sim'], env=_env(),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = []
    try:
        for line in process.stderr:
            lines.append(line)
            if sum('[crane_absorber]' in x for x in lines) >= after_lines:
                process.send_signal(signal.SIGINT)
                break
        rest, err = process.communicate(timeout=HANG_LIMIT)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    text = ''.join(lines) + err
    assert process.returncode == 0, text[-3000:]
    for sign in ('Traceback', 'internal error', 'RCLError', 'FATAL'):
        assert sign not in text, text[-3000:]
