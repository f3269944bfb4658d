"""
The soak benchmark (bench/soak.py) itself, at a tiny duration (domain 1, localhost only).

``soak.py --sim-duration 20`` starts the source tree's ``sim`` with recording on at
real_time_factor 10 (about 2 s of wall time, some 10 s with start-up and analyze), and must
print its figures and find the bag complete; with ``--foxglove`` (where foxglove-sdk and
websockets import) the node's Foxglove server is on and the soak's client receives every
channel up to the stop. Its options are refused with one ``error:`` line, and a node that
cannot start makes it print FAIL and exit 1.
"""

import importlib.util
import os
from pathlib import Path
import re
import subprocess
import sys

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
pytest.importorskip('rclpy')
pytest.importorskip('mcap')

import domains  # noqa: E402, I100 (test helper module)

REPO = Path(__file__).resolve().parents[2]
SOAK = REPO / 'bench' / 'soak.py'
DOMAIN = 1
TIMEOUT = 180.0           # guards against hangs only
FOXGLOVE = all(importlib.util.find_spec(m) for m in ('foxglove', 'websockets'))


def soak(*args):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
               PYTHONPATH=os.pathsep.join(p for p in (str(REPO), os.environ.get('PYTHONPATH'))
                                          if p))
    return subprocess.run([sys.executable, str(SOAK), '--domain', str(domains.shifted(DOMAIN)),
                           *args], env=env, capture_output=True, text=True, timeout=TIMEOUT)


def figure(output, key):
    """Return the value printed on the row ``key`` of the soak's table."""
    found = re.search(rf'^{re.escape(key)}\s+(.+)$', output, re.MULTILINE)
    assert found, (key, output)
    return found.group(1)


@pytest.mark.dds
@pytest.mark.slow
@pytest.mark.parametrize('foxglove', [False, pytest.param(True, marks=pytest.mark.skipif(
    not FOXGLOVE, reason='needs foxglove-sdk and websockets (.ci/requirements.txt)'))],
    ids=['plain', 'foxglove'])
def test_a_short_soak_reports_its_figures_and_a_complete_bag(tmp_path, foxglove):
    done = soak('--sim-duration', '20', '--warm-up', '5', '--sample-period', '1',
                '--out', str(tmp_path / 'bags'), *(['--foxglove'] if foxglove else []))
    output = done.stdout
    print(output)
    verdicts = [line for line in output.splitlines() if line.startswith(('PASS', 'FAIL'))]
    assert len(verdicts) == 1, output + done.stderr
    if verdicts[0].startswith('FAIL'):
        # Overruns depend on the machine's load; every other goal must be met.
        reasons = verdicts[0][len('FAIL: '):].split('; ')
        assert all('overrun' in reason for reason in reasons), output
        assert done.returncode == 1
    else:
        assert done.returncode == 0, output + done.stderr
    assert 'MB (goal < 10 MB)' in figure(output, 'RSS growth')
    ticks = int(figure(output, 'ticks').split()[0])
    steps = int(figure(output, 'ticks').rsplit(' ', 1)[1])
    simulated = float(figure(output, 'sim duration').split()[0])
    assert simulated >= 20.0 and steps == pytest.approx(simulated / 0.005, abs=1)
    assert ticks > 0
    messages = figure(output, 'messages')
    assert int(messages.split()[0]) > 0
    assert 'counted = metadata.yaml = MCAP summary; 0 dropped' in messages
    duration = figure(output, 'bag duration')
    assert 'time base sim' in duration
    assert float(duration.split()[0]) == pytest.approx(simulated, abs=10.0)
    (bag,) = (tmp_path / 'bags').iterdir()          # --out keeps the bag
    assert (bag / 'metadata.yaml').is_file()
    assert figure(output, 'bag') == str(bag)
    if not foxglove:
        assert not re.search('^foxglove client', output, re.MULTILINE)
        return
    client = figure(output, 'foxglove client')
    counts = dict(re.findall(r'(/\w+) (\d+)', client))
    assert set(counts) == {'/scene', '/tf', '/telemetry', '/swing_amplitude', '/status'}, client
    assert all(int(n) > 0 for n in counts.values()), client
    assert 'subscribed to 5 channels' in client


@pytest.mark.parametrize('args, says', [
    (['--sim-duration', '20', '--warm-up', '20'], '--warm-up 20: must be below --sim-duration'),
    (['--sim-duration', '-1'], "'-1': a positive number"),
])
def test_bad_options_are_refused_with_one_error_line(args, says):
    done = soak(*args)
    assert done.returncode == 2 and done.stdout == ''
    (line,) = [x for x in done.stderr.splitlines() if 'error:' in x]
    assert says in line, done.stderr


@pytest.mark.dds
def test_a_node_that_does_not_start_is_a_fail(tmp_path):
    config = tmp_path / 'bad.yaml'
    config.write_text('/**:\n  ros__parameters:\n    step: -1.0\n')
    done = soak('--sim-duration', '20', '--warm-up', '5', '--config', str(config))
    assert done.returncode == 1, done.stdout + done.stderr
    (verdict,) = [line for line in done.stdout.splitlines() if line.startswith('FAIL')]
    assert 'the node exited early with status 1' in verdict
    assert 'ERROR: parameter step' in done.stdout   # the node's stderr tail
