"""Property-based fuzzing (hypothesis) of what a hostile user controls.

Commands (every validator of an incoming message), parameter values (every spec's check
against every kind of value), and bag files (random damage): the code answers with a
result or its own error class, in bounded words, and never with anything else. The slow,
wide fuzz runs in benchmarks/; these are bounded to a few seconds each.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fuzz_examples import EXAMPLES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ipmc_motor_ros.nodes import driver_node, sim_node
from ipmc_motor_ros.ros import conversions as conv

FAST = settings(max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
values = st.recursive(
    st.none() | st.booleans() | st.integers(min_value=-2**70, max_value=2**70) | floats
    | st.text(max_size=300),
    lambda inner: st.lists(inner, max_size=40) | st.dictionaries(st.text(max_size=8), inner,
                                                                  max_size=8),
    max_leaves=200)


@FAST
@given(data=st.lists(floats, max_size=12),
       dims=st.lists(st.tuples(st.text(max_size=60), st.integers(0, 2**32 - 1)), max_size=40),
       reject=st.floats(0.0, 100.0))
def test_phase_voltages_are_taken_exactly_when_they_are_valid(data, dims, reject):
    from std_msgs.msg import MultiArrayDimension
    msg = conv.Float64MultiArray(data=data)
    msg.layout.dim = [MultiArrayDimension(label=lab, size=size, stride=size)
                      for lab, size in dims]
    chk = conv.voltages_from_msg(msg, 4, reject)
    valid = (len(data) == 4 and all(math.isfinite(v) and abs(v) <= reject for v in data)
             and (not dims or (len(dims) == 1 and dims[0][1] == 4)))
    assert chk.ok == valid
    if valid:
        assert np.array_equal(chk.value, np.asarray(data))
    else:
        assert 0 < len(chk.reason) <= conv.MAX_REASON_CHARS


@FAST
@given(names=st.lists(st.text(max_size=30), max_size=5),
       position=st.lists(floats, max_size=5), velocity=st.lists(floats, max_size=5),
       command=st.sampled_from(['position', 'velocity']))
def test_joint_commands_and_encoder_readings(names, position, velocity, command):
    from sensor_msgs.msg import JointState
    msg = JointState(name=names, position=position, velocity=velocity)
    for chk in (conv.joint_command_from_msg(msg, command), conv.encoder_from_msg(msg)):
        assert chk.ok or 0 < len(chk.reason) <= conv.MAX_REASON_CHARS
    chk = conv.joint_command_from_msg(msg, command)
    if chk.ok:
        i = names.index('rotor_joint')
        assert chk.value == (position if command == 'position' else velocity)[i]
        assert math.isfinite(chk.value)


@FAST
@given(times=st.lists(st.floats(-10.0, 1e4), max_size=8), pos=st.lists(floats, max_size=8),
       start=st.floats(-100.0, 100.0))
def test_trajectories_are_followed_or_refused_by_name(times, pos, start):
    from ipmc_motor_ros.model.trajectory import TrajectoryError, check
    try:
        traj = check(times, pos, None, start_rad=start, max_speed_radps=0.5)
    except TrajectoryError as exc:
        assert str(exc)
        return
    # a taken trajectory never runs backwards or faster than allowed
    ts = (0.0, *traj.times_s)
    ps = (traj.start_rad, *traj.positions_rad)
    for (t0, p0), (t1, p1) in zip(zip(ts, ps), zip(ts[1:], ps[1:])):
        assert t1 > t0 and p1 >= p0 - 0.011 and (p1 - p0) / (t1 - t0) <= 0.5 * (1 + 1e-9)


@pytest.mark.parametrize('mod', [sim_node, driver_node])
def test_every_parameter_check_answers_any_value_briefly(mod):
    @FAST
    @given(value=values)
    def check(value):
        for spec in mod.SPECS:
            reason = spec.check(value)
            assert isinstance(reason, str) and len(reason) <= 400, (spec.name, reason[:100])
    check()


def _alias_nest(levels: int) -> str:
    """Return a flow YAML value of nested aliases: 9**levels leaves in a few hundred bytes."""
    parts = ['&a0 [x, x, x, x, x, x, x, x, x]']
    for k in range(1, levels + 1):
        parts.append(f'&a{k} [' + ', '.join([f'*a{k - 1}'] * 9) + ']')
    return '[' + ', '.join(parts) + ']'


#: Every place of a model file where a list or a text is taken (and so could be quoted).
MODEL_KEYS = [('name',), ('description',), ('actuator', 'config'), ('mechanics', 'config'),
              ('drive', 'phase_offsets_rad'), ('stator', 'polarity'),
              ('stator', 'actuator_angles_deg'), ('stator', 'tilt_deg'),
              ('rotor', 'n_teeth'), ('physics', 'time_step_s')]


@pytest.mark.parametrize('levels', [9, 4], ids=['bomb', 'below-the-bound'])
@pytest.mark.parametrize('keys', MODEL_KEYS, ids=['.'.join(k) for k in MODEL_KEYS])
def test_a_nested_alias_value_under_any_model_key_is_refused_in_bounded_words(
        tmp_path, keys, levels):
    """Refuse nine levels (387M values) while parsing; four (8k) reach the key's check.

    The key's own check quotes an excerpt. Either way in bounded memory.
    """
    import shutil
    import tracemalloc

    import yaml

    from ipmc_motor_ros.model.config import config_dir
    from ipmc_motor_ros.model.errors import ConfigError
    from ipmc_motor_ros.model.motor import load_motor_config
    for f in (config_dir() / 'models').glob('*.yaml'):
        shutil.copy(f, tmp_path / f.name)
    data = yaml.safe_load((tmp_path / 'paper_stepping.yaml').read_text())
    node = data
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = 'BOMB_HERE'
    bomb = tmp_path / 'bomb.yaml'
    bomb.write_text(yaml.safe_dump(data).replace('BOMB_HERE', _alias_nest(levels)))
    assert bomb.stat().st_size < 6000
    tracemalloc.start()
    try:
        with pytest.raises(ConfigError) as exc:
            load_motor_config(str(bomb))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(str(exc.value)) < 600, str(exc.value)[:300]
    assert peak < 64e6, peak
    if levels == 9:
        assert 'values' in str(exc.value) and 'bomb.yaml' in str(exc.value)
    else:
        assert keys[-1] in str(exc.value)


def test_a_yaml_alias_bomb_as_bag_metadata_is_one_bounded_error(tmp_path):
    from ipmc_motor_ros.bag.errors import BagReadError
    from ipmc_motor_ros.bag.metadata import read_metadata
    (tmp_path / 'metadata.yaml').write_text(
        'rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n'
        f'  relative_file_paths: {_alias_nest(9)}\n')
    with pytest.raises(BagReadError) as exc:
        read_metadata(tmp_path)
    assert 'values' in str(exc.value) and len(str(exc.value)) < 600


@pytest.fixture(scope='module')
def small_bag(tmp_path_factory):
    from bag_helpers import write_positions
    bag = tmp_path_factory.mktemp('fuzz') / 'bag'
    write_positions(bag, 300, chunk_size=2048)
    return bag


@settings(max_examples=max(EXAMPLES // 3, 1), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(1, 255)), max_size=6),
       cut=st.one_of(st.none(), st.floats(0.0, 1.0)))
def test_a_damaged_bag_reads_recovers_or_says_why(small_bag, tmp_path_factory, flips, cut):
    import shutil

    from ipmc_motor_ros.bag import BagError, BagReader
    from ipmc_motor_ros.bag.recover import recover_bag
    work = tmp_path_factory.mktemp('case')
    bag = work / 'bag'
    shutil.copytree(small_bag, bag)
    path = next(bag.glob('*.mcap'))
    data = bytearray(path.read_bytes())
    for where, mask in flips:
        data[min(int(where * len(data)), len(data) - 1)] ^= mask
    if cut is not None:
        data = data[:int(cut * len(data))]
    path.write_bytes(bytes(data))
    try:
        with BagReader(bag) as reader:
            for _ in reader.messages():
                pass
    except BagError as exc:
        assert str(exc) and '\n' not in str(exc)
    try:
        report = recover_bag(bag, out=work / 'fixed')
    except BagError as exc:
        assert str(exc) and '\n' not in str(exc)
    else:
        with BagReader(work / 'fixed') as reader:         # what recover wrote reads
            assert sum(1 for _ in reader.messages()) == report.messages
    assert not list(bag.glob('.recover-*'))


def _leaves(node, path=()):
    """Yield the key paths of every value in a parsed YAML mapping (its leaves and lists)."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield path + (k,)
            yield from _leaves(v, path + (k,))
    elif isinstance(node, list):
        for i in range(len(node)):
            yield path + (i,)


