"""The live server against a real WebSocket client speaking the Foxglove protocol.

The model runs in a thread of its own (the server's owner: it steps, publishes and
applies the clients' changes); the client (fox_client.py, websockets and protobuf, not
the SDK) subscribes, decodes every advertised channel, changes the drive and sends what
the server must refuse.
"""

import json
import math
import threading
import time

import numpy as np
import pytest
from fox_client import FoxClient

from ipmc_motor_ros.live.channels import CHANNELS, SCENE_TOPIC, SET_TOPIC
from ipmc_motor_ros.live.controls import model_controls
from ipmc_motor_ros.live.server import LiveError, LiveServer
from ipmc_motor_ros.model.drive import MotorDrive
from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
from ipmc_motor_ros.model.render import ARROW_M_PER_N, ARROW_MAX_M
from ipmc_motor_ros.settings import DriverSettings

TOPICS = sorted(CHANNELS) + [SCENE_TOPIC]


def open_loop_drive(config):
    """Return driver_node's open loop of ``config`` at U = 2 V, Ts = 4 s (as the CLI)."""
    return MotorDrive(config, DriverSettings.for_model(config, amplitude_v=2.0,
                                                       period_s=4.0).drive)


class Run:
    """The model stepping in a thread, 10 ms of simulated time per loop, on a LiveServer."""

    def __init__(self):
        self.sim = MotorSimulator(load_motor_config('paper_stepping'))
        self.drive = open_loop_drive(self.sim.config)
        self.log: list[tuple[str, str]] = []
        self.server = LiveServer(model_controls(self.sim, self.drive), port=0,
                                 log=lambda level, text: self.log.append((level, text)))
        self.names = [f'ipmc_{k + 1}' for k in range(self.sim.n_actuators)]
        self.stop = threading.Event()
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _loop(self):
        try:
            dt = self.sim.config.time_step_s
            while not self.stop.is_set():
                self.server.serve()
                st = self.sim.advance(dt, 10, self.drive.voltages(self.sim.time_s))
                self.server.publish_state(st, self.names, 1e9 + self.sim.time_s)
                self.server.publish_scene(self.sim, 1e9 + self.sim.time_s)
                time.sleep(0.003)
        except BaseException as exc:          # noqa: BLE001 - the test reports it
            self.error = exc

    def close(self):
        self.stop.set()
        self.thread.join(10)
        self.server.stop()


@pytest.fixture
def run():
    r = Run()
    yield r
    r.close()
    assert r.error is None, r.error


@pytest.fixture
def client(run):
    c = FoxClient(f'ws://127.0.0.1:{run.server.port}')
    c.pump(lambda: all(t in c.channels for t in TOPICS))
    yield c
    c.close()


