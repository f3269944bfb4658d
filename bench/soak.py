"""
Soak of the live node with recording on: memory, overruns and the bag after a long run.

Starts the real ``sim`` node (config/default.yaml) as a process with
``-p real_time_factor:=10.0 -p record.enabled:=true`` (the bag in a temporary directory, or
under ``--out``), and until its diagnostics report ``--sim-duration`` s of simulated time
(default 3600: one simulated hour, 6 minutes of wall time at the factor 10):

* samples the node's resident memory (``VmRSS`` of /proc/<pid>/status) every
  ``--sample-period`` s of wall time, its peak (``VmHWM``), its CPU time, the machine's
  1-minute load average (/proc/loadavg: overruns depend on what else runs);
* reads the node's ``simulation`` and ``recording`` diagnostics (the /diagnostics topic):
  sim_time, ticks, sub-steps, overruns, dropped simulated time, the achieved real-time factor,
  the longest tick, the messages written and dropped.

It stops the node with SIGINT on the first diagnostics report at or past the simulated
duration (so the overruns are counted up to the stop), then checks the bag: the node exited 0
and said ``recording finished``; the bag opens as finished (with ``metadata.yaml`` and the
MCAP footer, so it needs no salvage; no lock file or ``.corrupt`` copy left); ``metadata.yaml``
agrees with the MCAP summary and with the messages counted one by one, in total and per
topic; the recorder dropped nothing; ``analyze --json`` runs on it and gives a duration in
simulated time within one diagnostics period of simulated time (``real_time_factor /
publish.diagnostics_rate``, 10 s at the defaults: the resolution with which the soak knows
when the node stopped) of the last reported ``sim_time``.

The RSS at start is sampled on the first diagnostics report at or past ``--warm-up`` s of
simulated time (default 60: the kernels compiled or loaded, the publishers, the recorder and
its first chunks in place); the RSS at end is the last sample, taken just before the SIGINT.
Growth is end - start; MB are 10^6 bytes. Also printed: the least-squares slope of the RSS
samples from the warm-up on, per simulated hour (each sample placed at the simulated time of
the latest report, at most one report period old).

Goals (the PASS/FAIL line): RSS growth < 10 MB, no overrun, the bag complete (every check
above). Exit status 0 on PASS, 1 on FAIL, 2 for invalid options.

Usage::

    PYTHONPATH=. .venv/bin/python bench/soak.py                       # one simulated hour
    PYTHONPATH=. .venv/bin/python bench/soak.py --sim-duration 300    # 30 s of wall time
    .venv/bin/python bench/soak.py --sim .venv/bin/sim                # the installed node

By default the node is the source tree's (``python -m crane_absorber.tools.sim`` with the
repository on PYTHONPATH); ``--sim PATH`` runs an executable instead (its ``analyze`` beside
it checks the bag). Localhost only, on the highest ROS domain ID that no test run or other
soak holds (the test suite's lock files, ``/tmp/crane_absorber-ros-domain-<id>.lock``, held
for the whole soak; test runs claim the lowest free IDs); ``--domain`` names one, taken as
given (the caller answers for it, as a test does with an ID of its own block).

``--foxglove`` soaks the node with its Foxglove server on (:func:`foxglove_parameters`: a free
port; needs foxglove-sdk and websockets, .ci/requirements.txt) and a Foxglove WebSocket client
(bench/foxglove_client.py) connected from the node's first diagnostics report to its exit,
subscribed to every channel: the server's memory, its CPU and its load on the loop are in the
figures. It also prints the messages the client received per channel, and FAILs when the
server closed the connection before the stop, a channel sent nothing, or a channel's latest
message is older than :data:`FOXGLOVE_STALE` s of wall time at the stop.
"""

import argparse
import fcntl
import importlib.util
import json
import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parents[1]
MAX_DOMAIN_ID = 232
DOMAIN_LOCK = '/tmp/crane_absorber-ros-domain-{}.lock'   # the test suite's (test/domains.py)
MB = 1e6
GOAL_GROWTH_MB = 10.0
START_TIMEOUT = 60.0       # s of wall time for the node's first diagnostics
STOP_TIMEOUT = 60.0        # s of wall time from SIGINT to the node's exit
ANALYZE_TIMEOUT = 600.0

