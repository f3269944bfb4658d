"""
A sim process and the shell tools (``crane``, ``teleop``) run against it, for the tool tests.

The sim and the tools run from the source tree (``python -m crane_absorber.tools.<name>``)
on one test domain, localhost only. Output goes to files, so a full pipe never blocks a
process; every wait is bounded (a minute guards against a hang, nothing asserts on it).
"""

import contextlib
import io
import os
from pathlib import Path
import subprocess
import sys

import domains

REPO = Path(__file__).resolve().parents[1]
HANG = 120.0                 # bounds a hang only
START_TIMEOUT = '60'         # crane --timeout while the sim starts (kernels may compile)


def tool_env(domain):
    """Return the environment of a sim or a tool on test domain ``domain``."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domains.shifted(domain))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO), env.get('PYTHONPATH', '')) if p)
    return env


def crane_here(domain, argv):
    """Run ``crane.main(argv)`` in this process on test domain ``domain``; see Sim.crane."""
    from crane_absorber.tools import crane
    out, err = io.StringIO(), io.StringIO()
    saved = os.environ.get('ROS_DOMAIN_ID')
    os.environ['ROS_DOMAIN_ID'] = str(domains.shifted(domain))
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = crane.main(argv)
            except SystemExit as stop:       # argparse
                status = stop.code
    finally:
        if saved is None:
            os.environ.pop('ROS_DOMAIN_ID', None)
        else:
            os.environ['ROS_DOMAIN_ID'] = saved
    return subprocess.CompletedProcess(['crane'] + list(argv), status, out.getvalue(),
                                       err.getvalue())


def tool(name):
    """Return the command line of tool ``name`` from the source tree."""
    return [sys.executable, '-m', f'crane_absorber.tools.{name}']


class Sim:
    """A ``sim`` process on one domain, its output in files under ``directory``."""

    def __init__(self, domain, directory, ros_args=()):
        self.domain = domain
        self.directory = Path(directory)
        self.err_path = self.directory / 'sim.err'
        with open(self.directory / 'sim.out', 'w') as out, open(self.err_path, 'w') as err:
            self.process = subprocess.Popen(
                tool('sim') + ['--ros-args', '-p', 'publish.status_period:=0.0']
                + list(ros_args), env=tool_env(domain), stdout=out, stderr=err,
                stdin=subprocess.DEVNULL, cwd=str(self.directory))

    def stderr(self):
        """Return what the sim printed on stderr so far."""
        return self.err_path.read_text()

    def crane(self, *args, namespace=None, timeout='20', process=False):
        """
        Run ``crane`` against this sim; return a CompletedProcess (returncode, stdout, stderr).

        In this process (``crane.main`` on its own ROS context, the domain set in the
        environment for the call) unless ``process``: then as a process of its own.
        """
        options = ['--timeout', timeout] + (['--namespace', namespace] if namespace else [])
        argv = options + list(args)
        if process:
            return subprocess.run(tool('crane') + argv, env=tool_env(self.domain),
                                  capture_output=True, text=True, timeout=HANG,
                                  stdin=subprocess.DEVNULL, cwd=str(self.directory))
        return crane_here(self.domain, argv)

    def wait_ready(self, namespace=None):
        """Wait until the node answers (``crane status``); assert that it did."""
        answer = self.crane('status', namespace=namespace, timeout=START_TIMEOUT)
        assert answer.returncode == 0, (answer.stderr, self.stderr()[-3000:])
        return answer

    def stop(self):
        """End the sim (SIGINT, then SIGKILL after a hang)."""
        if self.process.poll() is None:
            self.process.send_signal(2)
            try:
                self.process.wait(timeout=HANG)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
