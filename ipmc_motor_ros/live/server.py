"""The live view's Foxglove WebSocket server (imports ``foxglove``: only when a view is on).

:class:`LiveServer` serves, in a Foxglove context of its own, the plottable channels of
:mod:`.channels` (JSON) and the 3D scene of :mod:`.scene` (foxglove.SceneUpdate,
protobuf), advertises its :class:`.controls.Controls` as Foxglove parameters and takes
changes to them as setParameters or as JSON objects on the client-publish topic
``/live/set_parameters``. A change is applied in the owner's thread (:meth:`serve`, from
its loop or its executor), never in the server's; a refused one leaves the value as it
was and the stream running, and the client gets a status message saying why.
"""

from __future__ import annotations

import json
import queue
import threading
import time
from typing import Any, Callable, Sequence

import foxglove
from foxglove import Channel, Parameter, Schema
from foxglove.channels import SceneUpdateChannel
from foxglove.websocket import Capability, ServerListener, StatusLevel

from ..model.errors import excerpt
from ..model.state_fields import ROTOR_JOINT
from .channels import CHANNELS, SCENE_TOPIC, SET_TOPIC, state_messages
from .controls import Controls
from .scene import SceneBuilder

#: How long a setParameters waits (in the SDK's thread of that client) for the owner to
#: apply it before answering with the values as they are; the owner serves every 10-50 ms.
APPLY_TIMEOUT_S = 0.5

#: How long :meth:`LiveServer.stop` waits for the port to close (the SDK stops in the
#: background: a new server on the same port right after would find it taken).
STOP_TIMEOUT_S = 5.0

#: A log callback: (level 'info' | 'warn' | 'error', text).
Log = Callable[[str, str], None]


def _next_due(due: float, period: float, now: float) -> float:
    """Return when a rate-limited send is due next: one period on, never in the past."""
    due += period
    return due if due > now else now + period


def _wait_closed(host: str, port: int, timeout_s: float) -> None:
    """Wait until nothing accepts on ``host``:``port`` (at most ``timeout_s``)."""
    import socket
    probe = '127.0.0.1' if host in ('0.0.0.0', '', '::') else host
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with socket.socket() as s:
            s.settimeout(0.2)
            if s.connect_ex((probe, port)) != 0:
                return
        time.sleep(0.02)


class LiveError(RuntimeError):
    """The live server cannot start (the port is taken, the host is not an address)."""


class _Request:
    def __init__(self, values: dict[str, Any], wait: bool):
        self.values = values
        self.refusals: list[str] = []
        self.done = threading.Event() if wait else None