@pytest.fixture(scope='module')
def model_dir(tmp_path_factory):
    import shutil

    from ipmc_motor_ros.model.config import config_dir
    d = tmp_path_factory.mktemp('models')
    for f in (config_dir() / 'models').glob('*.yaml'):
        shutil.copy(f, d / f.name)
    return d


@pytest.mark.parametrize('name', ['paper_stepping', 'actuator', 'mechanics'])
def test_a_model_file_with_any_value_changed_loads_or_names_the_problem(model_dir, name):
    import copy

    import yaml

    from ipmc_motor_ros.model.errors import ConfigError
    from ipmc_motor_ros.model.motor import load_motor_config
    base = yaml.safe_load((model_dir / f'{name}.yaml').read_text())
    paths = sorted(set(_leaves(base)), key=str)

    keys = st.text(max_size=8) | st.integers(-3, 3) | st.booleans() | st.none()
    mappings = st.dictionaries(keys, values, max_size=12)

    @settings(max_examples=max(10, EXAMPLES // 3), deadline=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(path=st.sampled_from(paths),
           value=values | floats | st.integers(-10, 10) | mappings, drop=st.booleans())
    def check(path, value, drop):
        data = copy.deepcopy(base)
        node = data
        for k in path[:-1]:
            node = node[k]
        if drop and isinstance(node, dict):
            del node[path[-1]]
        else:
            node[path[-1]] = value
        target = model_dir / f'fuzz_{name}.yaml'
        target.write_text(yaml.safe_dump(data))
        motor = model_dir / 'fuzz_motor.yaml'
        if name == 'paper_stepping':
            motor = target
        else:                                # the motor file that refers to it
            m = yaml.safe_load((model_dir / 'paper_stepping.yaml').read_text())
            m[name]['config'] = target.name
            motor.write_text(yaml.safe_dump(m))
        try:
            cfg = load_motor_config(str(motor))
        except ConfigError as exc:      # (the longest: an excerpt and the allowed keys)
            assert 0 < len(str(exc)) <= 800, str(exc)[:300]
            return
        assert cfg.n_actuators >= 1 and math.isfinite(cfg.time_step_s)
    check()


def test_samples_keyed_by_mixed_types_are_a_config_error():
    # found by benchmarks/fuzz_wide.py (1000 examples): sorting the keys raised TypeError
    from ipmc_motor_ros.model.actuator import default_config_path, params_from_mapping
    from ipmc_motor_ros.model.config import load_yaml
    from ipmc_motor_ros.model.errors import ConfigError
    data = dict(load_yaml(default_config_path()), samples={'': None, 0: None})
    with pytest.raises(ConfigError, match='unknown sample'):
        params_from_mapping(data)
