"""BagWriter: rosbag2 v9 bags that mcap/mcap_ros2, rosbags and pymcap-cli doctor accept."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from ros_fixtures import (
    CLOCK,
    DIAG,
    FA,
    JS,
    T0,
    TYPESTORE,
    cdr,
    clock,
    diagnostics,
    doctor_errors,
    joint_state,
    multi_array,
)

from ipmc_motor_ros.bag import BagReader, BagWriteError, BagWriter
from ipmc_motor_ros.bag.metadata import qos_from_yaml, qos_profile
from ipmc_motor_ros.bag.msgdefs import SEPARATOR, DefinitionResolver, MessageDefinitionError

N = 300
HASH_JS = TYPESTORE.hash_rihs01(JS)  # RIHS01 of the real Jazzy definition

pytestmark = pytest.mark.usefixtures('ament_env')


def write_sample_bag(path: Path, **kwargs):
    """Write N messages on each of four topics; return what was written per topic."""
    sent = {'/joint_states': [], '/actuator_currents': [], '/clock': [], '/diagnostics': []}
    best_effort = qos_profile(reliability='best_effort', depth=1)
    with BagWriter(path, **kwargs) as w:
        ids = {
            '/joint_states': w.add_topic('/joint_states', JS, qos_profiles=[qos_profile()],
                                         type_hash=HASH_JS),
            '/actuator_currents': w.add_topic('/actuator_currents', FA,
                                              qos_profiles=[qos_profile()]),
            '/clock': w.add_topic('/clock', CLOCK, qos_profiles=[best_effort]),
            '/diagnostics': w.add_topic('/diagnostics', DIAG, qos_profiles=[qos_profile()]),
        }
        for i in range(N):
            t = T0 + i * 10_000_000
            items = {
                '/joint_states': (cdr(joint_state(t, ['rotor_joint'], [i * 0.01], [1.5],
                                                  [-0.25]), JS), i * 0.01),
                '/actuator_currents': (cdr(multi_array([i, -i, 0.5, 1e-3]), FA), float(i)),
                '/clock': (cdr(clock(t), CLOCK), t),
                '/diagnostics': (cdr(diagnostics(t, i % 3, f'ok {i}'), DIAG), f'ok {i}'),
            }
            for k, (topic, (data, value)) in enumerate(items.items()):
                w.write(ids[topic], data, t + 100 + k, t + k, sequence=i)
                sent[topic].append((t + 100 + k, t + k, value))
    return sent


def test_round_trip_mcap_ros2_rosbags_doctor(tmp_path):
    bag = tmp_path / 'run1'
    sent = write_sample_bag(bag, chunk_size=8192)
    files = sorted(bag.glob('*.mcap'))
    assert [f.name for f in files] == ['run1_0.mcap']

    # mcap + mcap_ros2: profile, schemas, channel metadata, decoded values and times
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    with files[0].open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == 4 * N
        assert len(summary.chunk_indexes) > 1
        assert all(c.compression == 'zstd' for c in summary.chunk_indexes)
        assert all(c.message_index_offsets for c in summary.chunk_indexes)
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        for ch in summary.channels.values():
            assert ch.message_encoding == 'cdr'
            profiles = qos_from_yaml(ch.metadata['offered_qos_profiles'])
            assert profiles and profiles[0]['history'] == 'keep_last'
            assert ch.metadata['topic_type'] == summary.schemas[ch.schema_id].name
        clock_ch = next(c for c in summary.channels.values() if c.topic == '/clock')
        assert qos_from_yaml(clock_ch.metadata['offered_qos_profiles'])[0][
            'reliability'] == 'best_effort'
        got = {t: [] for t in sent}
        for _schema, channel, message, decoded in reader.iter_decoded_messages():
            topic = channel.topic
            if topic == '/joint_states':
                assert list(decoded.name) == ['rotor_joint']
                assert decoded.velocity[0] == 1.5 and decoded.effort[0] == -0.25
                value = decoded.position[0]
            elif topic == '/actuator_currents':
                assert decoded.layout.dim[0].label == 'actuator'
                assert decoded.layout.dim[0].size == 4
                value = decoded.data[0]
            elif topic == '/clock':
                value = decoded.clock.sec * 10**9 + decoded.clock.nanosec
            else:
                value = decoded.status[0].message
            got[topic].append((message.log_time, message.publish_time, value))
    assert got == sent

    # rosbags opens the directory through metadata.yaml (v9) and decodes the same values
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        conns = {c.topic: c for c in r.connections}
        assert {t: c.msgtype for t, c in conns.items()} == {
            '/joint_states': JS, '/actuator_currents': FA, '/clock': CLOCK,
            '/diagnostics': DIAG}
        assert all(c.msgcount == N for c in conns.values())
        # rosbags hashed the definitions stored in the bag: they match the real type hash
        assert conns['/joint_states'].digest == HASH_JS
        values = [r.deserialize(raw, c.msgtype).position[0]
                  for c, t, raw in r.messages([conns['/joint_states']])]
        assert values == [v for _, _, v in sent['/joint_states']]
        assert r.duration == sent['/diagnostics'][-1][0] - sent['/joint_states'][0][0] + 1

    assert doctor_errors(files[0]) == []


def test_metadata_yaml_is_rosbag2_v9(tmp_path):
    bag = tmp_path / 'meta'
    sent = write_sample_bag(bag)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['meta_0.mcap']
    assert info['message_count'] == 4 * N
    start = min(v[0] for vs in sent.values() for v in vs)
    end = max(v[0] for vs in sent.values() for v in vs)
    assert info['starting_time']['nanoseconds_since_epoch'] == start
    assert info['duration']['nanoseconds'] == end - start
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == set(sent)
    for entry in topics.values():
        meta = entry['topic_metadata']
        assert entry['message_count'] == N
        assert meta['serialization_format'] == 'cdr'
        assert isinstance(meta['offered_qos_profiles'], list)
        assert 'type_description_hash' in meta
    assert info['files'][0]['message_count'] == 4 * N
    assert 'ros_distro' in info and 'custom_data' in info


def test_definitions_are_concatenated_with_dependencies():
    text = DefinitionResolver().definition(JS)
    assert text.startswith('# This is a message that holds data')
    assert f'{SEPARATOR}\nMSG: std_msgs/Header\n' in text
    assert f'{SEPARATOR}\nMSG: builtin_interfaces/Time\n' in text
    marker = DefinitionResolver().definition('visualization_msgs/msg/MarkerArray')
    for dep in ('visualization_msgs/Marker', 'geometry_msgs/Pose', 'std_msgs/ColorRGBA',
                'builtin_interfaces/Duration', 'sensor_msgs/CompressedImage'):
        assert f'MSG: {dep}\n' in marker
    assert marker.count('MSG: std_msgs/Header\n') == 1
    with pytest.raises(MessageDefinitionError, match='no message definition'):
        DefinitionResolver().definition('nonexistent_msgs/msg/Nope')
    with pytest.raises(MessageDefinitionError, match='not a ROS 2 message type'):
        DefinitionResolver().definition('JointState')


def test_split_by_size(tmp_path):
    bag = tmp_path / 'split'
    sent = write_sample_bag(bag, chunk_size=4096, max_file_size=20_000)
    files = sorted(bag.glob('*.mcap'), key=lambda p: int(p.stem.rsplit('_', 1)[1]))
    assert len(files) >= 3
    assert [f.name for f in files] == [f'split_{i}.mcap' for i in range(len(files))]
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['relative_file_paths'] == [f.name for f in files]
    assert sum(f['message_count'] for f in info['files']) == 4 * N
    with BagReader(bag) as reader:
        assert reader.message_count == 4 * N
        times = [m.log_time for m in reader.messages(['/joint_states'])]
    assert times == [v[0] for v in sent['/joint_states']]
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as r:
        assert sum(1 for _ in r.messages()) == 4 * N
    for f in files:
        assert doctor_errors(f) == []


def test_existing_or_unwritable_output_is_a_clear_error(tmp_path):
    (tmp_path / 'full').mkdir()
    (tmp_path / 'full' / 'x').write_text('x')
    with pytest.raises(BagWriteError, match='already exists'):
        BagWriter(tmp_path / 'full')
    ro = tmp_path / 'ro'
    ro.mkdir()
    ro.chmod(0o500)
    try:
        import os
        if os.geteuid() != 0:  # root may write anyway
            with pytest.raises(BagWriteError):
                BagWriter(ro / 'bag')
    finally:
        ro.chmod(0o700)
    (tmp_path / 'file').write_text('x')
    with pytest.raises(BagWriteError, match='not a directory'):
        BagWriter(tmp_path / 'file')
