"""``ipmc-motor bag info/recover``, ``replay`` and ``plot`` on bad input: one line, exit 2."""

from __future__ import annotations

import pytest
from mcap.writer import Writer
from ros_fixtures import (
    JS,
    T0,
    cdr,
    joint_state,
    run_cli,
)

from ipmc_motor_ros.bag import BagWriter

pytestmark = pytest.mark.usefixtures('ament_env')


def good_bag(path):
    with BagWriter(path) as w:
        tid = w.add_topic('/joint_states', JS)
        for i in range(10):
            t = T0 + i * 10**7
            w.write(tid, cdr(joint_state(t, ['rotor_joint'], [i], [0], [0]), JS), t, t)
    return path


def bad_inputs(tmp_path):
    cases = {}
    cases['missing'] = (tmp_path / 'nope', 'no such bag')
    (tmp_path / 'empty.mcap').write_bytes(b'')
    cases['empty'] = (tmp_path / 'empty.mcap', 'empty file')
    (tmp_path / 'text.mcap').write_text('hello, not an mcap\n' * 20)
    cases['garbage'] = (tmp_path / 'text.mcap', 'not an MCAP file')
    with open(tmp_path / 'plain.mcap', 'wb') as f:  # a valid MCAP that is not a ROS 2 bag
        w = Writer(f)
        w.start(profile='', library='test')
        sid = w.register_schema('thing', 'jsonschema', b'{}')
        cid = w.register_channel('/thing', 'json', sid)
        w.add_message(cid, 1, b'{}', 1)
        w.finish()
    cases['non-ros'] = (tmp_path / 'plain.mcap', 'not a ROS 2 bag')
    data = (good_bag(tmp_path / 'good') / 'good_0.mcap').read_bytes()
    (tmp_path / 'trunc.mcap').write_bytes(data[:len(data) // 2])
    cases['truncated'] = (tmp_path / 'trunc.mcap', 'recover')
    (tmp_path / 'nometa').mkdir()
    (tmp_path / 'nometa' / 'metadata.yaml').write_text('rosbag2_bagfile_information: [1, 2')
    cases['bad-yaml'] = (tmp_path / 'nometa', 'not valid YAML')
    (tmp_path / 'emptydir').mkdir()
    cases['empty-dir'] = (tmp_path / 'emptydir', 'neither metadata.yaml nor .mcap')
    return cases


@pytest.mark.parametrize('command', [['bag', 'info'], ['plot', '--no-figures'], ['replay']])
def test_bad_bags_give_one_clear_line(tmp_path, command, capsys):
    from ipmc_motor_ros.cli import main
    for name, (path, text) in bad_inputs(tmp_path).items():
        if command[0] != 'bag' and name not in ('missing', 'garbage', 'non-ros', 'truncated'):
            continue  # the same reader: keep the test short
        # in this process: the same main() (replay judges the bag before it starts its node)
        rc, err = main([*command, str(path)]), capsys.readouterr().err
        assert rc == 2, (name, err)
        assert 'Traceback' not in err, (name, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1, (name, err)
        assert text in lines[0], (name, lines[0])


def test_info_lists_topics_counts_duration(tmp_path):
    bag = good_bag(tmp_path / 'ok')
    result = run_cli('bag', 'info', str(bag))
    assert result.returncode == 0, result.stderr
    assert 'Messages:   10' in result.stdout
    assert 'Duration:   0.090 s' in result.stdout
    assert '/joint_states  sensor_msgs/msg/JointState  10 msgs' in result.stdout


def test_recover_of_garbage_is_one_line(tmp_path):
    (tmp_path / 'junk').mkdir()
    (tmp_path / 'junk' / 'junk_0.mcap').write_bytes(b'\x00' * 100)
    result = run_cli('bag', 'recover', str(tmp_path / 'junk'))
    assert result.returncode == 2 and 'Traceback' not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize('option, words', [(['--rate', '0'], 'rate'),
                                           (['--wait-for-matched', '-1'], 'wait_for_matched')])
def test_replay_options_are_judged_by_the_nodes_ranges(tmp_path, option, words):
    # the CLI passes what was given; replay_node's parameter ranges refuse it, one line
    result = run_cli('replay', str(good_bag(tmp_path / 'ok')), *option, timeout=60)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr
    assert words in lines[0] and 'out of range' in lines[0], lines[0]
