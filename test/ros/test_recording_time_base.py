"""
A real recording at real_time_factor 5 analysed in simulated time (domain 76, localhost only).

``sim --ros-args -p record.enabled:=true -p real_time_factor:=5.0`` (the default 20 m crane,
no /clock: its messages are stamped and logged with the wall clock) records until its
diagnostics report 90 s of simulated time, then ends on SIGTERM; the ``analyze`` command's
JSON gives the payload's dominant frequency at the pendulum's, sqrt(g / l) / 2 pi from the
configuration, not at five times it, and says that its time is simulated. The commands run
from the source tree (``python -m crane_absorber.tools.<name>``), the code under test.
"""

import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys

import pytest
import yaml

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

from dds_probe import Probe  # noqa: E402, I100
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
import domains  # noqa: E402 (test helper module)

pytestmark = [pytest.mark.dds, pytest.mark.slow]
REPO = Path(__file__).resolve().parents[2]
DOMAIN = 76
RTF = 5.0
SIMULATED = 90.0          # s of simulated time recorded: 10 swing periods
TIMEOUT = 120.0           # guards against hangs only


def environment():
    return dict(os.environ, ROS_DOMAIN_ID=str(domains.shifted(DOMAIN)),
                ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
                PYTHONPATH=os.pathsep.join(p for p in (str(REPO),
                                                       os.environ.get('PYTHONPATH', '')) if p))


def sim_time(messages):
    """Return the last ``sim_time`` of the node's simulation status in diagnostics, or None."""
    for message in reversed(messages):
        for status in message.status:
            if status.name.endswith(': simulation'):
                values = {kv.key: kv.value for kv in status.values}
                return float(values['sim_time'])
    return None


def pendulum_frequency():
    """sqrt(g / l) / 2 pi of the default configuration's payload, Hz."""
    config = yaml.safe_load((REPO / 'config' / 'default.yaml').read_text())
    values = config['/**']['ros__parameters']
    return math.sqrt(values['gravity'] / values['payload']['cable_length']) / (2 * math.pi)


def test_a_recording_at_rtf_5_is_analysed_in_simulated_time(tmp_path):
    probe = Probe(DOMAIN, timeout=TIMEOUT)
    bags_dir = tmp_path / 'bags'
    sim = None
    try:
        diagnostics = probe.collect(DiagnosticArray, '/diagnostics')
        with open(tmp_path / 'sim.err', 'w') as err:
            sim = subprocess.Popen(
                [sys.executable, '-m', 'crane_absorber.tools.sim', '--ros-args',
                 '-p', 'record.enabled:=true', '-p', f'record.directory:={bags_dir}',
                 '-p', f'real_time_factor:={RTF}'],
                env=environment(), stdout=subprocess.DEVNULL, stderr=err,
                stdin=subprocess.DEVNULL, cwd=str(tmp_path))
        reached = probe.spin_until(lambda: sim.poll() is not None or (
            (sim_time(diagnostics) or 0.0) >= SIMULATED))
        stderr = (tmp_path / 'sim.err').read_text()
        assert reached and sim.poll() is None, stderr[-3000:]
        sim.send_signal(signal.SIGTERM)
        assert sim.wait(timeout=TIMEOUT) == 0, (tmp_path / 'sim.err').read_text()[-3000:]
    finally:
        probe.close()
        if sim is not None and sim.poll() is None:
            sim.kill()
            sim.wait()
    (bag,) = bags_dir.iterdir()
    done = subprocess.run([sys.executable, '-m', 'crane_absorber.tools.analyze', str(bag),
                           '--json'], env=environment(), capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    time = document['time']
    assert time['base'] == 'sim' and time['source'] == 'diagnostics', time
    assert time['differs_from_log'] and time['rate'] > 1.5, time
    assert document['duration'] >= 0.9 * SIMULATED, time
    assert any(note.startswith('time: simulated, from the simulation diagnostics')
               for note in document['notes']), document['notes']
    expected = pendulum_frequency()
    (payload,) = [b for b in document['bodies'] if b['role'] == 'payload']
    found = payload['dominant_frequencies'][0]['frequency']
    print(f'payload: {found:.5f} Hz, pendulum {expected:.5f} Hz; {document["duration"]:.2f} s '
          f'simulated in {time["log_duration"]:.2f} s of log time (x{time["rate"]:.3f})')
    assert found == pytest.approx(expected, rel=0.02), payload
