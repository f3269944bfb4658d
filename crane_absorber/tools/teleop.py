"""
Drive a running simulator from the keyboard, as turtle_teleop_key drives the turtle.

Usage::

    teleop                               # the simulator /crane_absorber
    teleop --namespace /crane1 --speed-step 0.1 --hoist-step 2

Keys (printed at the start; h prints them again):

    left / right    trolley speed (x) one --speed-step down / up
    down / up       bridge speed (y) one --speed-step down / up
    space           stop the trolley and the bridge
    w / s           hoist up / down: the hoist target one --hoist-step shorter / longer
    g               a gust: an external force on the payload for --gust-duration s
    m               the next tuning mode (manual, den_hartog, optimal, paper_den_hartog)
    r               recording on / off
    l               absorber lock on / off
    q               quit (the crane stops)

The speeds latch: a key changes the commanded speed and the tool repeats the command on
``suspension/cmd_vel`` several times within ``travel.command_timeout``, so the crane keeps
going until space, the opposite key or quitting stops it (or until the tool dies: then the
node's command timeout brakes the crane). Each change prints the node's answer: the new
value, or the reason it was refused.

Standard input need not be a terminal: keys can come from a pipe (``printf 'ww q' |
teleop``); the end of the input quits as ``q`` does. On a terminal, the tool puts it into
cbreak mode (keys unbuffered, not echoed) and restores it on every way out.
"""

import contextlib
import os
import select
import signal
import sys
import termios
import time
import tty

from crane_absorber.errors import check_finite, check_positive, shown
from crane_absorber.live.settings import TUNING_MODES
from crane_absorber.tools import _args, _exits
from crane_absorber.tools import crane

SPEED_STEP = 0.25
HOIST_STEP = 1.0
GUST_DURATION = 2.0

KEY_MAP = (
    ('left / right', 'trolley speed (x) one step down / up'),
    ('down / up', 'bridge speed (y) one step down / up'),
    ('space', 'stop the trolley and the bridge'),
    ('w / s', 'hoist up / down (hoist target one step shorter / longer)'),
    ('g', 'gust (an external force on the payload)'),
    ('m', 'next tuning mode'),
    ('r', 'recording on / off'),
    ('l', 'absorber lock on / off'),
    ('h', 'this key map'),
    ('q', 'quit (the crane stops)'),
)

_ARROWS = {b'A': 'up', b'B': 'down', b'C': 'right', b'D': 'left'}


class KeyDecoder:
    """
    Turn the bytes of a terminal into key names: ``'up'``, ``'left'``, ``' '``, ``'w'``...

    Arrow keys arrive as escape sequences (``ESC [ A`` or, in application mode, ``ESC O A``),
    possibly split across reads; a partial sequence is kept for the next :meth:`feed`. Other
    escape sequences (function keys) are dropped whole.
    """

    def __init__(self):
        """Start with nothing pending."""
        self._pending = b''

    def feed(self, data):
        """Return the keys completed by ``data`` (bytes), in order."""
        buffer = self._pending + bytes(data)
        self._pending = b''
        keys = []
        i = 0
        while i < len(buffer):
            byte = buffer[i:i + 1]
            if byte != b'\x1b':
                keys.append(byte.decode('latin-1'))
                i += 1
                continue
            if i + 1 >= len(buffer):
                self._pending = buffer[i:]
                break
            if buffer[i + 1:i + 2] not in (b'[', b'O'):
                keys.append('escape')
                i += 1
                continue
            end = i + 2         # the sequence ends at its first byte in 0x40..0x7e
            while end < len(buffer) and not 0x40 <= buffer[end] <= 0x7e:
                end += 1
            if end >= len(buffer):
                self._pending = buffer[i:]
                break
            final = buffer[end:end + 1]
            if end == i + 2 and final in _ARROWS:
                keys.append(_ARROWS[final])
            i = end + 1
        return keys

    def flush(self):
        """Return the keys of what is pending when no more bytes come (a lone Escape)."""
        pending, self._pending = self._pending, b''
        return ['escape'] if pending else []


