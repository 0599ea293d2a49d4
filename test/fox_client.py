"""A Foxglove WebSocket client for the tests: the protocol spoken by hand, with websockets.

Independent of the SDK under test: it reads the server's advertisements, subscribes by
channel id, splits the binary messageData frames (opcode 1, subscription id, log time)
and decodes JSON payloads with ``json`` and protobuf ones with ``google.protobuf`` from the
FileDescriptorSet the server advertises.
"""

from __future__ import annotations

import base64
import json
import struct
import time
from typing import Any

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.json_format import MessageToDict
from websockets.sync.client import connect

SUBPROTOCOL = 'foxglove.sdk.v1'


class FoxClient:
    """One connection: ``channels`` by topic, ``received`` decoded messages by topic."""

    def __init__(self, url: str, timeout_s: float = 10.0):
        self._connection = connect(url, subprotocols=[SUBPROTOCOL], open_timeout=timeout_s,
                                   max_size=None, close_timeout=1.0)
        self.ws = self._connection.__enter__()
        self.server_info: dict[str, Any] = {}
        self.channels: dict[str, dict[str, Any]] = {}
        self.statuses: list[dict[str, Any]] = []
        self.parameter_values: list[dict[str, Any]] = []
        self.received: dict[str, list[Any]] = {}
        self.log_times: dict[str, list[int]] = {}       # ns, per received message
        self._subs: dict[int, dict[str, Any]] = {}
        self._decoders: dict[int, Any] = {}
        self._next_sub = 1

    def close(self) -> None:
        self._connection.__exit__(None, None, None)

    # ------------------------------------------------------------------ receiving
    def pump(self, until: Any, timeout_s: float = 30.0) -> None:
        """Read frames until ``until()`` is true; AssertionError after ``timeout_s``.

        (30 s: a deadline for what comes within a second on a quiet machine; a loaded CI
        host once kept a fresh server's first ten states from coming within 10 s.)
        """
        deadline = time.monotonic() + timeout_s
        while not until():
            left = deadline - time.monotonic()
            assert left > 0, f'timed out; statuses {self.statuses[-3:]}'
            try:
                frame = self.ws.recv(timeout=min(left, 0.5))
            except TimeoutError:
                continue
            self._take(frame)

    def _take(self, frame: Any) -> None:
        if isinstance(frame, bytes):
            op, sub_id, log_time = struct.unpack_from('<BIQ', frame)
            assert op == 1, op
            ch = self._subs[sub_id]
            self.log_times.setdefault(ch['topic'], []).append(log_time)
            self.received.setdefault(ch['topic'], []).append(
                self._decoders[ch['id']](frame[13:]))
            return
        msg = json.loads(frame)
        op = msg['op']
        if op == 'serverInfo':
            self.server_info = msg
        elif op == 'advertise':
            for ch in msg['channels']:
                self.channels[ch['topic']] = ch
        elif op == 'unadvertise':
            gone = set(msg['channelIds'])
            self.channels = {t: c for t, c in self.channels.items() if c['id'] not in gone}
        elif op == 'status':
            self.statuses.append(msg)
        elif op == 'parameterValues':
            self.parameter_values.append(msg)

    def _decoder(self, ch: dict[str, Any]) -> Any:
        if ch['encoding'] == 'json':
            return lambda data: json.loads(data)
        assert ch['encoding'] == 'protobuf' and ch['schemaEncoding'] == 'protobuf'
        fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(ch['schema']))
        pool = descriptor_pool.DescriptorPool()
        for fd in fds.file:
            pool.Add(fd)
        cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(ch['schemaName']))
        return lambda data: MessageToDict(cls.FromString(data),
                                          preserving_proto_field_name=True)

    # ------------------------------------------------------------------ requests
    def send(self, msg: dict[str, Any]) -> None:
        self.ws.send(json.dumps(msg))

    def subscribe(self, *topics: str) -> None:
        subs = []
        for t in topics:
            ch = self.channels[t]
            self._subs[self._next_sub] = ch
            self._decoders[ch['id']] = self._decoder(ch)
            subs.append({'id': self._next_sub, 'channelId': ch['id']})
            self._next_sub += 1
        self.send({'op': 'subscribe', 'subscriptions': subs})

    def get_parameters(self, names: list[str], request_id: str) -> dict[str, Any]:
        self.send({'op': 'getParameters', 'parameterNames': names, 'id': request_id})
        return self._answer(request_id)

    def set_parameters(self, values: dict[str, Any], request_id: str) -> dict[str, Any]:
        self.send({'op': 'setParameters', 'id': request_id,
                   'parameters': [{'name': k, 'value': v} for k, v in values.items()]})
        return self._answer(request_id)

    def _answer(self, request_id: str) -> dict[str, Any]:
        def found():
            return any(m.get('id') == request_id for m in self.parameter_values)
        self.pump(found)
        msg = next(m for m in self.parameter_values if m.get('id') == request_id)
        return {p['name']: p.get('value') for p in msg['parameters']}

    def subscribe_parameters(self, names: list[str]) -> None:
        """Ask for the server's pushed updates of ``names`` (as the Parameters panel does)."""
        self.send({'op': 'subscribeParameterUpdates', 'parameterNames': names})

    def pushed(self, name: str) -> list[Any]:
        """Return the values of ``name`` the server pushed (parameterValues without an id)."""
        return [p.get('value') for m in self.parameter_values if 'id' not in m
                for p in m['parameters'] if p['name'] == name]

    def advertise(self, channel_id: int, topic: str, encoding: str = 'json') -> None:
        self.send({'op': 'advertise', 'channels': [
            {'id': channel_id, 'topic': topic, 'encoding': encoding, 'schemaName': ''}]})

    def publish(self, channel_id: int, payload: bytes) -> None:
        self.ws.send(struct.pack('<BI', 1, channel_id) + payload)

    def count(self, topic: str) -> int:
        return len(self.received.get(topic, []))