FOXGLOVE_STALE = 5.0       # s of wall time: the oldest a channel's latest message may be
FOXGLOVE_NEEDS = {'foxglove': 'foxglove-sdk', 'websockets': 'websockets'}
"""The modules ``--foxglove`` needs (the node's server, the soak's client) and their packages."""


def foxglove_parameters(port):
    """
    Return the node parameters that start its Foxglove server on ``port``, ``{name: text}``.

    ``--foxglove`` passes them to the node (``-p name:=value``), the port a free one
    (:func:`foxglove_client.free_port`, taken when the soak starts).
    """
    return {'foxglove.port': str(int(port))}


# --- the node's process ------------------------------------------------------------------------

def node_command(args, record_dir):
    """(command, environment, what) of the node to soak, and of the analyze beside it."""
    parameters = {'real_time_factor': repr(float(args.rtf)), 'record.enabled': 'true',
                  'record.directory': str(record_dir)}
    if args.foxglove:
        parameters.update(foxglove_parameters(args.foxglove_port))
    ros_args = ['--ros-args'] + [a for name, value in parameters.items()
                                 for a in ('-p', f'{name}:={value}')]
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    if args.sim is None:
        env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO), os.environ.get('PYTHONPATH'))
                                            if p)
        sim = [sys.executable, '-m', 'crane_absorber.tools.sim']
        analyze = [sys.executable, '-m', 'crane_absorber.tools.analyze']
        what = f'source tree ({REPO})'
    else:
        sim = [str(args.sim)]
        analyze = [str(Path(args.sim).with_name('analyze'))]
        what = str(args.sim)
    return sim + ['--config', args.config] + ros_args, analyze, env, what


def proc_status(pid):
    """Return {field: kB} of VmRSS and VmHWM of a process (empty once it is gone)."""
    fields = {}
    try:
        with open(f'/proc/{pid}/status') as stream:
            for line in stream:
                key, _, value = line.partition(':')
                if key in ('VmRSS', 'VmHWM'):
                    fields[key] = int(value.split()[0])
    except OSError:
        pass
    return fields


def cpu_seconds(pid):
    """Return the CPU time (utime + stime) of a process, s (nan once it is gone)."""
    try:
        with open(f'/proc/{pid}/stat') as stream:
            fields = stream.read().rsplit(')', 1)[1].split()
    except OSError:
        return math.nan
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def children(pid):
    """Return the pids of the child processes of ``pid`` (a retune child, say)."""
    found = []
    try:
        for task in os.listdir(f'/proc/{pid}/task'):
            with open(f'/proc/{pid}/task/{task}/children') as stream:
                found += [int(p) for p in stream.read().split()]
    except OSError:
        pass
    return found


def load_average():
    """Return the machine's 1-minute load average."""
    with open('/proc/loadavg') as stream:
        return float(stream.read().split()[0])


# --- the node's diagnostics --------------------------------------------------------------------

class Diagnostics:
    """The node's latest ``simulation`` and ``recording`` figures, and a few over the run."""

    def __init__(self):
        self.simulation = {}
        self.recording = {}
        self.reports = 0
        self.received = None        # time.monotonic() of the latest report
        self.worst_tick_ms = 0.0    # the longest tick of any report
        self.lowest_rtf = math.inf  # the lowest real-time factor achieved, after the warm-up
        self.warm_up = math.inf

    def __call__(self, array):
        for status in array.status:
            name = status.name.rsplit(': ', 1)[-1]
            if name in ('simulation', 'recording'):
                setattr(self, name, {kv.key: kv.value for kv in status.values})
        if not self.simulation:
            return
        self.reports += 1
        self.received = time.monotonic()
        self.worst_tick_ms = max(self.worst_tick_ms, self.number('tick_work_max_ms'))
        achieved = self.number('real_time_factor_achieved')
        if self.sim_time >= self.warm_up and math.isfinite(achieved):
            self.lowest_rtf = min(self.lowest_rtf, achieved)

    def number(self, key, figures=None):
        try:
            return float((self.simulation if figures is None else figures)[key])
        except (KeyError, ValueError):
            return math.nan

    @property
    def sim_time(self):
        value = self.number('sim_time')
        return value if math.isfinite(value) else 0.0


