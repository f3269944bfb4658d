"""
``teleop``, the keyboard tool: its key decoding and key -> action logic, then against a sim.

The logic runs on a fake link (no DDS, a fake clock). The DDS tests (localhost, domain 50) run
``python -m crane_absorber.tools.teleop`` as a process with its keys fed through a pipe,
against a sim in the namespace /crane7, and watch the crane move.
"""

import io
import os
import pty
import signal
import subprocess
import termios
import time

from crane_absorber.tools import teleop
from crane_absorber.tools.teleop import KeyDecoder, Teleop
import pytest

DOMAIN = 50
NAMESPACE = '/crane7'


# -- keys ------------------------------------------------------------------------------------

def test_arrows_and_plain_keys_are_decoded():
    decoder = KeyDecoder()
    assert decoder.feed(b'\x1b[A\x1b[B\x1b[C\x1b[Dw q') == [
        'up', 'down', 'right', 'left', 'w', ' ', 'q']
    assert decoder.feed(b'\x1bOC') == ['right']             # application cursor mode


def test_a_sequence_split_across_reads_is_kept():
    decoder = KeyDecoder()
    assert decoder.feed(b'g\x1b') == ['g']
    assert decoder.feed(b'[') == []
    assert decoder.feed(b'Cm') == ['right', 'm']


def test_other_sequences_are_dropped_whole_and_a_lone_escape_is_escape():
    decoder = KeyDecoder()
    assert decoder.feed(b'\x1b[15~r\x1b[1;5Cq') == ['r', 'q']    # F5, ctrl+right
    assert decoder.feed(b'\x1b') == []
    assert decoder.flush() == ['escape']
    assert decoder.flush() == []
    assert decoder.feed(b'\x1bx') == ['escape', 'x']


# -- the logic on a fake link ------------------------------------------------------------------

class FakeLink:
    """The calls teleop makes, answered as the node would (hoist limits [5, 40] m)."""

    fqn = '/fake/crane_absorber'

    def __init__(self, **values):
        self.values = {'trolley.max_speed': 1.0, 'bridge.max_speed': 0.6,
                       'travel.command_timeout': 0.5, 'real_time_factor': 1.0,
                       'payload.mass': 5000.0, 'hoist.target_length': 20.0,
                       'tuning.mode': 'manual', 'record.enabled': False,
                       'absorber.locked': False}
        self.values.update(values)
        self.sent = []

    def value(self, name, default=None):
        return self.values.get(name, default)

    def set_value(self, name, value):
        self.sent.append(('set', name, value))
        if name == 'hoist.target_length' and not 5.0 <= value <= 40.0:
            return False, (f'hoist.target_length = {value!r} is not allowed: expected a length '
                           'within the hoist limits [5.0, 40.0] m')
        self.values[name] = value
        return True, ''

    def switch_service(self, name, on):
        self.sent.append(('service', name, on))
        key = {'record': 'record.enabled', 'absorber/lock': 'absorber.locked'}[name]
        self.values[key] = on
        return True, f'{name} {on}'

    def travel(self, vx, vy):
        self.sent.append(('travel', vx, vy))

    def force(self, fx, fy):
        self.sent.append(('force', fx, fy))


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def make(**values):
    link, clock, out = FakeLink(**values), FakeClock(), io.StringIO()
    return Teleop(link, out, clock=clock), link, clock, out


def sent(link, kind):
    return [call[1:] for call in link.sent if call[0] == kind]


def test_arrows_step_the_latched_speeds_within_the_limits():
    tool, link, clock, out = make()
    for key in ['right', 'right', 'up', 'up', 'up', 'left']:
        assert tool.handle(key)
    assert tool.speed == [0.25, 0.6]                     # the bridge held to its 0.6 m/s
    assert sent(link, 'travel')[-1] == (0.25, 0.6)
    assert 'travel: trolley 0.25 m/s, bridge 0.6 m/s' in out.getvalue()
    for _ in range(8):
        tool.handle('right')
    assert tool.speed[0] == 1.0
    tool.handle(' ')
    assert tool.speed == [0.0, 0.0] and sent(link, 'travel')[-1] == (0.0, 0.0)