def _guarded(method: Callable) -> Callable:
    """Wrap a listener callback: a client's message never raises into the SDK."""
    def call(self: '_Listener', *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except Exception as exc:  # (a bad message is answered, never a traceback)
            try:
                self.owner._status(f'client message refused ({type(exc).__name__}: '
                                   f'{excerpt(str(exc))})', StatusLevel.Error)
            except Exception:  # noqa: S110 - nothing more to tell anyone
                pass
            return [] if method.__name__ in ('on_get_parameters', 'on_set_parameters') \
                else None
    call.__name__ = method.__name__
    return call


class _Listener(ServerListener):
    """The server's callbacks (run in the server's threads): queue, check, answer."""

    def __init__(self, owner: 'LiveServer'):
        self.owner = owner
        self.accepted: set[tuple[int, int]] = set()      # (client, channel) on SET_TOPIC
        self.advertised: dict[tuple[int, int], str] = {}  # (client, channel) -> topic

    @_guarded
    def on_get_parameters(self, client: Any, param_names: list[str],
                          request_id: str | None = None) -> list[Parameter]:
        return self.owner._parameters(param_names)

    @_guarded
    def on_set_parameters(self, client: Any, parameters: list[Parameter],
                          request_id: str | None = None) -> list[Parameter]:
        values = {p.name: p.get_value() for p in parameters}
        req = self.owner._submit(values, wait=True)
        if not req.done.wait(APPLY_TIMEOUT_S):
            self.owner._status(f'parameters not applied within {APPLY_TIMEOUT_S:g} s '
                               '(the run is busy or paused); asked again they may be',
                               StatusLevel.Warning)
        return self.owner._parameters(list(values))

    @_guarded
    def on_client_advertise(self, client: Any, channel: Any) -> None:
        # Any advertisement is taken (the app's 3D panel announces /clicked_point and
        # others to every server that takes client messages); data is refused on all but
        # a JSON SET_TOPIC channel, when it comes.
        key = (client.id, channel.id)
        self.advertised[key] = f'{excerpt(channel.topic)} in {excerpt(channel.encoding)}'
        if channel.topic == SET_TOPIC and channel.encoding == 'json':
            self.accepted.add(key)

    @_guarded
    def on_client_unadvertise(self, client: Any, client_channel_id: int) -> None:
        self.accepted.discard((client.id, client_channel_id))
        self.advertised.pop((client.id, client_channel_id), None)

    @_guarded
    def on_message_data(self, client: Any, client_channel_id: int, data: bytes) -> None:
        key = (client.id, client_channel_id)
        if key not in self.accepted:
            what = self.advertised.get(key)
            self.owner._status(
                f'message on client channel {client_channel_id} refused: ' + (
                    f'{what}: this server takes JSON objects of parameter values on '
                    f'{SET_TOPIC}' if what else 'never advertised'), StatusLevel.Error)
            return
        try:
            values = json.loads(bytes(data).decode('utf-8'))
        except (UnicodeDecodeError, ValueError, RecursionError) as exc:
            self.owner._status(f'{SET_TOPIC}: malformed JSON refused ({excerpt(str(exc))})',
                               StatusLevel.Error)
            return
        if not isinstance(values, dict) or not values:
            self.owner._status(f'{SET_TOPIC}: expected a JSON object of parameter values, '
                               f'got {excerpt(values)}', StatusLevel.Error)
            return
        self.owner._submit(values, wait=False)


class LiveServer:
    """A Foxglove WebSocket server of one motor: state, scene, parameters.

    ``controls``: what a client may read and change; ``log(level, text)`` hears the
    server's events (a client's refused change among them). :meth:`publish` sends at most
    ``state_rate_hz`` state messages and ``scene_rate_hz`` scenes per second (a scene with
    a state message; None: at each call; the nodes' values are sim_node's ``live_rate``
    and ``live_scene_rate``). ``namespace`` goes before the channels' names (sim_node's, so that
    they are its topics' names). LiveError when it cannot listen on ``host``:``port`` (0:
    any free port; :attr:`port` says which).
    """

    def __init__(self, controls: Controls, *, host: str = '127.0.0.1', port: int = 8765,
                 name: str = 'ipmc_motor', frame_id: str = 'motor', log: Log | None = None,
                 namespace: str = '', state_rate_hz: float | None = None,
                 scene_rate_hz: float | None = None):
        self.controls = controls
        self._host = host
        self._log = log or (lambda level, text: None)
        self._requests: queue.Queue[_Request] = queue.Queue()
        self._ctx = foxglove.Context()
        self._listener = _Listener(self)
        try:
            self._server = foxglove.start_server(
                name=name, host=host, port=port, context=self._ctx,
                server_listener=self._listener, supported_encodings=['json'],
                capabilities=[Capability.Parameters, Capability.ClientPublish])
        except Exception as exc:       # (the SDK raises its own RuntimeError kinds)
            raise LiveError(f'live server cannot listen on {host}:{port}: {exc}') from None
        ns = namespace.rstrip('/')            # (sim_node's: its topics' names)
        self._channels = {
            topic: Channel(ns + topic, schema=Schema(name=schema_name, encoding='jsonschema',
                                                data=json.dumps(schema).encode()),
                           message_encoding='json', context=self._ctx)
            for topic, (schema_name, schema) in CHANNELS.items()}
        self._scene = SceneUpdateChannel(ns + SCENE_TOPIC, context=self._ctx)
        self._builder = SceneBuilder(frame_id)
        self._periods = tuple(1.0 / hz if hz else 0.0 for hz in (state_rate_hz, scene_rate_hz))
        self._due = [-float('inf'), -float('inf')]     # next state, next scene (steady s)
        self._stopped = False
        self.published = 0                # state messages sent to at least one client
        self.scenes = 0

    @property
    def port(self) -> int:
        """Return the port the server listens on."""
        return int(self._server.port)

    def app_url(self) -> str:
        """Return the Foxglove app URL that opens this server."""
        return str(self._server.app_url())

    # ------------------------------------------------------------------ owner's thread
    def publish(self, now_s: float, state: Any, sim: Any, actuator_names: Sequence[str],
                stamp_s: float, joint_name: str = ROTOR_JOINT) -> None:
        """Send the state and the scene of ``sim`` when each is due at ``now_s`` (steady).

        On the rates' grid: a send late by part of a tick does not delay the next. A scene
        goes with a state send, never alone (so at most the state rate): each burst of
        messages wakes the server's threads once, and the wake-ups, not the bytes, are
        most of the view's cost.
        """
        if now_s < self._due[0]:
            return
        self._due[0] = _next_due(self._due[0], self._periods[0], now_s)
        self.publish_state(state, actuator_names, stamp_s, joint_name)
        if now_s >= self._due[1]:
            self._due[1] = _next_due(self._due[1], self._periods[1], now_s)
            self.publish_scene(sim, stamp_s)

    def publish_state(self, state: Any, actuator_names: Sequence[str], stamp_s: float,
                      joint_name: str = ROTOR_JOINT) -> None:
        """Send ``state`` (a MotorState) on the plottable channels (nothing if none listens).

        ValueError when a value is not finite (nothing sent).
        """
        if self._stopped or not any(ch.has_sinks() for ch in self._channels.values()):
            return
        log_time = int(stamp_s * 1e9)
        for topic, msg in state_messages(state, actuator_names, stamp_s,
                                         joint_name).items():
            self._channels[topic].log(msg, log_time=log_time)
        self.published += 1

    def publish_scene(self, sim: Any, stamp_s: float) -> None:
        """Send ``sim``'s 3D scene (nothing if no client subscribes to it)."""
        if self._stopped or not self._scene.has_sinks():
            return
        self._scene.log(self._builder.update(sim, stamp_s), log_time=int(stamp_s * 1e9))
        self.scenes += 1

    def serve(self) -> int:
        """Apply the clients' queued changes here (the owner's thread); return how many.

        Each taken or refused as :meth:`.Controls.set` says; the values then go to the
        clients subscribed to parameters.
        """
        n = 0
        while True:
            try:
                req = self._requests.get_nowait()
            except queue.Empty:
                break
            n += 1
            try:
                req.refusals = self.controls.set_many(req.values)
                for why in req.refusals:
                    self.report(f'parameter refused: {why}')
                if not req.refusals and req.values:
                    self._log('info', 'live client set ' + ', '.join(
                        f'{k} = {excerpt(v)}' for k, v in req.values.items()))  # (known)
            except Exception as exc:  # a client's change never ends the run
                req.refusals = [f'not applied ({type(exc).__name__}: {excerpt(str(exc))})']
                self._log('error', f'a client\'s change failed: {req.refusals[0]}')
            finally:
                if req.done is not None:
                    req.done.set()
        if n:
            try:
                self.publish_values()
            except Exception as exc:  # (a getter that fails: said, the run goes on)
                self._log('error', f'parameter values not sent: {excerpt(str(exc))}')
        return n

    def publish_values(self) -> None:
        """Send every parameter's value to the clients subscribed to parameters."""
        if not self._stopped:
            self._server.publish_parameter_values(self._parameters([]))

    def report(self, text: str) -> None:
        """Tell the clients (a status, level error) and the log why something was refused."""
        self._status(text, StatusLevel.Error)

    def stop(self) -> None:
        """Stop the server (clients are disconnected); idempotent."""
        if self._stopped:
            return
        self._stopped = True
        while True:                            # nobody waits on a request any more
            try:
                req = self._requests.get_nowait()
            except queue.Empty:
                break
            if req.done is not None:
                req.done.set()
        for ch in self._channels.values():
            ch.close()
        self._scene.close()
        port = self.port
        self._server.stop()
        _wait_closed(self._host, port, STOP_TIMEOUT_S)

    # ------------------------------------------------------------------ any thread
    def _submit(self, values: dict[str, Any], wait: bool) -> _Request:
        req = _Request(values, wait)
        if self._stopped:
            if req.done is not None:
                req.done.set()
        else:
            self._requests.put(req)
        return req

    def _parameters(self, names: list[str]) -> list[Parameter]:
        return [Parameter(name, value=value)
                for name, value in self.controls.values(names).items()]

    def _status(self, text: str, level: Any) -> None:
        self._log('warn' if level != StatusLevel.Info else 'info', text)
        if not self._stopped:
            try:
                self._server.publish_status(text, level, str(time.monotonic_ns()))
            except Exception:  # noqa: S110 - (stopping meanwhile: no client to tell)
                pass