class Probe:
    """An rclpy node on its own Context that listens to the node's /diagnostics."""

    def __init__(self, domain, diagnostics):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(f'soak_probe_{domain}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics,
                                      QoSProfile(depth=100,
                                                 reliability=ReliabilityPolicy.RELIABLE))

    def spin(self, duration):
        end = time.monotonic() + duration
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)


# --- the run -----------------------------------------------------------------------------------

class Run:
    """What one soak measured; filled by :func:`soak`, checked by :func:`verdict`."""

    def __init__(self):
        self.samples = []           # (wall s since start, sim s of the latest report, RSS kB)
        self.start = None           # index of the sample at the end of the warm-up
        self.loads = []
        self.peak_kb = 0
        self.children = set()
        self.child_peak_kb = 0
        self.failures = []
        self.wall = math.nan
        self.cpu = math.nan
        self.exit_status = None
        self.stopped_at_sim = math.nan
        self.bag = None
        self.bag_figures = {}
        self.foxglove = None        # the Foxglove client's figures (--foxglove)


def sample(run, pid, started, sim_time):
    """One RSS, load and child-process sample."""
    status = proc_status(pid)
    if 'VmRSS' in status:
        run.samples.append((time.monotonic() - started, sim_time, status['VmRSS']))
        run.peak_kb = max(run.peak_kb, status.get('VmHWM', 0), status['VmRSS'])
    run.loads.append(load_average())
    kids = children(pid)
    run.children.update(kids)
    if kids:
        run.child_peak_kb = max(run.child_peak_kb,
                                sum(proc_status(k).get('VmRSS', 0) for k in kids))


class Foxglove:
    """The soak's Foxglove client: connected once the node reports, subscribed to every channel."""

    def __init__(self, port):
        self.port = port
        self.client = None
        self.subscribed = None      # time.monotonic() of the subscription
        self.failed = ''

    def connect(self, probe):
        """Connect, wait for every channel's advertisement (the probe spinning), subscribe."""
        import foxglove_client
        sys.path.insert(0, str(REPO))
        from crane_absorber.ros.foxglove_live import CHANNELS
        try:
            self.client = foxglove_client.Client(self.port, keep=False, timeout=START_TIMEOUT)
        except OSError as exc:
            self.failed = f'foxglove: no connection to port {self.port}: {exc}'
            return
        deadline = time.monotonic() + START_TIMEOUT
        while len(self.client.channels()) < len(CHANNELS):
            if time.monotonic() > deadline:
                self.failed = (f'foxglove: {len(self.client.channels())} of '
                               f'{len(CHANNELS)} channels advertised in {START_TIMEOUT:g} s')
                return
            probe.spin(0.05)
        self.client.subscribe(*sorted(self.client.channels()))
        self.subscribed = time.monotonic()

    def wait_heard(self, probe, node):
        """
        Before the stop, spin until every subscribed channel has sent a message.

        A short soak (seconds of wall time) can reach its duration before the first message
        of a slow channel arrives; at most :data:`FOXGLOVE_STALE` s, then :meth:`at_stop`
        reports what stayed silent.
        """
        if self.client is None or self.failed:
            return
        deadline = time.monotonic() + FOXGLOVE_STALE
        topics = list(self.client.subscriptions.values())
        while time.monotonic() < deadline and node.poll() is None:
            if all(self.client.latest(t) is not None for t in topics):
                return
            probe.spin(0.05)

    def at_stop(self, run):
        """Take the client's figures just before the SIGINT; failures into ``run``."""
        if self.failed:
            run.failures.append(self.failed)
            return
        if self.client is None:
            run.failures.append('foxglove: the client never connected (no diagnostics report)')
            return
        now = time.monotonic()
        topics = sorted(self.client.subscriptions.values())
        counts = {t: self.client.count(t) for t in topics}
        run.foxglove = {'port': self.port, 'counts': counts, 'wall': now - self.subscribed}
        if self.client.closed_by_server:
            run.failures.append('foxglove: the server closed the connection before the stop')
        for topic in topics:
            latest = self.client.latest(topic)
            if latest is None:
                run.failures.append(f'foxglove: no message on {topic}')
            elif now - latest > FOXGLOVE_STALE:
                run.failures.append(f'foxglove: the latest message on {topic} is '
                                    f'{now - latest:.1f} s old at the stop')

    def close(self):
        if self.client is not None:
            self.client.close()