def test_a_latched_speed_is_resent_within_the_command_timeout():
    tool, link, clock, out = make()
    tool.handle('right')
    assert len(sent(link, 'travel')) == 1
    clock.now += 0.05
    tool.tick()
    assert len(sent(link, 'travel')) == 1                 # not yet due
    clock.now += 0.06
    tool.tick()
    assert sent(link, 'travel') == [(0.25, 0.0), (0.25, 0.0)]
    tool.handle(' ')
    count = len(sent(link, 'travel'))
    clock.now += 1.0
    tool.tick()
    assert len(sent(link, 'travel')) == count             # standing still: nothing to repeat


def test_the_resend_period_follows_the_command_timeout_in_wall_time():
    assert make()[0].resend_period == 0.1
    assert make(**{'travel.command_timeout': 0.15})[0].resend_period == pytest.approx(0.05)
    assert make(**{'real_time_factor': 10.0})[0].resend_period == pytest.approx(0.5 / 30)
    assert make(**{'travel.command_timeout': 0.0})[0].resend_period is None
    assert make(**{'real_time_factor': 1000.0})[0].resend_period == 0.005     # the floor


def test_hoist_keys_step_the_target_and_print_the_node_answer():
    tool, link, clock, out = make(**{'hoist.target_length': 6.0})
    tool.handle('w')
    assert link.values['hoist.target_length'] == 5.0
    assert 'hoist.target_length: 6.0 -> 5.0: accepted' in out.getvalue()
    tool.handle('w')
    assert link.values['hoist.target_length'] == 5.0
    assert out.getvalue().splitlines()[-1] == (
        'hoist.target_length = 4.0: refused: hoist.target_length = 4.0 is not allowed: '
        'expected a length within the hoist limits [5.0, 40.0] m')
    tool.handle('s')
    assert link.values['hoist.target_length'] == 6.0


def test_mode_cycles_and_recording_and_lock_toggle():
    tool, link, clock, out = make(**{'tuning.mode': 'optimal'})
    tool.handle('m')
    tool.handle('m')
    assert sent(link, 'set') == [('tuning.mode', 'paper_den_hartog'), ('tuning.mode', 'manual')]
    tool.handle('r')
    tool.handle('r')
    tool.handle('l')
    assert sent(link, 'service') == [('record', True), ('record', False),
                                     ('absorber/lock', True)]
    assert 'record on: record True' in out.getvalue()


def test_a_gust_ends_after_its_duration_and_quitting_stops_the_crane():
    tool, link, clock, out = make()
    tool.handle('g')
    assert sent(link, 'force') == [(0.02 * 9.81 * 5000.0, 0.0)]
    clock.now += 1.9
    tool.tick()
    assert len(sent(link, 'force')) == 1
    clock.now += 0.2
    tool.tick()
    assert sent(link, 'force')[1:] == [(0.0, 0.0)] * 3
    tool.handle('down')
    assert not tool.handle('q')
    tool.finish()
    assert sent(link, 'travel')[-3:] == [(0.0, 0.0)] * 3


def test_the_loop_reads_a_pipe_until_the_end_of_the_input():
    tool, link, clock, out = make()
    read, write = os.pipe()
    os.write(write, b'\x1b[Cx?')
    os.close(write)
    try:
        teleop.run(tool, read)                        # no q: the end of the input quits
    finally:
        os.close(read)
    assert sent(link, 'travel') == [(0.25, 0.0)] + [(0.0, 0.0)] * 3
    assert 'q             quit (the crane stops)' in out.getvalue()   # ? printed the key map


def test_bad_steps_are_one_sentence(capsys):
    with pytest.raises(SystemExit) as stop:
        teleop.main(['--speed-step', '0'])
    assert stop.value.code == 2
    assert capsys.readouterr().err.endswith(
        "teleop: error: argument --speed-step: '0' is not allowed: expected a finite "
        'number > 0\n')


# -- against a running sim ---------------------------------------------------------------------

@pytest.fixture(scope='module')
def sim(tmp_path_factory):
    pytest.importorskip('rclpy')
    from shell_sim import Sim
    process = Sim(DOMAIN, tmp_path_factory.mktemp('teleop'), ['-r', f'__ns:={NAMESPACE}'])
    try:
        process.wait_ready(namespace=NAMESPACE)
        yield process
    finally:
        process.stop()


