"""
Time from SIGINT to the sim's exit: the executable's way (``run``) against a plain exit.

Starts the live sim on its default config (its own ROS domain, localhost only) a few times
each way, waits until it has run for a second, sends SIGINT and times the exit:

- ``run``: ``python -m crane_absorber.tools.sim``, what the ``sim`` executable does: once
  the node is destroyed and ROS shut down it flushes its output and leaves with os._exit;
- plain: ``sys.exit(main())``, the interpreter's and the middleware's teardown after it.

Run::

    PYTHONPATH=. .venv/bin/python bench/bench_sim_exit.py
"""

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time

PLAIN = 'import sys; from crane_absorber.tools.sim import main; sys.exit(main())'


def exit_time(command, domain, settle=1.0, timeout=60.0):
    """Return (seconds from SIGINT to the exit, exit status) of one sim run."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    with tempfile.TemporaryDirectory() as folder:
        err_path = os.path.join(folder, 'sim.err')
        with open(err_path, 'w') as err:
            sim = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=err,
                                   stdin=subprocess.DEVNULL, cwd=folder)
        begin = time.monotonic()
        try:
            while 'config ' not in open(err_path).read():
                if sim.poll() is not None or time.monotonic() - begin > timeout:
                    raise RuntimeError(f'the sim did not start: {open(err_path).read()}')
                time.sleep(0.01)
            time.sleep(settle)
            start = time.perf_counter()
            sim.send_signal(signal.SIGINT)
            status = sim.wait(timeout=timeout)
            return time.perf_counter() - start, status
        finally:
            if sim.poll() is None:
                sim.kill()
                sim.wait()


def main(argv=None):
    """Print the exit times both ways, alternating."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=4, help='runs each way (default 4)')
    parser.add_argument('--domain', type=int, default=88, help='ROS domain id (default 88)')
    args = parser.parse_args(argv)
    ways = {'run (the sim executable)': [sys.executable, '-m', 'crane_absorber.tools.sim'],
            'plain sys.exit(main())': [sys.executable, '-c', PLAIN]}
    times = {name: [] for name in ways}
    for _ in range(args.runs):
        for name, command in ways.items():
            seconds, status = exit_time(command, args.domain)
            if status != 0:
                print(f'{name}: exit status {status}')
                return 1
            times[name].append(seconds)
    print(f'2 cores, load average {os.getloadavg()[0]:.2f}; SIGINT after 1 s of the default '
          'config, to the exit:')
    for name, values in times.items():
        shown = ', '.join(f'{v:.3f}' for v in values)
        print(f'   {name}: {shown} s (median {statistics.median(values):.3f} s)')
    first, second = (statistics.median(v) for v in times.values())
    print(f'   plain / run: {second / first:.1f}x')
    return 0


if __name__ == '__main__':
    sys.exit(main())