def soak(args, record_dir, work_dir):
    """Run the node to ``args.sim_duration`` s of simulated time; return the :class:`Run`."""
    run = Run()
    diagnostics = Diagnostics()
    diagnostics.warm_up = args.warm_up
    command, analyze, env, what = node_command(args, record_dir)
    print(f'node: {what}; ROS_DOMAIN_ID {args.domain}; {" ".join(command[-6:])}', flush=True)
    probe = Probe(args.domain, diagnostics)
    err_path = work_dir / 'sim.err'
    node = None
    foxglove = Foxglove(args.foxglove_port) if args.foxglove else None
    try:
        with open(work_dir / 'sim.out', 'w') as out, open(err_path, 'w') as err:
            node = subprocess.Popen(command, env=env, stdout=out, stderr=err,
                                    stdin=subprocess.DEVNULL, cwd=str(work_dir))
        started = time.monotonic()
        run.loads.append(load_average())
        guard = started + START_TIMEOUT + 3.0 * args.sim_duration / args.rtf
        next_sample = started
        reports = 0
        while True:
            probe.spin(0.05)
            if node.poll() is not None:
                run.failures.append(f'the node exited early with status {node.returncode}')
                break
            now = time.monotonic()
            if now >= next_sample:
                sample(run, node.pid, started, diagnostics.sim_time)
                next_sample += args.sample_period
            if diagnostics.reports != reports:
                reports = diagnostics.reports
                if foxglove is not None and foxglove.client is None and not foxglove.failed:
                    foxglove.connect(probe)        # the node is up: so is its server
                if run.start is None and diagnostics.sim_time >= args.warm_up:
                    sample(run, node.pid, started, diagnostics.sim_time)
                    run.start = len(run.samples) - 1
                if diagnostics.sim_time >= args.sim_duration:
                    break
            if now > guard or (not reports and now > started + START_TIMEOUT):
                run.failures.append(f'the node reached {diagnostics.sim_time:.1f} s of '
                                    f'simulated time in {now - started:.0f} s of wall time '
                                    f'(wanted {args.sim_duration:g} s): stopped')
                break
        if foxglove is not None and node.poll() is None:
            foxglove.wait_heard(probe, node)
        if node.poll() is None:
            sample(run, node.pid, started, diagnostics.sim_time)
            run.cpu = cpu_seconds(node.pid)
            if foxglove is not None:
                foxglove.at_stop(run)    # the client stays connected through the SIGINT
            node.send_signal(signal.SIGINT)
            try:
                run.exit_status = node.wait(timeout=STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                run.failures.append(f'the node did not exit within {STOP_TIMEOUT:g} s of SIGINT')
        run.wall = time.monotonic() - started
        run.loads.append(load_average())
    finally:
        probe.close()
        if node is not None and node.poll() is None:
            node.kill()
            node.wait()
        if foxglove is not None:
            foxglove.close()
    run.stopped_at_sim = diagnostics.sim_time
    run.diagnostics = diagnostics
    stderr = err_path.read_text(errors='replace')
    if run.exit_status not in (0, None):
        run.failures.append(f'the node exited with status {run.exit_status}')
    if 'recording finished' not in stderr:
        run.failures.append("the node did not log 'recording finished'")
    if 'Traceback' in stderr:
        run.failures.append('the node printed a Traceback')
    if run.failures:
        print("--- tail of the node's stderr ---\n" + stderr[-3000:], flush=True)
    check_bag(run, record_dir, analyze, env, args)
    return run


# --- the bag -----------------------------------------------------------------------------------

def check_bag(run, record_dir, analyze, env, args):
    """Check the recording; its figures in ``run.bag_figures``, failures in ``run.failures``."""
    from crane_absorber import bags

    found = sorted(p for p in Path(record_dir).iterdir()) if Path(record_dir).is_dir() else []
    if len(found) != 1 or not found[0].is_dir():
        run.failures.append(f'expected one bag directory in {record_dir}, found {len(found)}')
        return
    directory = run.bag = found[0]
    figures = run.bag_figures
    figures['size'] = sum(p.stat().st_size for p in directory.iterdir() if p.is_file())
    leftovers = [p.name for p in directory.iterdir() if p.name.endswith(('.lock', '.corrupt'))]
    if leftovers:
        run.failures.append(f'bag: left behind: {", ".join(leftovers)}')
    try:
        with bags.open_bag(directory, require_metadata=True) as reader:
            summary = {name: info.message_count for name, info in reader.topics.items()}
            counted = dict.fromkeys(summary, 0)
            for message in reader.messages(raw=True):
                counted[message.topic] = counted.get(message.topic, 0) + 1
            metadata = reader.metadata
            warnings = list(reader.warnings)
    except bags.BagError as exc:
        run.failures.append(f'bag: not finished ({type(exc).__name__}: {exc})')
        return
    listed = {item['topic_metadata']['name']: item['message_count']
              for item in metadata['topics_with_message_count']}
    figures['messages'] = sum(counted.values())
    figures['topics'] = len(counted)
    if warnings:
        run.failures.append('bag: ' + '; '.join(warnings))
    if not listed == summary == counted or metadata['message_count'] != sum(counted.values()):
        run.failures.append(f'bag: message counts disagree: metadata.yaml {listed}, MCAP '
                            f'summary {summary}, counted {counted}')
    recording = run.diagnostics.recording
    figures['dropped'] = recording.get('dropped', '?')
    if recording.get('dropped') != '0':
        run.failures.append(f'recording: {recording.get("dropped", "no")} message(s) dropped')
    start = time.monotonic()
    done = subprocess.run(analyze + [str(directory), '--json'], env=env, capture_output=True,
                          text=True, timeout=ANALYZE_TIMEOUT)
    figures['analyze_wall'] = time.monotonic() - start
    if done.returncode != 0:
        run.failures.append(f'analyze: status {done.returncode}: {done.stderr.strip()[-500:]}')
        return
    document = json.loads(done.stdout)
    time_base = document.get('time')
    if not isinstance(time_base, dict):
        run.failures.append('analyze: no time base in its JSON (an analyze older than its '
                            'simulated time; with --sim, reinstall: bash .ci/setup)')
        return
    figures['duration'] = float(document['duration'])
    figures['time_base'] = f"{time_base['base']} ({time_base['source']})"
    figures['log_duration'] = float(time_base['log_duration'])
    tolerance = args.rtf / float(args.diagnostics_rate)
    figures['tolerance'] = tolerance
    if time_base['base'] != 'sim':
        run.failures.append(f"analyze: time base {time_base['base']!r}, not simulated time")
    if abs(figures['duration'] - run.stopped_at_sim) > tolerance:
        run.failures.append(f"analyze: duration {figures['duration']:.1f} s, the node reported "
                            f'{run.stopped_at_sim:.1f} s of simulated time at the stop '
                            f'(allowed: +-{tolerance:g} s)')


# --- figures -----------------------------------------------------------------------------------

def slope_per_hour(points):
    """Least-squares slope of (sim s, RSS kB) points, MB per simulated hour (nan if < 2)."""
    if len(points) < 2:
        return math.nan
    xs = [p[0] for p in points]
    ys = [p[1] * 1024 / MB for p in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx <= 0.0:
        return math.nan
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx * 3600.0


def verdict(run, args):
    """Print the figures and the PASS/FAIL line; return the exit status."""
    d = run.diagnostics
    after = [] if run.start is None else run.samples[run.start:]
    rows = []
    growth = math.nan
    if after:
        start_kb, end_kb = after[0][2], run.samples[-1][2]
        growth = (end_kb - start_kb) * 1024 / MB
        rows += [('RSS at start', f'{start_kb * 1024 / MB:.2f} MB (on the first report at or '
                  f'after {args.warm_up:g} s simulated: {after[0][1]:.1f} s)'),
                 ('RSS at end', f'{end_kb * 1024 / MB:.2f} MB (last sample, before SIGINT, at '
                  f'{run.samples[-1][1]:.1f} s simulated)'),
                 ('RSS growth', f'{growth:+.2f} MB (goal < {GOAL_GROWTH_MB:g} MB)'),
                 ('RSS slope after warm-up', f'{slope_per_hour([s[1:] for s in after]):+.2f} '
                  f'MB per simulated hour ({len(after)} samples)')]
    else:
        run.failures.append(f'no RSS sample after the {args.warm_up:g} s warm-up')
    rows.append(('RSS peak (VmHWM)', f'{run.peak_kb * 1024 / MB:.2f} MB'))
    kids = 'none'
    if run.children:
        kids = f'{len(run.children)}, peak {run.child_peak_kb * 1024 / MB:.2f} MB together'
    rows.append(('child processes', kids))
    overruns = d.number('overruns')
    ticks = d.simulation.get('ticks', 'not reported by this node')
    rows += [('overruns', f"{d.simulation.get('overruns', '?')} ("
              f"{d.simulation.get('dropped_time', '?')} s of simulated time dropped)"),
             ('ticks', f"{ticks} (loop {d.simulation.get('loop_rate', '?')} Hz), sub-steps "
              f"{d.simulation.get('steps', '?')}"),
             ('longest tick', f"{d.worst_tick_ms:.2f} ms (of the {1e3 / d.number('loop_rate'):g}"
              ' ms period)'),
             ('lowest RTF achieved', f'{d.lowest_rtf:.3g} after the warm-up (requested '
              f'{args.rtf:g})'),
             ('sim duration', f'{run.stopped_at_sim:.3f} s (the last report before SIGINT)'),
             ('wall duration', f'{run.wall:.1f} s, node start to exit'),
             ('node CPU', f'{run.cpu:.1f} s = {100 * run.cpu / run.wall:.1f} % of a core'),
             ('load average (1 min)', f'start {run.loads[0]:.2f}, max {max(run.loads):.2f}, mean '
              f'{sum(run.loads) / len(run.loads):.2f}, end {run.loads[-1]:.2f} on '
              f'{os.cpu_count()} CPUs')]
    if run.foxglove is not None:
        counts = run.foxglove['counts']
        total = sum(counts.values())
        rows.append(('foxglove client', f"port {run.foxglove['port']}, subscribed to "
                     f"{len(counts)} channels for {run.foxglove['wall']:.0f} s: {total} "
                     f"messages ({total / run.foxglove['wall']:.0f} per s; "
                     + ', '.join(f'{t} {n}' for t, n in counts.items()) + ')'))
    b = run.bag_figures
    if run.bag is not None:
        rows.append(('bag', str(run.bag)))
    if 'size' in b:
        rows.append(('bag size', f"{b['size'] / MB:.2f} MB"))
    if 'messages' in b:
        rows.append(('messages', f"{b['messages']} on {b['topics']} topics, counted = "
                     f"metadata.yaml = MCAP summary; {b['dropped']} dropped by the recorder"))
    if 'duration' in b:
        rows.append(('bag duration', f"{b['duration']:.1f} s, time base {b['time_base']} "
                     f"(log time {b['log_duration']:.1f} s); analyze took "
                     f"{b['analyze_wall']:.1f} s"))
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f'{key:<{width}}  {value}')
    if not math.isfinite(growth) or growth >= GOAL_GROWTH_MB:
        run.failures.append(f'RSS growth {growth:+.2f} MB, not < {GOAL_GROWTH_MB:g} MB')
    if overruns != 0:
        run.failures.append(f"{d.simulation.get('overruns', 'unknown')} overrun(s)")
    if run.failures:
        print('FAIL: ' + '; '.join(run.failures))
        return 1
    print(f'PASS: RSS growth {growth:+.2f} MB < {GOAL_GROWTH_MB:g} MB, 0 overruns, the bag '
          'complete')
    return 0


# --- command line ------------------------------------------------------------------------------

def _positive(text):
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f'{text[:80]!r}: a positive number of seconds or a '
                                         'positive factor is allowed')
    return value


