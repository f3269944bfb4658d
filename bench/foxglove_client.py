"""
A Foxglove WebSocket protocol client, for the node's live Foxglove server (``foxglove.port``).

It speaks the protocol itself (subprotocol ``foxglove.sdk.v1``, over the ``websockets``
package): serverInfo, advertise and status in as JSON, subscribe, binary messageData frames,
getParameters / setParameters, a client advertise and binary clientMessageData out. A thread
files what the server sends. Used by test/ros/test_foxglove_live.py (which reads the
messages) and bench/soak.py (which counts them per channel for the whole soak:
``keep=False``).
"""

import json
import socket
import struct
import threading
import time

SUBPROTOCOL = 'foxglove.sdk.v1'
WAIT = 30.0           # guards against hangs only: every wait ends on its condition


def free_port():
    """Return a TCP port free on 127.0.0.1 now."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class Client:
    """
    A Foxglove WebSocket protocol client; a thread files what the server sends.

    Parameters
    ----------
    port : int
        The server's port on 127.0.0.1.
    keep : bool
        Keep every binary message (``data``); False: count them per subscription only
        (``counts``, ``last``), for a long run.
    timeout : float
        Longest wait, s, for the server to accept the connection (a node still starting
        refuses it: tried again every 0.5 s).

    """

    def __init__(self, port, keep=True, timeout=WAIT):
        """Connect (trying again until ``timeout`` while the port refuses) and start reading."""
        from websockets.sync.client import connect

        options = {'subprotocols': [SUBPROTOCOL], 'max_size': None, 'open_timeout': WAIT}
        deadline = time.monotonic() + timeout
        while True:
            try:
                try:
                    self.ws = connect(f'ws://127.0.0.1:{port}', legacy=True, **options)
                except TypeError:   # websockets before 16 has no legacy flag (and needs none)
                    self.ws = connect(f'ws://127.0.0.1:{port}', **options)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        self.keep = keep
        self.texts = []
        self.data = []            # (subscription id, log time, payload), when kept
        self.counts = {}          # subscription id -> binary messages received
        self.last = {}            # subscription id -> time.monotonic() of the latest
        self.subscriptions = {}   # id -> topic
        self.closed_by_server = False
        self._closing = False
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        try:
            for message in self.ws:
                if isinstance(message, str):
                    self.texts.append(json.loads(message))
                elif message[0] == 1:
                    sub, stamp = struct.unpack_from('<IQ', message, 1)
                    self.counts[sub] = self.counts.get(sub, 0) + 1
                    self.last[sub] = time.monotonic()
                    if self.keep:
                        self.data.append((sub, stamp, message[13:]))
        except Exception:         # noqa: BLE001 - the connection closed
            pass
        self.closed_by_server = not self._closing

    def ops(self, op):
        """Return the JSON messages of the server whose ``op`` is ``op``."""
        return [m for m in list(self.texts) if m['op'] == op]

    def channels(self):
        """Return ``{topic: channel}`` of every channel advertised so far."""
        return {c['topic']: c for m in self.ops('advertise') for c in m['channels']}

    def send(self, **message):
        """Send one JSON message."""
        self.ws.send(json.dumps(message))

    def subscribe(self, *topics):
        """Subscribe to the channels of ``topics`` (advertised already)."""
        channels = self.channels()
        subscriptions = []
        for topic in topics:
            sub = len(self.subscriptions) + 1
            self.subscriptions[sub] = topic
            subscriptions.append({'id': sub, 'channelId': channels[topic]['id']})
        self.send(op='subscribe', subscriptions=subscriptions)

    def count(self, topic):
        """Return the binary messages received on ``topic``."""
        return sum(n for sub, n in list(self.counts.items())
                   if self.subscriptions.get(sub) == topic)

    def latest(self, topic):
        """Return time.monotonic() of the latest message on ``topic`` (None before the first)."""
        times = [t for sub, t in list(self.last.items()) if self.subscriptions.get(sub) == topic]
        return max(times) if times else None

    def messages(self, topic):
        """Return the payloads received on ``topic`` (``keep=True``)."""
        return [p for sub, _, p in list(self.data) if self.subscriptions.get(sub) == topic]

    def json_messages(self, topic):
        """Return the JSON payloads received on ``topic``, decoded."""
        return [json.loads(p) for p in self.messages(topic)]

    def answer(self, request_id):
        """Return ``{name: value}`` of the parameterValues answering ``request_id``, or None."""
        found = [m for m in self.ops('parameterValues') if m.get('id') == request_id]
        return {p['name']: p.get('value') for p in found[0]['parameters']} if found else None

    def publish(self, channel_id, payload):
        """Send one clientMessageData frame on the client channel ``channel_id``."""
        self.ws.send(b'\x01' + struct.pack('<I', channel_id) + payload)

    def close(self):
        """Close the connection and wait for the reader."""
        self._closing = True
        self.ws.close()
        self._thread.join(WAIT)