@pytest.mark.dds
@pytest.mark.slow
def test_teleop_keys_move_the_trolley_and_hoist_and_q_quits(sim, tmp_path):
    from dds_probe import Probe
    from geometry_msgs.msg import PointStamped
    from shell_sim import HANG, tool, tool_env
    probe = Probe(DOMAIN)
    out_path = tmp_path / 'teleop.out'
    try:
        positions = probe.collect(PointStamped, f'{NAMESPACE}/suspension/position')
        with open(out_path, 'w') as out:
            keys = subprocess.Popen(
                tool('teleop') + ['--namespace', NAMESPACE, '--timeout', '30'],
                env=tool_env(DOMAIN), stdin=subprocess.PIPE, stdout=out,
                stderr=subprocess.STDOUT)

        def printed(text):
            return probe.spin_until(lambda: text in out_path.read_text()
                                    or keys.poll() is not None) and text in out_path.read_text()

        try:
            assert printed('q             quit (the crane stops)'), out_path.read_text()
            keys.stdin.write(b'\x1b[C\x1b[C')
            keys.stdin.flush()
            assert printed('travel: trolley 0.5 m/s, bridge 0 m/s'), out_path.read_text()
            # 0.3 m takes more than 1.5 s at 0.5 m/s^2 up to 0.5 m/s: three command timeouts.
            assert probe.spin_until(lambda: positions and positions[-1].point.x > 0.3)
            keys.stdin.write(b'w')
            keys.stdin.flush()
            assert printed('hoist.target_length: 20.0 -> 19.0: accepted'), out_path.read_text()
            keys.stdin.write(b'q')
            keys.stdin.flush()
            assert keys.wait(timeout=HANG) == 0, out_path.read_text()
        finally:
            if keys.poll() is None:
                keys.kill()
                keys.wait()
        assert out_path.read_text().endswith('teleop: done (the crane is stopped)\n')
        # The quit stopped the trolley: it brakes to a standstill and stays there.
        assert probe.spin_until(lambda: len(positions) > 2 and positions[-1].point.x
                                == positions[-2].point.x)
        answer = sim.crane('get', 'hoist.target_length', namespace=NAMESPACE)
        assert answer.stdout == '19.0\n', answer.stderr
    finally:
        probe.close()


@pytest.mark.dds
def test_teleop_prints_a_refusal_and_ends_with_its_input(sim):
    from shell_sim import HANG, tool, tool_env
    assert sim.crane('hoist', '20', namespace=NAMESPACE).returncode == 0
    done = subprocess.run(
        tool('teleop') + ['--namespace', NAMESPACE, '--timeout', '30', '--hoist-step', '30'],
        env=tool_env(DOMAIN), input=b's', capture_output=True, timeout=HANG)
    assert done.returncode == 0, done.stderr
    assert ('hoist.target_length = 50.0: refused: hoist.target_length = 50.0 is not allowed: '
            'expected a length within the hoist limits [5.0, 40.0] m\n') in done.stdout.decode()
    assert sim.crane('get', 'hoist.target_length', namespace=NAMESPACE).stdout == '20.0\n'


@pytest.mark.dds
@pytest.mark.parametrize('signum, status', [(signal.SIGTERM, 0), (signal.SIGINT, 130)],
                         ids=['SIGTERM', 'SIGINT'])
def test_a_terminal_is_restored_however_teleop_ends(sim, tmp_path, signum, status):
    from shell_sim import HANG, tool, tool_env
    master, slave = pty.openpty()
    before = termios.tcgetattr(slave)
    out_path = tmp_path / 'teleop.out'
    try:
        with open(out_path, 'w') as out:
            keys = subprocess.Popen(tool('teleop') + ['--namespace', NAMESPACE, '--timeout', '30'],
                                    env=tool_env(DOMAIN), stdin=slave, stdout=out,
                                    stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + HANG        # bounds a hang only
            while 'q             quit' not in out_path.read_text() and keys.poll() is None:
                assert time.monotonic() < deadline, out_path.read_text()
                time.sleep(0.05)
            assert termios.tcgetattr(slave)[3] & termios.ICANON == 0     # cbreak: unbuffered
            keys.send_signal(signum)
            assert keys.wait(timeout=HANG) == status, out_path.read_text()
        finally:
            if keys.poll() is None:
                keys.kill()
                keys.wait()
        assert termios.tcgetattr(slave) == before
        assert 'Traceback' not in out_path.read_text()
    finally:
        os.close(master)
        os.close(slave)