def _not_negative(text):
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f'{text[:80]!r}: a number of seconds >= 0 is allowed')
    return value


def _domain(text):
    if not text.isdigit() or int(text) > 232:
        raise argparse.ArgumentTypeError(f'{text[:80]!r}: a ROS_DOMAIN_ID 0-232 is allowed')
    return int(text)


def parse(argv):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--sim-duration', type=_positive, default=3600.0, metavar='S',
                        help='simulated seconds to run (default 3600)')
    parser.add_argument('--rtf', type=_positive, default=10.0, metavar='X',
                        help='real_time_factor of the node (default 10)')
    parser.add_argument('--warm-up', type=_not_negative, default=60.0, metavar='S',
                        help='simulated seconds before the RSS at start is taken (default 60)')
    parser.add_argument('--sample-period', type=_positive, default=5.0, metavar='S',
                        help='wall seconds between RSS samples (default 5)')
    parser.add_argument('--out', type=Path, metavar='DIR',
                        help='record the bag under DIR and keep it (default: a temporary '
                        'directory, removed at the end)')
    parser.add_argument('--sim', type=Path, metavar='PATH',
                        help="the sim executable to soak (default: the source tree's)")
    parser.add_argument('--config', default='default', metavar='NAME|PATH',
                        help="the node's config (default: default)")
    parser.add_argument('--domain', type=_domain, default=None, metavar='ID',
                        help='ROS_DOMAIN_ID, taken as given (default: the highest one no test '
                        'run or soak holds, locked for the soak)')
    parser.add_argument('--foxglove', action='store_true',
                        help="soak with the node's Foxglove server on (a free port) and a "
                        'client subscribed to every channel')
    args = parser.parse_args(argv)
    if args.warm_up >= args.sim_duration:
        parser.error(f'--warm-up {args.warm_up:g}: must be below --sim-duration '
                     f'{args.sim_duration:g}')
    missing = [package for module, package in FOXGLOVE_NEEDS.items()
               if importlib.util.find_spec(module) is None]
    if args.foxglove and missing:
        parser.error(f'--foxglove: needs {" and ".join(missing)} in {sys.executable} (pip '
                     'install -r .ci/requirements.txt)')
    args.foxglove_port = None
    if args.sim is not None and not (args.sim.is_file() and os.access(args.sim, os.X_OK)):
        parser.error(f'--sim {str(args.sim)[:80]!r}: not an executable file')
    if args.sim is not None:
        args.sim = args.sim.absolute()            # the node runs in a directory of its own
    if args.out is not None and args.out.exists() and (not args.out.is_dir() or
                                                       any(args.out.iterdir())):
        parser.error(f'--out {str(args.out)[:80]!r}: not empty (the soak checks the one bag it '
                     'records there)')
    args.diagnostics_rate = 1.0     # publish.diagnostics_rate of the config, read below
    return args


