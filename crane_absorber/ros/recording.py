"""
The node's recording glue that needs no rclpy: bag names, end-of-recording verdicts, status.

:class:`~crane_absorber.ros.node.CraneAbsorberNode` starts and stops a
:class:`~crane_absorber.bags.recorder.Recorder`; this module says what the user is told.
A recording ends *whole* only when the bag was finished (MCAP footer and ``metadata.yaml``)
with every message handed to the writer; anything else (a write failure while recording or
while closing, the bag deleted under the node) is an ERROR that names what is left and what
to do (``salvage``), never a clean finish.
"""

import re

from crane_absorber.live.rig import ERROR, OK, WARN


def bag_name_prefix(fully_qualified_name):
    """
    Return the bag name prefix of a node: its namespace and name, ``/`` as ``_``.

    ``/crane_absorber`` gives ``crane_absorber`` (bags named as before);
    ``/crane5/crane_absorber`` gives ``crane5_crane_absorber``, so that simulators sharing a
    directory never pick the same name.
    """
    return re.sub(r'[^A-Za-z0-9_-]', '_', fully_qualified_name.strip('/')) or 'crane_absorber'


def end_verdict(stats):
    """
    Return ``(whole, message)`` of a stopped recording from its final stats.

    ``whole`` is True for a finished bag; the message is the log line's text.
    """
    if stats.state != 'error':
        return True, (f'recording finished: {stats.path} ({stats.written} messages, '
                      f'{stats.dropped} dropped)')
    reason = stats.last_error or f'the bag writer of {stats.path} stopped'
    where = '' if str(stats.path) in reason else f' (bag {stats.path})'
    return False, (f'recording did not end whole{where}: {reason} ({stats.written} messages '
                   f'on disk, {stats.dropped} dropped)')


def recording_status(recorder, active, failure, failures):
    """
    Return the ``recording`` diagnostic ``(name, level, message, values)``.

    Parameters
    ----------
    recorder : Recorder or None
        The recorder running, or the last one stopped, or None (never recorded).
    active : bool
        True while recording.
    failure : str
        Why the last recording did not end whole, until the user acts ('' otherwise).
    failures : int
        Recordings that did not end whole since the start.

    """
    counted = ('failures', str(failures))
    if recorder is None:
        return ('recording', OK, 'not recording',
                [('state', 'idle'), ('written', '0'), ('dropped', '0'), counted,
                 ('budget_dropped', '0')])
    stats = recorder.stats()
    if active:
        state = stats.state
    else:
        state = 'error' if failure else 'idle'
    values = [('state', state), ('path', stats.path or ''),
              ('written', str(stats.written)), ('buffered', str(stats.buffered)),
              ('dropped', str(stats.dropped)), ('bytes', str(stats.bytes)),
              ('queued', str(stats.queued)), ('last_error', stats.last_error), counted,
              ('budget_dropped', str(stats.budget_dropped))]
    values += [(f'budget_dropped.{topic}', str(count))
               for topic, count in stats.budget_dropped_by_topic]
    if not active and failure:
        return ('recording', ERROR, failure, values)
    if active and stats.state == 'error':
        return ('recording', ERROR, stats.last_error, values)
    if stats.dropped:
        return ('recording', WARN, f'{stats.dropped} message(s) dropped', values)
    if stats.budget_dropped:
        return ('recording', WARN, f'{stats.budget_dropped} command message(s) over the '
                'recording budget not stored', values)
    return ('recording', OK, state, values)
