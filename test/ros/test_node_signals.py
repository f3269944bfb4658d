"""
Signals on the ``sim`` process (issue 9): SIGHUP like SIGTERM, a second signal never aborts.

The tool from the source tree over real DDS (localhost only, domains 38-39), recording into a
temporary directory; after each signal the process must exit 0 without a traceback or a fatal
error, and the bag must be finished (``metadata.yaml`` and the MCAP summary).
"""

import os
import signal
import time

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from dds_probe import Probe  # noqa: E402, I100
from sensor_msgs.msg import JointState  # noqa: E402
from test_node_process import assert_clean_exit, child_env, Sim, source_sim  # noqa: E402

pytestmark = [pytest.mark.dds, pytest.mark.slow]
SHUTDOWN_TIMEOUT = 60.0   # bounds a hang only


def recording_sim(tmp_path, domain, name):
    """Start a recording sim and wait for its telemetry; return (sim, bags directory)."""
    bags = tmp_path / f'bags_{name}'
    probe = Probe(domain)
    try:
        joints = probe.collect(JointState, '/joint_states')
        sim = Sim(source_sim() + ['--ros-args', '-p', 'record.enabled:=true',
                                  '-p', f'record.directory:={bags}'],
                  child_env(domain), tmp_path, name)
        assert probe.spin_until(lambda: len(joints) >= 20 or sim.process.poll() is not None,
                                timeout=30.0), sim.stderr()
        assert len(joints) >= 20, sim.stderr()
    finally:
        probe.close()
    return sim, bags


def assert_finished_bag(bags):
    from crane_absorber.bags import open_bag
    (bag_dir,) = bags.iterdir()
    assert (bag_dir / 'metadata.yaml').is_file(), sorted(p.name for p in bag_dir.iterdir())
    with open_bag(bag_dir, require_metadata=True) as bag:
        assert bag.topics['/joint_states'].message_count > 10


def signalled(sim, *signals, gap=0.02):
    """Send the signals ``gap`` s apart; return the exit status (None: still running)."""
    for index, signum in enumerate(signals):
        if index:
            time.sleep(gap)
        sim.process.send_signal(signum)
    try:
        return sim.process.wait(timeout=SHUTDOWN_TIMEOUT)
    except Exception:
        sim.process.kill()
        sim.process.wait()
        return None


def test_sighup_finishes_the_bag_like_sigterm(tmp_path):
    sim, bags = recording_sim(tmp_path, 38, 'hup')
    assert_clean_exit(sim, signalled(sim, signal.SIGHUP))
    assert 'recording finished' in sim.stderr()
    assert_finished_bag(bags)


@pytest.mark.parametrize('second', [signal.SIGINT, signal.SIGTERM])
def test_a_second_signal_during_shutdown_does_not_abort(tmp_path, second):
    sim, bags = recording_sim(tmp_path, 39, f'double{int(second)}')
    assert_clean_exit(sim, signalled(sim, signal.SIGINT, second))
    assert 'Aborted' not in sim.stderr()
    assert_finished_bag(bags)