def diagnostics_rate(config):
    """Return publish.diagnostics_rate of the node's config (its default when not set)."""
    sys.path.insert(0, str(REPO))
    import yaml
    from crane_absorber.live import settings
    from crane_absorber.tools import sim
    values = yaml.safe_load(sim.find_config(config).read_text())
    section = values.get('/**', {}).get('ros__parameters', {})
    rate = section.get('publish', {}).get('diagnostics_rate')
    return float(settings.SETTINGS_BY_NAME['publish.diagnostics_rate'].default if rate is None
                 else rate)


def lock_domain(domain_id):
    """Hold the lock file of ROS domain ``domain_id``; return its descriptor, None if held."""
    fd = os.open(DOMAIN_LOCK.format(domain_id), os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return fd


def claim_domain(wanted):
    """Return ``(domain, fd)``: ``wanted`` as given (no lock), else the highest free ID."""
    if wanted is not None:
        return wanted, None
    for domain_id in range(MAX_DOMAIN_ID, 0, -1):
        fd = lock_domain(domain_id)
        if fd is not None:
            return domain_id, fd
    sys.exit(f'ERROR: every ROS domain ID is held by a test run or another soak '
             f'({DOMAIN_LOCK.format("<id>")}); wait for one to end or name a --domain')


def main(argv=None):
    args = parse(argv)
    args.domain, _domain_lock = claim_domain(args.domain)   # held until the process ends
    args.diagnostics_rate = diagnostics_rate(args.config)
    if args.foxglove:
        import foxglove_client
        args.foxglove_port = foxglove_client.free_port()
    print(f'soak: {args.sim_duration:g} s simulated at real_time_factor {args.rtf:g} '
          f'(about {args.sim_duration / args.rtf:.0f} s of wall time), recording; RSS every '
          f'{args.sample_period:g} s, warm-up {args.warm_up:g} s simulated'
          + (f'; Foxglove server on port {args.foxglove_port}, a client on every channel'
             if args.foxglove else ''), flush=True)
    work_dir = Path(tempfile.mkdtemp(prefix='crane_soak_'))
    record_dir = args.out if args.out is not None else work_dir / 'bags'
    try:
        run = soak(args, record_dir, work_dir)
        return verdict(run, args)
    finally:
        shutil.rmtree(work_dir, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main())
