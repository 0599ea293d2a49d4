"""The main job end to end: three node processes, a bag under runs/, plots and summary."""

import re
import subprocess
import sys

import pytest

from ipmc_motor_ros.bag.reader import BagReader


@pytest.mark.slow
@pytest.mark.ros
def test_demo_records_plots_and_summarises(tmp_path, ros_env):
    proc = subprocess.run(
        [sys.executable, '-m', 'ipmc_motor_ros.cli', 'demo', '--duration', '7.0',
         '--real-time-factor', '5.0', '--runs-dir', 'runs'],     # relative, as by default
        env=ros_env, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    out = proc.stdout
    assert 'ipmc-motor demo: OK' in out and 'steps made:        1' in out
    # progress was printed every 5 s of simulated time: at the first state and once past
    # 5 s (the monitor may miss a message under load, so the printed value may be 5.1 s)
    progress = [float(t) for t in re.findall(r'^  t = +([0-9.]+) s', out, re.M)]
    assert len(progress) == 2 and progress[0] < 1.0 and 5.0 <= progress[1] < 6.0, out
    run_dir = next((tmp_path / 'runs').glob('demo-*'))
    with BagReader(run_dir / 'bag') as bag:
        topics = set(bag.topics)
        assert bag.message_count > 1000
    assert {'/joint_states', '/phase_voltages', '/actuator_currents', '/clock',
            '/diagnostics'} <= topics
    assert (run_dir / 'bag' / 'metadata.yaml').is_file()
    assert (run_dir / 'motor_run.png').stat().st_size > 10000
    check_the_layout_finds_its_topics(run_dir / 'bag')


def check_the_layout_finds_its_topics(bag_dir):
    """Check that the shipped Foxglove layout's panels read this bag as it is.

    Decoded as Foxglove decodes it: each message by the ros2msg schema the MCAP embeds
    (mcap-ros2-support), not by a type store of our own.
    """
    import math

    from layout_paths import resolve, split
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from ipmc_motor_ros.live.layout import FRAME, build_layout, message_paths, scene_topics
    layout = build_layout()
    paths = message_paths(layout)
    wanted = {split(p)[0] for p in paths} | {'/visualization'}
    assert '/visualization' in scene_topics(layout)
    last, arrows, frames = {}, 0, set()
    for mcap_file in sorted(bag_dir.glob('*.mcap')):
        with open(mcap_file, 'rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for schema, channel, _, msg in reader.iter_decoded_messages(topics=sorted(wanted)):
                assert schema.encoding == 'ros2msg'
                last[channel.topic] = msg
                if channel.topic == '/visualization':
                    frames |= {m.header.frame_id for m in msg.markers}
                    arrows += sum(m.ns == 'contacts' and m.action == 0 for m in msg.markers)
    assert set(last) == wanted
    for p in paths:
        assert math.isfinite(resolve(last[split(p)[0]], p)), p
    assert frames == {FRAME}                    # one frame: no transform needed
    assert {'rotor', 'strips'} <= {m.ns for m in last['/visualization'].markers}
    assert arrows > 0                           # the contact forces are in the bag too


def test_demo_fails_cleanly_on_a_bad_model(tmp_path):
    proc = subprocess.run(
        [sys.executable, '-m', 'ipmc_motor_ros.cli', 'demo', '--model-config', 'nope'],
        capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2 and 'unknown motor config' in proc.stderr
    assert 'Traceback' not in proc.stderr
