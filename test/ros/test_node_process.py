"""
The ``sim`` executable as a process over real DDS (localhost only, domains 20-27).

* The installed executable is found the way ``ros2 run crane_absorber sim`` finds it:
  ``ament_index_python.get_package_prefix('crane_absorber')`` then
  ``<prefix>/lib/crane_absorber/sim``. The test skips (saying why) only when the package is not
  installed in the running interpreter's prefix (``bash .ci/setup`` installs it in .venv).
* The same tool from the source tree (``python -m crane_absorber.tools.sim``) runs everywhere:
  namespaces, sim time with the EventsExecutor, warnings on stderr, exit codes.
* SIGINT and SIGTERM end the process cleanly (status 0, no traceback) within a second of its
  CPU time. Wall time is not asserted: on a loaded machine the scheduler decides it (the
  wall-clock figure is bench/bench_sim_exit.py's); a minute bounds a hang.
"""

import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from builtin_interfaces.msg import Time  # noqa: E402, I100
from dds_probe import Probe  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
import domains  # noqa: E402 (test helper module)
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros2_run import installed_executable, marker_path  # noqa: E402
from rosgraph_msgs.msg import Clock as ClockMsg  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

pytestmark = pytest.mark.dds
REPO = Path(__file__).resolve().parents[2]
PACKAGE = 'crane_absorber'
START_TIMEOUT = 30.0
EXIT_CPU = 1.0              # the requirement: SIGINT / SIGTERM end the process within a second
EXIT_TIMEOUT = 60.0         # bounds a hang only
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


def installed_sim():
    """Return the sim executable of the package installed in this interpreter's prefix."""
    found = installed_executable('sim')
    if found is None:
        pytest.skip(f'{PACKAGE} is not installed in {sys.prefix} (no {marker_path()}); the '
                    'project venv gets it from bash .ci/setup, a ROS workspace from colcon build')
    executable, prefix = found
    return [str(executable)], prefix


def source_sim():
    return [sys.executable, '-m', 'crane_absorber.tools.sim']


def child_env(domain, python_path=True, ament_prefix=None):
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domains.shifted(domain))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    if python_path:
        env['PYTHONPATH'] = os.pathsep.join(
            p for p in (str(REPO), env.get('PYTHONPATH', '')) if p)
    else:
        env.pop('PYTHONPATH', None)
    if ament_prefix is not None:
        env['AMENT_PREFIX_PATH'] = str(ament_prefix)
    return env


class Sim:
    """A sim process with its output in files (a full pipe can never block it)."""

    def __init__(self, command, env, tmp_path, name):
        self.out = tmp_path / f'{name}.out'
        self.err = tmp_path / f'{name}.err'
        with open(self.out, 'w') as out, open(self.err, 'w') as err:
            self.process = subprocess.Popen(command, env=env, stdout=out, stderr=err,
                                            stdin=subprocess.DEVNULL, cwd=str(tmp_path))

    def stderr(self):
        return self.err.read_text()

    def stop(self, signum):
        """
        Send a signal; return the exit status.

        None if the process is still running after EXIT_TIMEOUT, or if its exit took more than
        EXIT_CPU of CPU time (read from /proc before the signal and from the zombie's stat).
        """
        if self.process.poll() is not None:
            return self.process.returncode
        before = cpu_seconds(self.process.pid)
        self.process.send_signal(signum)
        deadline = time.monotonic() + EXIT_TIMEOUT
        while True:
            state, used = proc_stat(self.process.pid)
            if state == 'Z':
                break
            if time.monotonic() > deadline:
                return None
            time.sleep(0.01)
        status = self.process.wait(timeout=EXIT_TIMEOUT)
        if used - before > EXIT_CPU:
            print(f'the exit took {used - before:.2f} s of CPU', file=sys.stderr)
            return None
        return status

    def kill(self):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


