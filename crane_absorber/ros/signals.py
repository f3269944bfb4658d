"""
How the node's spin loop ends on a signal: SIGINT, SIGTERM and SIGHUP alike, never abruptly.

:class:`ShutdownSignals` takes the three signals over from rclpy (whose handlers it
uninstalls) for as long as the process runs: the first one asks the spin loop to end (it
returns between callbacks, within one ``spin_once`` timeout), after which the caller finishes
the bag and shuts ROS down. Once the loop has ended (:meth:`ShutdownSignals.finishing`) the
three are ignored until the process exits, so that a double Ctrl-C never interrupts the
closing of a bag nor aborts the process (SIGKILL still ends it at once). Handlers can only be
installed from the main thread; elsewhere (tests spinning in a thread) nothing changes and
the loop ends on the context's shutdown alone.
"""

import signal
import sys
import threading

SIGNALS = tuple(getattr(signal, name) for name in ('SIGINT', 'SIGTERM', 'SIGHUP')
                if hasattr(signal, name))
"""The signals that end the node like Ctrl-C does."""


class ShutdownSignals:
    """
    Note the first shutdown signal; ignore the later ones.

    Parameters
    ----------
    name : str
        Who is shutting down, for the stderr note of an ignored signal.
    err : file, optional
        Where the note goes (default ``sys.stderr``).
    pending : list, optional
        The signals an earlier handler of the process took, as a list it appends to (the
        ``sim`` command's, from before ``rclpy.init``): one there counts as received, also
        when it comes while these handlers replace rclpy's.

    """

    def __init__(self, name='crane_absorber', err=None, pending=()):
        """Install the handlers when called from the main thread."""
        self.name = name
        self.err = err
        self.received = []
        # The signals an earlier handler took (a live list): one of them, also one that came
        # while rclpy's handlers were being replaced, counts as received.
        self.pending = pending
        self.installed = threading.current_thread() is threading.main_thread()
        if self.installed:
            try:
                from rclpy.signals import uninstall_signal_handlers
                uninstall_signal_handlers()     # rclpy's would shut down mid-callback
            except Exception:  # noqa: BLE001 - no rclpy handlers: nothing to take over
                pass
            for signum in SIGNALS:
                signal.signal(signum, self._handle)

    def finishing(self):
        """Ignore the three signals from now on: the node is being shut down."""
        if self.installed:
            for signum in SIGNALS:
                signal.signal(signum, signal.SIG_IGN)

    @property
    def requested(self):
        """Return True once a shutdown signal arrived."""
        return bool(self.received) or bool(self.pending)

    def _handle(self, signum, frame):
        self.received.append(signum)
        if len(self.received) > 1:
            err = sys.stderr if self.err is None else self.err
            try:
                print(f'[{self.name}] {signal.Signals(signum).name} ignored: shutting down '
                      '(finishing the recording)', file=err, flush=True)
            except (OSError, ValueError):
                pass                 # stderr closed: nothing to tell
