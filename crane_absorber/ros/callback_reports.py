"""
rclpy's own report of an exception in a callback, sent to DEBUG.

rclpy's EventsExecutor logs an exception that escapes a callback through the node's logger
before it raises it on from ``spin_once``: FATAL ``Exception in 'timers' callback: ...`` and
WARN ``Error occurred at:`` with the traceback. The package reports every such exception
itself: :func:`crane_absorber.ros.node.spin` ends quietly on one that the shutdown caused (a
publish after the context ended) and raises any other on, which the command prints as one
``ERROR:`` line (:mod:`crane_absorber.tools._exits`; the traceback with
``CRANE_ABSORBER_DEBUG=1``). :func:`quiet` gives a node a logger that logs those two reports
at DEBUG (``--ros-args --log-level crane_absorber:=debug`` shows them) and everything else as
before.
"""

from rclpy.impl.rcutils_logger import RcutilsLogger

#: The starts of the EventsExecutor's two reports of an exception in a callback.
REPORT = "Exception in '"
TRACE = 'Error occurred at:\n'


def is_report(message):
    """Return True for the EventsExecutor's report of an exception in a callback."""
    return isinstance(message, str) and (
        (message.startswith(REPORT) and "' callback: " in message) or message.startswith(TRACE))


class CallbackReports(RcutilsLogger):
    """
    A node's logger that logs rclpy's reports of an exception in a callback at DEBUG.

    The executor reports with ``fatal`` and ``warn``; the package logs with ``warning``,
    ``error`` and ``info``, which stay as they are.
    """

    def fatal(self, message, **kwargs):
        """Log at FATAL, or at DEBUG for the executor's report (see :func:`is_report`)."""
        if is_report(message):
            return self.debug(message)
        return super().fatal(message, **kwargs)

    def warn(self, message, **kwargs):
        """Log at WARN, or at DEBUG for the executor's traceback (see :func:`is_report`)."""
        if is_report(message):
            return self.debug(message)
        return super().warn(message, **kwargs)


def quiet(node):
    """
    Give ``node`` a :class:`CallbackReports` logger of the same name; return it.

    The executor asks the node for its logger (``node.get_logger()``) when a callback
    raises; so does the node itself for every line it logs.
    """
    logger = CallbackReports(node.get_logger().name)
    node.get_logger = lambda: logger
    return logger


__all__ = ['CallbackReports', 'is_report', 'quiet']