class Teleop:
    """
    The key -> action logic of the tool, on a :class:`crane.Link`-like ``link``.

    ``link`` needs ``value(name, default)``, ``set_value(name, value)``, ``switch_service(name,
    on)``, ``travel(vx, vy)`` and ``force(fx, fy)``; the tests give a fake one. ``clock``:
    a monotonic clock in seconds.
    """

    def __init__(self, link, out, *, speed_step=SPEED_STEP, hoist_step=HOIST_STEP,
                 gust_force=None, gust_duration=GUST_DURATION, clock=time.monotonic):
        """Read the limits and the command timeout of the node; stand still."""
        self.link = link
        self.out = out
        self.clock = clock
        self.speed_step = float(speed_step)
        self.hoist_step = float(hoist_step)
        self.gust_duration = float(gust_duration)
        self.max_speed = (link.value('trolley.max_speed', 1.0),
                          link.value('bridge.max_speed', 1.0))
        self.resend_period = crane.resend_period(link.value('travel.command_timeout', 0.5),
                                                 link.value('real_time_factor', 1.0))
        if gust_force is None:
            gust_force = crane.GUST_WEIGHT_FRACTION * crane.GRAVITY * link.value('payload.mass',
                                                                                 0.0)
        self.gust_force = float(gust_force)
        self.speed = [0.0, 0.0]
        self._last_sent = None
        self._gust_end = None
        self.running = True
        self.handlers = {
            'right': lambda: self.change_speed(0, +1), 'left': lambda: self.change_speed(0, -1),
            'up': lambda: self.change_speed(1, +1), 'down': lambda: self.change_speed(1, -1),
            ' ': self.stop_travel,
            'w': lambda: self.hoist(-1), 's': lambda: self.hoist(+1),
            'g': self.gust, 'm': self.next_mode, 'r': self.toggle_recording,
            'l': self.toggle_lock, 'h': self.print_key_map, '?': self.print_key_map,
            'q': self.quit_loop, '\x03': self.quit_loop, '\x04': self.quit_loop,
        }

    def say(self, text):
        """Print one line of the tool."""
        print(text, file=self.out, flush=True)

    def print_key_map(self):
        """Print the keys and what they do."""
        self.say(f'teleop: driving {getattr(self.link, "fqn", "the simulator")} (speed step '
                 f'{self.speed_step:g} m/s, hoist step {self.hoist_step:g} m)')
        for keys, action in KEY_MAP:
            self.say(f'  {keys:<14}{action}')

    def handle(self, key):
        """Act on one key; return False once the tool should end. Unknown keys are ignored."""
        handler = self.handlers.get(key)
        if handler is not None:
            handler()
        return self.running

    # -- travel ------------------------------------------------------------------------------

    def change_speed(self, axis, sign):
        """One speed step on ``axis`` (0 trolley, 1 bridge), within the node's limit."""
        limit = self.max_speed[axis]
        speed = self.speed[axis] + sign * self.speed_step
        speed = max(-limit, min(limit, round(speed / self.speed_step) * self.speed_step))
        self.speed[axis] = 0.0 if abs(speed) < 1e-12 else speed
        self.send_travel(force=True)
        self.say(f'travel: trolley {self.speed[0]:g} m/s, bridge {self.speed[1]:g} m/s')

    def stop_travel(self):
        """Command both axes to 0."""
        self.speed = [0.0, 0.0]
        self.send_travel(force=True)
        self.say('travel: stop')

    def send_travel(self, force=False):
        """Send the latched speeds (when ``force``, or when one is due)."""
        now = self.clock()
        moving = any(self.speed)
        due = (moving and self.resend_period is not None and self._last_sent is not None
               and now - self._last_sent >= self.resend_period)
        if force or due:
            self.link.travel(*self.speed)
            self._last_sent = now

    # -- parameters and services -------------------------------------------------------------

    def _answer(self, name, before, value, accepted, reason):
        if accepted:
            self.say(f'{name}: {crane.shown_value(before)} -> {crane.shown_value(value)}: '
                     'accepted')
        else:
            self.say(_exits.one_line(f'{name} = {shown(value)}: refused: {reason}'))
        return accepted

    def hoist(self, sign):
        """Move the hoist target one step (-1 up: a shorter cable; +1 down)."""
        before = self.link.value('hoist.target_length')
        if before is None:
            self.say('hoist: the node has no hoist.target_length')
            return
        value = round(before + sign * self.hoist_step, 9)
        answer = self.link.set_value('hoist.target_length', value)
        self._answer('hoist.target_length', before, value, *answer)

    def next_mode(self):
        """Switch to the tuning mode after the current one."""
        before = self.link.value('tuning.mode', TUNING_MODES[0])
        index = TUNING_MODES.index(before) if before in TUNING_MODES else -1
        value = TUNING_MODES[(index + 1) % len(TUNING_MODES)]
        self._answer('tuning.mode', before, value, *self.link.set_value('tuning.mode', value))

    def toggle_recording(self):
        """Start or stop recording through the record service."""
        on = not self.link.value('record.enabled', False)
        success, message = self.link.switch_service('record', on)
        self.say(f'record {"on" if on else "off"}: '
                 + (message if success else f'refused: {message}'))

    def toggle_lock(self):
        """Lock or free the absorber through the absorber/lock service."""
        on = not self.link.value('absorber.locked', False)
        success, message = self.link.switch_service('absorber/lock', on)
        self.say(f'lock {"on" if on else "off"}: '
                 + (message if success else f'refused: {message}'))

    def gust(self):
        """Push the payload with the gust force along x for the gust duration."""
        self.link.force(self.gust_force, 0.0)
        self._gust_end = self.clock() + self.gust_duration
        self.say(f'gust: {self.gust_force:.6g} N along x for {self.gust_duration:g} s')

    # -- the loop ----------------------------------------------------------------------------

    def tick(self):
        """Do what is due: resend the travel command, end a gust."""
        self.send_travel()
        if self._gust_end is not None and self.clock() >= self._gust_end:
            self._end_gust()

    def _end_gust(self):
        self._gust_end = None
        for _ in range(crane.REPEATS):
            self.link.force(0.0, 0.0)
        self.say('gust: over')

    def quit_loop(self):
        """End the loop."""
        self.running = False

    def finish(self):
        """Stop the crane and any gust (when the tool ends, however it ends)."""
        if self._gust_end is not None:
            self._end_gust()
        if any(self.speed) or self._last_sent is not None:
            self.speed = [0.0, 0.0]
            for _ in range(crane.REPEATS):
                self.link.travel(0.0, 0.0)