def test_every_advertised_channel_decodes_to_the_model_state(run, client):
    assert 'parameters' in client.server_info['capabilities']
    assert 'clientPublish' in client.server_info['capabilities']
    client.subscribe(*TOPICS)
    client.pump(lambda: all(client.count(t) >= 3 for t in TOPICS))
    js = client.received['/joint_states'][-1]
    assert js['name'] == ['rotor_joint'] and math.isfinite(js['position'][0])
    assert set(js['header']['stamp']) == {'sec', 'nanosec'}
    act = client.received['/actuator_states'][-1]
    assert act['name'] == run.names
    for topic in ('/actuator_currents', '/actuator_curvatures', '/actuator_voltages'):
        msg = client.received[topic][-1]
        assert len(msg['data']) == 4 and msg['layout']['dim'][0]['size'] == 4
    scene = client.received[SCENE_TOPIC][-1]
    ents = {e['id']: e for e in scene['entities']}
    assert set(ents) == {'rotor', 'strips', 'contacts'}
    assert all(e['frame_id'] == 'motor' for e in ents.values())
    tri = ents['rotor']['triangles'][0]
    assert len(tri['points']) == 3 * len(run.sim.rotor_triangles())
    assert len(ents['strips']['lines']) == 4
    # the rotor's pose is the rotor angle of the joint_states sent with the same stamp
    js_at = dict(zip(client.log_times['/joint_states'], client.received['/joint_states'],
                     strict=True))
    for scene, at in zip(client.received[SCENE_TOPIC], client.log_times[SCENE_TOPIC],
                         strict=True):
        rotor = next(e for e in scene['entities'] if e['id'] == 'rotor')
        same = [js_at[at]] if at in js_at else []
        if same:
            q = rotor['triangles'][0]['pose']['orientation']
            yaw = 2 * math.atan2(q.get('z', 0.0), q.get('w', 0.0))
            angle = same[0]['position'][0]
            assert math.remainder(yaw - angle, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
            break
    else:
        raise AssertionError('no scene with the stamp of a joint_states message')


def test_the_contact_arrows_are_the_contact_forces_on_the_rotor(run, client):
    client.subscribe(SCENE_TOPIC)

    def pushing():
        msgs = client.received.get(SCENE_TOPIC, [])
        return msgs and any(e['id'] == 'contacts' and e.get('arrows')
                            for e in msgs[-1]['entities'])
    client.pump(pushing, timeout_s=30)
    arrows = next(e for e in client.received[SCENE_TOPIC][-1]['entities']
                  if e['id'] == 'contacts')['arrows']
    rotor = run.sim.config.rotor
    for a in arrows:
        length = a['shaft_length'] + a['head_length']
        # a contact force is a fraction of a mN: a few mm drawn, at most the cap
        assert 0 < length <= ARROW_MAX_M
        p, q = a['pose']['position'], a['pose']['orientation']
        yaw = 2 * math.atan2(q.get('z', 0.0), q.get('w', 0.0))
        tip = (p.get('x', 0.0) + length * math.cos(yaw), p.get('y', 0.0) + length * math.sin(yaw))
        # it ends on the rotor (at most a tooth's corner out), above its top face
        assert math.hypot(*tip) <= 1.01 * math.hypot(rotor.tooth_tip_radius_m,
                                                     0.5 * rotor.tooth_length_m)
        assert p['z'] > 0.5 * rotor.thickness_m


def test_parameters_are_advertised_and_the_drive_follows_a_change(run, client):
    values = client.get_parameters([], 'all')
    assert values['amplitude'] == 2.0 and values['period'] == 4.0
    assert values['enabled'] is True and values['model_config'] == 'paper_stepping'
    # the model's constants, read-only, by their field paths in the loaded config
    cfg = run.sim.config
    assert values['model.actuator.constants.electrode_resistance_ohm'] == \
        cfg.actuator.constants.electrode_resistance_ohm == 15.0
    assert values['model.rotor.thickness_m'] == cfg.rotor.thickness_m
    assert values['model.stator.tilt_rad'] == pytest.approx(list(cfg.stator.tilt_rad))
    assert values['model.rotor.n_teeth'] == 2
    client.set_parameters({'model.rotor.thickness_m': 1.0}, 'ro')
    refusal(client, 'model.rotor.thickness_m is read-only')
    client.subscribe('/actuator_voltages')
    client.pump(lambda: client.count('/actuator_voltages') > 5)
    assert client.set_parameters({'enabled': False}, 'off') == {'enabled': False}
    n = client.count('/actuator_voltages')
    client.pump(lambda: client.count('/actuator_voltages') > n + 5)
    assert all(v == 0.0 for v in client.received['/actuator_voltages'][-1]['data'])
    assert client.set_parameters({'enabled': True, 'amplitude': 0.25}, 'on') == \
        {'enabled': True, 'amplitude': 0.25}
    n = client.count('/actuator_voltages')
    client.pump(lambda: client.count('/actuator_voltages') > n + 40)
    peak = max(max(abs(x) for x in m['data'])
               for m in client.received['/actuator_voltages'][n + 1:])
    assert 0.0 < peak <= 0.25 + 1e-12
    assert run.drive.settings.amplitude_v == 0.25
    # an integer from a JSON client is a number: load_torque 0 (a double) is taken
    assert client.set_parameters({'load_torque': 0}, 'zero') == {'load_torque': 0.0}


def test_a_change_on_the_client_publish_topic_is_taken_and_pushed(run, client):
    client.subscribe_parameters(['period'])
    client.advertise(7, SET_TOPIC)
    client.publish(7, json.dumps({'period': 6.0}).encode())
    client.pump(lambda: 6.0 in client.pushed('period'))     # told to the subscribers
    assert run.drive.settings.period_s == 6.0


def test_a_request_is_all_or_none(run, client):
    before = (run.drive.settings.amplitude_v, run.sim.load_torque_nm, run.drive.enabled)
    client.set_parameters({'amplitude': 1.5, 'load_torque': 1.0, 'enabled': False}, 'mix')
    refusal(client, 'load_torque', 'blocking torque')
    assert (run.drive.settings.amplitude_v, run.sim.load_torque_nm, run.drive.enabled) == \
        before
    client.set_parameters({'amplitude': 1.5, 'period': -1.0}, 'mix2')
    refusal(client, 'period', 'out of range')
    assert run.drive.settings.amplitude_v == before[0]


def refusal(client, *words):
    def seen():
        return any(all(w in s['message'] for w in words) for s in client.statuses)
    client.pump(seen)


def test_bad_client_messages_are_refused_and_the_stream_goes_on(run, client):
    client.subscribe('/joint_states')
    client.pump(lambda: client.count('/joint_states') > 3)
    before = run.drive.settings.amplitude_v
    # out of range, unknown, read-only: refused with the reason, the value kept
    assert client.set_parameters({'amplitude': 1e3}, 'big') == {'amplitude': before}
    refusal(client, 'amplitude', 'out of range')
    client.set_parameters({'no_such': 1.0}, 'unknown')
    refusal(client, 'unknown parameter', 'no_such')
    client.set_parameters({'model_config': 'paper_literal'}, 'ro')
    refusal(client, 'model_config is read-only')
    client.set_parameters({'load_torque': 1.0}, 'heavy')
    refusal(client, 'load_torque', 'blocking torque')
    client.set_parameters({'enabled': 'yes'}, 'word')
    refusal(client, 'enabled', 'true/false')
    # malformed JSON, a JSON that is not an object, a wrong topic or encoding, a channel
    # never advertised, a subscription to a channel that does not exist
    client.advertise(3, SET_TOPIC)
    client.publish(3, b'{"amplitude": ')
    refusal(client, 'malformed JSON')
    client.publish(3, b'[1, 2]')
    refusal(client, 'expected a JSON object')
    client.advertise(4, '/elsewhere')         # taken (the app's 3D panel does this)...
    client.advertise(5, SET_TOPIC, encoding='cbor')
    client.publish(99, b'{"amplitude": 1.0}')
    refusal(client, 'channel ID: 99')          # (the SDK's own answer)
    assert not [s for s in client.statuses if '/elsewhere' in s['message']
                or 'cbor' in s['message']]    # (in order: no word on the advertisements)
    client.publish(4, b'{"amplitude": 1.0}')  # ...and its data refused
    refusal(client, 'client channel 4 refused', "'/elsewhere' in 'json'", SET_TOPIC)
    client.publish(5, b'{"amplitude": 1.0}')
    refusal(client, 'client channel 5 refused', "in 'cbor'")
    client.send({'op': 'subscribe', 'subscriptions': [{'id': 50, 'channelId': 999}]})
    refusal(client, '999')
    client.ws.send('{not json')
    refusal(client, 'Invalid message')
    client.publish(3, b'[' * 100_000)                 # nesting past the JSON parser's depth
    refusal(client, 'malformed JSON', 'recursion')
    assert run.drive.settings.amplitude_v == before
    assert run.sim.load_torque_nm == 0.0 and run.drive.enabled is True
    n = client.count('/joint_states')
    client.pump(lambda: client.count('/joint_states') > n + 20)   # still streaming
    assert any(level == 'warn' and 'out of range' in text for level, text in run.log)


def test_the_server_stops_cleanly_and_frees_its_port(run):
    c = FoxClient(f'ws://127.0.0.1:{run.server.port}')
    c.pump(lambda: SCENE_TOPIC in c.channels)
    port = run.server.port
    run.close()
    from websockets.exceptions import ConnectionClosed
    with pytest.raises(ConnectionClosed):   # the server closes the connection
        c.pump(lambda: False, timeout_s=5)
    again = LiveServer(model_controls(run.sim, run.drive), port=port)   # the port is free
    again.stop()
    again.stop()                            # (idempotent)


def test_a_taken_port_is_one_clear_error(run):
    with pytest.raises(LiveError, match=f'cannot listen on 127.0.0.1:{run.server.port}'):
        LiveServer(model_controls(run.sim, run.drive), port=run.server.port)


def test_state_messages_are_the_state_and_never_carry_a_nan():
    from ipmc_motor_ros.live.channels import state_messages
    sim = MotorSimulator(load_motor_config('paper_stepping'))
    sim.run(np.full((300, 4), 1.0))
    st = sim.state
    msgs = state_messages(st, ['a', 'b', 'c', 'd'], 12.25)
    assert msgs['/joint_states']['header']['stamp'] == {'sec': 12, 'nanosec': 250_000_000}
    js, act = msgs['/joint_states'], msgs['/actuator_states']
    assert (js['position'], js['velocity'], js['effort']) == \
        ([st.rotor_angle_rad], [st.rotor_speed_radps], [st.rotor_torque_nm])
    assert (act['position'], act['velocity'], act['effort']) == (
        list(st.tip_deflection_m), list(st.tip_velocity_mps), list(st.contact_force_n))
    assert msgs['/actuator_currents']['data'] == list(st.current_a)
    assert msgs['/actuator_curvatures']['data'] == list(st.curvature_1pm)
    assert msgs['/actuator_voltages']['data'] == list(st.input_voltage_v)
    fields = st.as_dict()
    fields['current_a'] = np.array([np.nan, 0.0, 0.0, 0.0])
    bad = type(st)(**fields)
    with pytest.raises(ValueError, match='not finite'):
        state_messages(bad, ['a', 'b', 'c', 'd'], 1.0)


def test_the_shipped_layout_is_the_built_one_and_its_panels_find_the_live_channels(client):
    from layout_paths import resolve, split

    from ipmc_motor_ros.live.layout import (
        build_layout,
        layout_json,
        message_paths,
        scene_topics,
    )
    from ipmc_motor_ros.model.config import config_dir
    assert (config_dir() / 'foxglove_layout.json').read_text() == layout_json()
    shipped = json.loads(layout_json())              # the app's import form
    leaves = []

    def walk(node):
        if isinstance(node, str):
            leaves.append(node)
        else:
            assert node['direction'] in ('row', 'column') and 0 < node['splitPercentage'] < 100
            walk(node['first'])
            walk(node['second'])
    walk(shipped['layout'])
    assert sorted(leaves) == sorted(shipped['configById'])
    assert {leaf.split('!')[0] for leaf in leaves} == {'3D', 'Plot', 'Parameters'}
    layout = build_layout()
    paths = message_paths(layout)
    assert len(paths) == 13 and SCENE_TOPIC in scene_topics(layout)
    topics = sorted({split(p)[0] for p in paths})
    client.subscribe(*topics)
    client.pump(lambda: all(client.count(t) for t in topics))
    for p in paths:
        assert math.isfinite(resolve(client.received[split(p)[0]][-1], p)), p


def test_the_layouts_camera_frames_the_motor():
    """The scene's extent (strips at rest and bent, the rotor) fills the 3D view, unclipped."""
    from ipmc_motor_ros.live.layout import CAMERA
    sim = MotorSimulator(load_motor_config('paper_stepping'))
    reach = [max(float(np.max(np.hypot(line[:, 0], line[:, 1])))
                 for line in sim.strip_centerlines())]
    sim.run(np.tile([2.0, 2.0, -2.0, -2.0], (2000, 1)))
    reach.append(max(float(np.max(np.hypot(line[:, 0], line[:, 1])))
                     for line in sim.strip_centerlines()))
    reach.append(float(np.max(np.hypot(*np.asarray(sim.rotor_triangles())[..., :2].T))))
    half_view = CAMERA['distance'] * math.tan(math.radians(CAMERA['fovy']) / 2)
    assert 0.5 * half_view < max(reach) < half_view        # in view, and filling it
    # nothing of it nearer than the near plane or past the far one, however the camera
    # turns about its target
    assert CAMERA['near'] < CAMERA['distance'] - max(reach)
    assert CAMERA['far'] > CAMERA['distance'] + max(reach)


def test_the_scene_is_the_model_geometry():
    """Decoded from its protobuf bytes: the strips' mid-lines, the contacts, the rotor."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    from google.protobuf.json_format import MessageToDict

    from ipmc_motor_ros.live.scene import SceneBuilder
    sim = MotorSimulator(load_motor_config('paper_stepping'))
    for _ in range(100):
        sim.run(np.tile([2.0, 2.0, -2.0, -2.0], (50, 1)))
        if sim.contacts():
            break
    update = SceneBuilder('m1/motor').update(sim, 3.5)
    schema = type(update).get_schema()
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    msg = MessageToDict(cls.FromString(update.encode()), preserving_proto_field_name=True)
    ents = {e['id']: e for e in msg['entities']}
    assert {e['frame_id'] for e in ents.values()} == {'m1/motor'}
    for line, ref in zip(ents['strips']['lines'], sim.strip_centerlines(), strict=True):
        pts = np.array([[p.get('x', 0.0), p.get('y', 0.0), p.get('z', 0.0)]
                        for p in line['points']])
        np.testing.assert_allclose(pts, ref, atol=1e-15)
    contacts = sim.contacts()
    assert contacts and len(ents['contacts']['arrows']) == len(contacts)
    for a, c in zip(ents['contacts']['arrows'], contacts, strict=True):
        p, q = a['pose']['position'], a['pose']['orientation']
        yaw = 2 * math.atan2(q.get('z', 0.0), q.get('w', 0.0))
        f = -np.asarray(c.force_n)                       # on the rotor
        assert math.remainder(yaw - math.atan2(f[1], f[0]), 2 * math.pi) == \
            pytest.approx(0.0, abs=1e-9)
        length = a['shaft_length'] + a['head_length']
        assert length == pytest.approx(min(ARROW_M_PER_N * float(np.hypot(*f)), ARROW_MAX_M),
                                       rel=1e-12)
        np.testing.assert_allclose(        # the tip at the contact point
            [p.get('x', 0.0) + length * math.cos(yaw), p.get('y', 0.0) + length * math.sin(yaw)],
            c.point_m, atol=1e-12)
    q = ents['rotor']['triangles'][0]['pose']['orientation']
    assert 2 * math.atan2(q.get('z', 0.0), q.get('w', 0.0)) == pytest.approx(
        math.remainder(sim.state.rotor_angle_rad, 2 * math.pi), abs=1e-12)


@pytest.mark.parametrize(('state_hz', 'scene_hz', 'n_state', 'n_scene'),
                         [(30.0, 10.0, 60, 20), (10.0, 30.0, 20, 20)])
def test_the_rates_are_kept_and_a_scene_goes_with_a_state_message(state_hz, scene_hz,
                                                                  n_state, n_scene):
    """2 s of 100 Hz ticks on a steady clock: the rates' counts, every scene in a burst."""
    sim = MotorSimulator(load_motor_config('paper_stepping'))
    drive = open_loop_drive(sim.config)
    server = LiveServer(model_controls(sim, drive), port=0, state_rate_hz=state_hz,
                        scene_rate_hz=scene_hz)
    names = [f'ipmc_{k + 1}' for k in range(sim.n_actuators)]
    c = FoxClient(f'ws://127.0.0.1:{server.port}')
    try:
        c.pump(lambda: all(t in c.channels for t in TOPICS))
        c.subscribe(*TOPICS)

        def subscribed():      # (the subscription reaches the server: it sends)
            server.publish_state(sim.state, names, 1.0)
            server.publish_scene(sim, 1.0)
            return c.count('/joint_states') and c.count(SCENE_TOPIC)
        c.pump(subscribed)
        sent = server.published, server.scenes
        for k in range(200):
            now = 1000.0 + 0.01 * k
            server.publish(now, sim.state, sim, names, stamp_s=now)
        n = server.published - sent[0], server.scenes - sent[1]
        assert abs(n[0] - n_state) <= 1 and abs(n[1] - n_scene) <= 1

        def times(topic):      # (the log times of this burst's messages: from 1000 s)
            return [t for t in c.log_times.get(topic, []) if t >= 1000e9]
        c.pump(lambda: (len(times('/joint_states')), len(times(SCENE_TOPIC))) == n)
        assert set(times(SCENE_TOPIC)) <= set(times('/joint_states'))
    finally:
        c.close()
        server.stop()
