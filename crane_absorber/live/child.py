"""
A child Python process that computes ``function(*args)`` for its parent, one call at a time.

The retune worker uses it so that a tuning search does not share the GIL with the live loop
(:class:`crane_absorber.live.retune.RetuneWorker`). The protocol is pickle over the child's
stdin and a private copy of its stdout, each message preceded by its length (8 bytes): the
parent writes ``(function, args)``, the child answers ``('returned', value)`` or
``('raised', exception)`` (also when the request itself cannot be unpickled there). The
child runs in its own session, so Ctrl-C in a terminal and SIGHUP reach only the parent,
which ends the child by closing its stdin (the child also ends when the parent dies: its
stdin reaches end of file).
Started as ``python -m crane_absorber.live.child``; the package it imports is the parent's.
"""

import os
import pickle
import signal
import struct
import subprocess
import sys

from crane_absorber.errors import ChildDied, ModelError

_LENGTH = struct.Struct('>Q')


def write_message(stream, obj):
    """Write ``obj`` pickled, after its length."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)
    stream.flush()


def read_message(stream):
    """Return the bytes of the next message; raise EOFError at the end of ``stream``."""
    head = stream.read(_LENGTH.size)
    if len(head) < _LENGTH.size:
        raise EOFError('no message')
    (length,) = _LENGTH.unpack(head)
    data = stream.read(length)
    if len(data) < length:
        raise EOFError('message cut short')
    return data


def exit_reason(returncode):
    """Return how a process ended, from its return code: 'killed by SIGKILL', 'exited ...'."""
    if returncode is None:
        return 'still running'
    if returncode < 0:
        try:
            return f'killed by {signal.Signals(-returncode).name}'
        except ValueError:
            return f'killed by signal {-returncode}'
    return f'exited with status {returncode}'


class Child:
    """
    The parent's side: :meth:`call` starts the child when needed and waits for its answer.

    :attr:`last_exit` says how the last child that ended unasked ended ('' while none did):
    its exit signal or status, or why it could not start.
    """

    def __init__(self):
        """Start with no child process."""
        self._process = None
        self.starts = 0
        self.last_exit = ''

    @property
    def pid(self):
        """Return the child's process id, or None while there is none."""
        return None if self._process is None else self._process.pid

    def call(self, function, *args):
        """
        Return ``function(*args)`` computed in the child; raise what it raised there.

        ``function`` must be importable by name and its arguments must pickle. Raises
        :class:`ChildDied` when the child ends before answering (the next call starts a
        new one).
        """
        process = self._start()
        try:
            write_message(process.stdin, (function, args))
            status, value = pickle.loads(read_message(process.stdout))
        except (EOFError, OSError, pickle.UnpicklingError) as exc:
            ended = exit_reason(self.stop())
            self.last_exit = ended if isinstance(exc, EOFError) else f'{exc!r}, then {ended}'
            raise ChildDied('the retune process ended before it answered '
                            f'({self.last_exit})') from None
        if status == 'raised':
            raise value
        return value

    def ended(self):
        """
        Return how the child ended if it ended by itself since the last call, else ''.

        Its pipes are closed then (the next call starts a new one); :attr:`last_exit` says the
        same.
        """
        process = self._process
        if process is None or process.poll() is None:
            return ''
        self.last_exit = exit_reason(self.stop())
        return self.last_exit

    def _start(self):
        if self._process is not None and self._process.poll() is None:
            return self._process
        package_root = os.path.dirname(os.path.dirname(os.path.dirname(__file__)))
        env = dict(os.environ)
        env['PYTHONPATH'] = os.pathsep.join(
            [package_root] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
        try:
            self._process = subprocess.Popen(
                [sys.executable, '-m', 'crane_absorber.live.child'], env=env,
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, start_new_session=True)
        except OSError as exc:
            self._process = None
            self.last_exit = f'could not start: {exc}'
            raise ChildDied(f'cannot start the retune process: {exc}') from None
        self.starts += 1
        return self._process

    def stop(self, timeout=2.0):
        """
        End the child: close its stdin, then kill it if it does not end in time.

        Return its return code (negative: the signal that ended it; None: there was none).
        """
        process, self._process = self._process, None
        if process is None:
            return None
        try:
            process.stdin.close()
        except OSError:
            pass
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        process.stdout.close()
        return process.returncode


def serve(requests, answers):
    """Answer ``(function, args)`` requests until ``requests`` ends (the child's loop)."""
    while True:
        try:
            data = read_message(requests)
        except (EOFError, OSError):         # the parent closed the pipe, or is gone
            return
        try:
            function, args = pickle.loads(data)
            answer = ('returned', function(*args))
        except Exception as exc:  # noqa: BLE001 - every failure goes back to the parent
            answer = ('raised', exc)
        try:
            pickle.dumps(answer)
        except Exception as exc:  # noqa: BLE001 - an answer that does not pickle
            answer = ('raised', ModelError(f'the retune process cannot send back: {exc!r}'))
        try:
            write_message(answers, answer)
        except OSError:                     # the parent is gone: nobody to answer
            return


def main():
    """Serve on stdin and a private copy of stdout; prints go to stderr."""
    answers = os.fdopen(os.dup(sys.stdout.fileno()), 'wb')
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    serve(sys.stdin.buffer, answers)


if __name__ == '__main__':
    main()
