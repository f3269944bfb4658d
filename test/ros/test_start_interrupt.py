"""
SIGINT and SIGTERM at any instant of the sim's start end it cleanly (domain 34, localhost only).

From the moment the start's handlers are in place (``crane_absorber/tools/__init__.py``, before
the heavy imports; seen from outside in ``/proc/<pid>/status``: SIGTERM caught) through the
imports, the kernels' compilation (a cold kernel cache), ROS's start, the node's construction
and the first ticks: status 0, exactly one line naming the signal, no traceback, no rcl
complaint about /rosout. A start that records (``record.enabled``) builds the node to the end
and finishes the bag.
"""

import os
from pathlib import Path
import queue
import shutil
import signal
import subprocess
import sys
import threading
import time

import domains  # test helper module
import pytest

pytestmark = pytest.mark.dds

REPO = Path(__file__).resolve().parents[2]
DOMAIN = 34
HANG_LIMIT = 120.0           # s: a hang only; every wait ends on its condition


def _env(**extra):
    env = dict(os.environ, **extra, ROS_DOMAIN_ID=str(domains.shifted(DOMAIN)),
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


MODULE = [sys.executable, '-m', 'crane_absorber.tools.sim']
BAD_SIGNS = ('Traceback', 'internal error', 'RCLError', 'FATAL', 'Failed to publish',
             'KeyboardInterrupt')


def _default_signals():
    """Return the command prefix that starts the child with SIGINT and SIGTERM at default."""
    env = shutil.which('env')
    if env and subprocess.run([env, '--default-signal=INT,TERM', 'true']).returncode == 0:
        return [env, '--default-signal=INT,TERM']
    return []   # a background job's ignored SIGINT stays ignored until the handlers replace it


def _caught(pid):
    """Return the signal numbers ``pid`` catches (its SigCgt), or None once it has ended."""
    try:
        with open(f'/proc/{pid}/status') as stream:
            for line in stream:
                if line.startswith('SigCgt:'):
                    mask = int(line.split()[1], 16)
                    return {n for n in range(1, 65) if mask >> (n - 1) & 1}
    except OSError:
        return None
    return set()


class Child:
    """The sim in a process of its own, its output read by a thread, line by line."""

    def __init__(self, args=(), command=None, **env):
        self.process = subprocess.Popen(
            _default_signals() + (command or MODULE) + list(args), env=_env(**env),
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines = []
        self._queue = queue.Queue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.process.stdout:
            self._queue.put(line)
        self._queue.put(None)

    def wait_line(self, text):
        """Wait for a line holding ``text`` (every line kept); False if the output ended."""
        deadline = time.monotonic() + HANG_LIMIT
        while time.monotonic() < deadline:
            try:
                line = self._queue.get(timeout=1.0)
            except queue.Empty:
                continue
            if line is None:
                return False
            self.lines.append(line)
            if text in line:
                return True
        return False

    def wait_handlers(self):
        """Wait until the start's handlers are in place: SIGTERM caught (Python never does)."""
        deadline = time.monotonic() + HANG_LIMIT
        while time.monotonic() < deadline:
            caught = _caught(self.process.pid)
            if caught is None or signal.SIGTERM in caught:
                return caught is not None
            time.sleep(0.002)
        return False

    def end(self, signum):
        """Send ``signum``; return (status, output) once the process ended."""
        self.process.send_signal(signum)
        try:
            status = self.process.wait(timeout=HANG_LIMIT)
        finally:
            if self.process.poll() is None:
                self.process.kill()
                self.process.wait()
        self._reader.join(timeout=HANG_LIMIT)
        while True:
            try:
                line = self._queue.get_nowait()
            except queue.Empty:
                break
            if line is not None:
                self.lines.append(line)
        return status, ''.join(self.lines)


def _check_end(status, text, signum):
    name = signal.Signals(signum).name
    assert status == 0, text[-3000:]
    about = [line for line in text.splitlines() if name in line]
    assert len(about) == 1 and 'stop' in about[0], text[-3000:]
    for sign in BAD_SIGNS:
        assert sign not in text, text[-3000:]


INSTANTS = [0.0, 0.05, 0.2, 0.5, 1.0, 2.0]
"""Delays after the handlers are in place, s: imports, config, kernels, ROS, node, ticks."""


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
@pytest.mark.parametrize('delay', INSTANTS)
def test_a_signal_at_an_instant_of_the_start_ends_it_with_status_0_and_one_line(signum, delay):
    child = Child()
    assert child.wait_handlers(), 'the sim ended before its handlers were in place'
    time.sleep(delay)
    _check_end(*child.end(signum), signum)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
@pytest.mark.parametrize('moment', ['compiling', 'simulating', 'running'])
def test_a_signal_at_a_stage_of_the_start_ends_it_with_status_0_and_one_line(
        signum, moment, tmp_path):
    # A cold kernel cache: the start says it compiles, and the signal comes then.
    child = Child(CRANE_ABSORBER_CACHE=str(tmp_path / 'cache'))
    if moment == 'running':
        assert child.wait_line('config '), ''.join(child.lines)   # the last line before spin
        time.sleep(1.0)             # ticks at 100 Hz
    else:
        assert child.wait_line(moment), ''.join(child.lines)
    status, text = child.end(signum)
    _check_end(status, text, signum)
    if moment == 'compiling':
        assert 'simulating' not in text, text       # it did not go on to build the node


def test_a_signal_while_a_recording_start_is_built_finishes_the_bag(tmp_path):
    # The node opened its bag while it was being built: the start defers the signal, builds
    # the node to the end and ends it as a shutdown does.
    child = Child(['--ros-args', '-p', 'record.enabled:=true',
                   '-p', f'record.directory:={tmp_path}'])
    assert child.wait_line('recording into'), ''.join(child.lines)
    status, text = child.end(signal.SIGINT)
    _check_end(status, text, signal.SIGINT)
    bags = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert len(bags) == 1 and (bags[0] / 'metadata.yaml').is_file(), text


INSTALLED_SIM = Path(sys.prefix) / 'bin' / 'sim'
HOOK = 'crane_absorber_start_signals.pth'
"""The venv's start-up hook (written by .ci/setup): the handlers while the interpreter starts."""


def _hook_installed():
    import site
    return INSTALLED_SIM.is_file() and any(
        (Path(p) / HOOK).is_file() for p in site.getsitepackages())


needs_hook = pytest.mark.skipif(
    not _hook_installed(), reason='no venv start-up hook (.ci/setup writes it; a colcon or '
    'system install gets the handlers with the package import, tested above)')

PROBE = (
    'import signal, sys\n'
    'print(*(getattr(signal.getsignal(s), "__qualname__", "default") '
    'for s in (signal.SIGINT, signal.SIGTERM)), "crane_absorber" in sys.modules)\n')


@needs_hook
def test_the_venv_hook_puts_the_handlers_in_before_the_first_line_of_a_sim_script(tmp_path):
    # A script named sim finds the start's handlers in place on its first line, through the
    # ROS wheels' re-execution of the interpreter; any other program finds Python's own and
    # no crane_absorber imported.
    for name, expected in (('sim', ['StartSignals._handle'] * 2 + ['True']),
                           ('other', ['default_int_handler', 'default', 'False'])):
        script = tmp_path / name
        script.write_text(f'#!{sys.executable}\n' + PROBE)
        script.chmod(0o755)
        done = subprocess.run([str(script)], capture_output=True, text=True, env=_env(),
                              timeout=HANG_LIMIT)
        assert done.stdout.split() == expected, done.stdout + done.stderr


@needs_hook
@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
@pytest.mark.parametrize('delay', [0.0, 0.01, 0.03])
def test_a_signal_as_the_installed_sim_starts_ends_it_with_status_0_and_one_line(
        signum, delay):
    # The first handler is the hook's (site is still reading the .pth files): from then on,
    # before the package, numpy or rclpy are imported, a signal is one line and status 0.
    child = Child(command=[str(INSTALLED_SIM)])
    assert child.wait_handlers(), 'the sim ended before its handlers were in place'
    time.sleep(delay)
    _check_end(*child.end(signum), signum)