def proc_stat(pid):
    """Return the state letter and CPU seconds (user + system) of process ``pid``."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return fields[0], (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid):
    return proc_stat(pid)[1]


@pytest.fixture
def sims(tmp_path):
    started = []

    def start(command, args, env, name='sim'):
        sim = Sim(command + list(args), env, tmp_path, name)
        started.append(sim)
        return sim

    yield start
    for sim in started:
        sim.kill()


def assert_clean_exit(sim, status):
    assert status == 0, f'exit status {status}\n{sim.stderr()[-3000:]}'
    for sign in ('Traceback', 'FATAL', 'Error occurred', 'context is invalid'):
        assert sign not in sim.stderr(), sim.stderr()[-3000:]


def test_installed_sim_found_like_ros2_run_ends_on_sigint(sims):
    command, prefix = installed_sim()
    domain = 20
    probe = Probe(domain)
    try:
        joints = probe.collect(JointState, '/crane1/joint_states')
        sim = sims(command, ['--ros-args', '-r', '__ns:=/crane1',
                             '-p', 'publish.status_period:=0.5'],
                   child_env(domain, python_path=False, ament_prefix=prefix))
        assert probe.spin_until(lambda: len(joints) >= 10 or sim.process.poll() is not None), \
            sim.stderr()
        assert len(joints) >= 10, sim.stderr()
        assert joints[-1].position[2] == 20.0
        # The newcomer's status line.
        assert probe.spin_until(lambda: 'payload swing' in sim.stderr())
        assert 'config' in sim.stderr() and 'default.yaml' in sim.stderr()
        assert str(prefix) in sim.stderr()          # the installed config, not the repo's
        assert_clean_exit(sim, sim.stop(signal.SIGINT))
    finally:
        probe.close()


@pytest.mark.slow
def test_two_sims_in_two_namespaces_do_not_interfere_and_end_on_sigterm(sims, tmp_path):
    domain = 21
    probe = Probe(domain)
    bags = tmp_path / 'bags'
    try:
        joints = {ns: probe.collect(JointState, f'/{ns}/joint_states')
                  for ns in ('crane1', 'crane2')}
        recording = {'crane1': [], 'crane2': ['-p', 'record.enabled:=true',
                                              '-p', f'record.directory:={bags}']}
        processes = {ns: sims(source_sim(), ['--ros-args', '-r', f'__ns:=/{ns}', '-p',
                                             'real_time_factor:=10.0'] + recording[ns],
                              child_env(domain), ns) for ns in ('crane1', 'crane2')}
        assert probe.spin_until(lambda: all(joints.values())), \
            [p.stderr() for p in processes.values()]
        hoist = {ns: probe.node.create_publisher(Float64, f'/{ns}/hoist_length', RELIABLE)
                 for ns in ('crane1', 'crane2')}
        assert probe.spin_until(lambda: all(p.get_subscription_count() for p in hoist.values()))
        hoist['crane1'].publish(Float64(data=21.0))
        hoist['crane2'].publish(Float64(data=math.nan))
        assert probe.spin_until(lambda: joints['crane1'][-1].position[2] == 21.0)
        assert all(m.position[2] == 20.0 for m in joints['crane2'])
        # The rejection is a warning that names the value.
        assert probe.spin_until(
            lambda: 'rejected hoist_length: hoist.target_length = nan' in
            processes['crane2'].stderr()), processes['crane2'].stderr()
        assert_clean_exit(processes['crane1'], processes['crane1'].stop(signal.SIGTERM))
        assert_clean_exit(processes['crane2'], processes['crane2'].stop(signal.SIGINT))
    finally:
        probe.close()
    # The recording of crane2 was finished on SIGINT: a complete bag with its commands.
    from crane_absorber.bags import open_bag
    (bag_dir,) = bags.iterdir()
    with open_bag(bag_dir, require_metadata=True) as bag:
        topics = bag.topics
    assert topics['/crane2/joint_states'].message_count > 10
    assert topics['/crane2/hoist_length'].message_count == 1


def test_sim_time_follows_an_external_clock_with_the_events_executor(sims):
    domain = 22
    probe = Probe(domain)
    try:
        joints = probe.collect(JointState, '/joint_states')
        sim = sims(source_sim(), ['--executor', 'events', '--ros-args', '-p',
                                  'use_sim_time:=true'], child_env(domain))
        clock = probe.node.create_publisher(ClockMsg, '/clock', RELIABLE)
        now = [50.0]

        def tick():   # a clock source repeats its time, as ros2 bag play --clock does
            t = now[0]
            clock.publish(ClockMsg(clock=Time(sec=int(t), nanosec=int(round((t % 1) * 1e9)))))

        probe.node.create_timer(0.05, tick)
        for k in range(10):
            t = now[0] = 50.0 + 0.5 * k
            assert probe.spin_until(lambda: joints and abs(
                joints[-1].header.stamp.sec + joints[-1].header.stamp.nanosec * 1e-9 - t)
                < 1e-6), (k, sim.stderr())
        assert 'external /clock' in sim.stderr()
        assert_clean_exit(sim, sim.stop(signal.SIGINT))
    finally:
        probe.close()


def run_sim(args, domain=23, timeout=START_TIMEOUT):
    return subprocess.run(source_sim() + list(args), env=child_env(domain),
                          capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def test_bad_configuration_exits_1_with_the_parameter_named(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('crane_absorber:\n  ros__parameters:\n    payload:\n      mass: -5.0\n')
    typo = tmp_path / 'typo.yaml'
    typo.write_text('crane_absorber:\n  ros__parameters:\n    payload:\n      mas: 5.0\n')
    cross = tmp_path / 'cross.yaml'
    cross.write_text('crane_absorber:\n  ros__parameters:\n    absorber:\n'
                     '      arm_length: 1.0\n      side_arm_length: 2.0\n')
    for path, name in ((bad, 'payload.mass'), (typo, 'payload.mas'),
                       (cross, 'absorber.arm_length')):
        result = run_sim(['--config', str(path)])
        assert result.returncode == 1, result.stderr
        assert 'ERROR' in result.stderr and name in result.stderr, result.stderr
        assert 'Traceback' not in result.stderr
    result = run_sim(['--config', 'default', '--ros-args', '-p', 'hoist.max_speed:=20.0'])
    assert result.returncode == 1 and 'hoist.max_speed' in result.stderr, result.stderr
    result = run_sim(['--config', 'no_such_crane'])
    assert result.returncode == 1 and 'case3' in result.stderr, result.stderr


def test_options_errors_exit_2_and_configs_are_listed():
    result = run_sim(['--bogus'])
    assert result.returncode == 2 and 'usage' in result.stderr
    result = run_sim(['--list-configs'])
    assert result.returncode == 0
    assert result.stdout.split() == ['case1', 'case2', 'case3', 'default', 'payload_only',
                                     'spatial', 'spatial_two_units']


def start_status(args, domain=25, timeout=20.0):
    """Return (status, stderr) of a start that should end by itself (None: still running)."""
    try:
        result = run_sim(args, domain, timeout)
    except subprocess.TimeoutExpired as exc:
        err = exc.stderr.decode() if isinstance(exc.stderr, bytes) else (exc.stderr or '')
        return None, err
    return result.returncode, result.stderr


@pytest.mark.slow
def test_every_override_that_does_not_apply_stops_the_start(tmp_path):
    typo = tmp_path / 'typo.yaml'
    typo.write_text('/**:\n  ros__parameters:\n    payload:\n      mas: 5000.0\n')
    other_node = tmp_path / 'other.yaml'
    other_node.write_text('someone_else:\n  ros__parameters:\n    payload:\n      mass: 1.0\n')
    cases = [
        (['-p', 'payload.mass:=abc'], 'payload.mass', 'the command line'),
        (['-p', 'payload.mass:=[1.0,2.0]'], 'payload.mass', 'the command line'),
        (['-p', 'record.enabled:=1'], 'record.enabled', 'the command line'),
        (['-p', 'paylod.mass:=6000.0'], 'paylod.mass', 'the command line'),
        (['-p', 'absorber.mass:=500.0'], 'absorber.mass', 'the command line'),
        (['--params-file', str(typo)], 'payload.mas', str(typo)),
        (['--params-file', str(other_node)], None, str(other_node)),
        (['-p', 'use_sim_time:=1'], 'use_sim_time', 'the command line'),
        (['--params-file', str(tmp_path / 'nonexistent.yaml')], None, 'nonexistent.yaml'),
        (['-p', 'record.directory:='], 'record.directory', 'the command line'),
        (['-p', 'payload.mass:=-5.0'], 'payload.mass', 'the command line'),
        (['-p', 'absorber.arm_length:=1.5'], None, 'the command line'),   # a cross check
    ]
    for args, name, source in cases:
        status, err = start_status(['--ros-args'] + args)
        assert status == 1, (args, status, err[-2000:])
        head = 'ERROR: parameter ' + name + ':' if name else 'ERROR: '
        assert err.startswith(head) and source in err, (args, err[-2000:])
        assert 'Traceback' not in err and 'default.yaml' not in err, (args, err[-2000:])


def test_a_shipped_config_as_params_file_applies_in_a_namespace(sims):
    case1 = REPO / 'config' / 'case1.yaml'
    sim = sims(source_sim(), ['--ros-args', '-r', '__ns:=/crane5', '--params-file', str(case1),
                              '-p', 'real_time_factor:=2.0'], child_env(26))
    deadline = START_TIMEOUT
    probe = Probe(26)
    try:
        assert probe.spin_until(lambda: 'parameters files' in sim.stderr()
                                or sim.process.poll() is not None, timeout=deadline), \
            sim.stderr()
        err = sim.stderr()
        assert 'simulating cable absorber' in err, err
        assert f'parameters files {case1}' in err and 'real_time_factor' in err, err
        assert_clean_exit(sim, sim.stop(signal.SIGINT))
    finally:
        probe.close()


def test_sim_time_without_clock_warns_and_keeps_diagnostics(sims):
    domain = 27
    probe = Probe(domain)
    try:
        diagnostics = probe.collect(DiagnosticArray, '/diagnostics')
        sim = sims(source_sim(), ['--ros-args', '-p', 'use_sim_time:=true'], child_env(domain))
        assert probe.spin_until(lambda: len(diagnostics) >= 2 and sim.stderr().count(
            'waiting for /clock') >= 2 or sim.process.poll() is not None,
            timeout=START_TIMEOUT), sim.stderr()
        assert 'no message on /clock yet' in sim.stderr()
        assert len(diagnostics) >= 2
        assert_clean_exit(sim, sim.stop(signal.SIGINT))
    finally:
        probe.close()