@contextlib.contextmanager
def terminal(fd):
    """Put the terminal ``fd`` into cbreak mode (when it is one); restore it on every exit."""
    if not os.isatty(fd):
        yield
        return
    saved = termios.tcgetattr(fd)
    try:
        tty.setcbreak(fd)
        yield
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


@contextlib.contextmanager
def stop_signals(teleop):
    """For the duration, SIGTERM and SIGHUP end the loop of ``teleop`` as q does."""
    def stop(signum, frame):
        teleop.quit_loop()

    saved = {signum: signal.signal(signum, stop) for signum in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for signum, handler in saved.items():
            signal.signal(signum, handler)


def run(teleop, fd, decoder=None, spin=None, period=0.02):
    """
    Read keys from ``fd`` and act on them until q, the end of the input or a stop signal.

    The crane is stopped however the loop ends (:meth:`Teleop.finish`).

    ``spin(seconds)``: lets DDS work between keys (the link's).
    """
    decoder = KeyDecoder() if decoder is None else decoder
    try:
        while teleop.running:
            ready, _, _ = select.select([fd], [], [], period)
            keys = []
            if ready:
                data = os.read(fd, 64)
                keys = decoder.feed(data) if data else decoder.flush() + ['q']
            for key in keys:
                if not teleop.handle(key):
                    break
            teleop.tick()
            if spin is not None:
                spin(0.0)
    finally:
        teleop.finish()


@_exits.guarded
def main(argv=None, out=None):
    """Entry point: ``teleop [--namespace NS] [--node NAME] [--speed-step V] ...``."""
    out = sys.stdout if out is None else out
    parser = _args.parser('teleop', __doc__)
    crane.add_target_options(parser)
    positive = _args.number(check_positive)
    parser.add_argument('--speed-step', type=positive, default=SPEED_STEP, metavar='M/S',
                        help='trolley / bridge speed change per key (default: %(default)s)')
    parser.add_argument('--hoist-step', type=positive, default=HOIST_STEP, metavar='M',
                        help='hoist target change per key (default: %(default)s)')
    parser.add_argument('--gust-force', type=_args.number(check_finite), metavar='N',
                        help='force of a gust (default: 2 %% of the payload weight)')
    parser.add_argument('--gust-duration', type=positive, default=GUST_DURATION, metavar='S',
                        help='seconds of a gust, wall clock (default: %(default)s)')
    args = parser.parse_args(argv)
    namespace, node, timeout = crane.target_of(args)
    options = {'speed_step': args.speed_step, 'hoist_step': args.hoist_step,
               'gust_duration': args.gust_duration}
    if args.gust_force is not None:
        options['gust_force'] = args.gust_force
    fd = sys.stdin.fileno()
    with crane.Link(namespace, node, timeout) as link:
        link.wait_for_node()
        teleop = Teleop(link, out, **options)
        teleop.print_key_map()
        with stop_signals(teleop), terminal(fd):
            run(teleop, fd, spin=link.spin)
        link.flush()
    teleop.say('teleop: done (the crane is stopped)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
