"""The launch file's argument handling (ros/launch_args, no launch needed)."""

import pytest

from ipmc_motor_ros.model.errors import ConfigError
from ipmc_motor_ros.ros.launch_args import node_overrides
from ipmc_motor_ros.settings.files import shipped_params_path


def args(**given):
    base = dict(real_time_factor='', model_config='', mode='', command='', output='',
                sim_params=str(shipped_params_path('sim_node')))
    base.update(given)
    return base


def test_no_arguments_leave_the_parameter_files_in_charge():
    over = node_overrides(args())
    assert over['sim_node'] == {}
    # the shipped sim: 1.0; the drive starts with the motor (its first encoder reading)
    assert over['driver_node'] == {'use_sim_time': False, 'wait_for_encoder': True}
    assert over['recorder_node'] == {'use_sim_time': False}


def test_given_arguments_override(tmp_path):
    over = node_overrides(args(real_time_factor='5.0', model_config='paper_literal',
                               mode='closed_loop', output=str(tmp_path / 'bag')))
    assert over['sim_node'] == {'real_time_factor': 5.0, 'model_config': 'paper_literal'}
    assert over['driver_node'] == {'use_sim_time': True, 'model_config': 'paper_literal',
                                   'mode': 'closed_loop', 'wait_for_encoder': True}
    assert over['recorder_node'] == {'use_sim_time': True, 'output': str(tmp_path / 'bag')}


def test_a_users_sim_file_decides_the_clock(tmp_path):
    # a faster sim set in the user's file (no argument): the others follow /clock, and
    # nothing is passed that would override the file
    user = tmp_path / 'sim.yaml'
    user.write_text('sim_node:\n  ros__parameters:\n    real_time_factor: 0.0\n')
    over = node_overrides(args(sim_params=str(user)))
    assert over['sim_node'] == {}
    assert over['driver_node']['use_sim_time'] and over['recorder_node']['use_sim_time']
    # a user file without it: the shipped default (wall clock)
    user.write_text('sim_node:\n  ros__parameters:\n    publish_rate: 50.0\n')
    assert not node_overrides(args(sim_params=str(user)))['driver_node']['use_sim_time']


def test_robot_state_publisher_gets_the_sims_models_urdf(tmp_path):
    import io

    import pytest
    import yourdfpy

    from ipmc_motor_ros.model.fem import rotor_mass_properties
    from ipmc_motor_ros.model.motor import load_motor_config
    from ipmc_motor_ros.ros.launch_args import state_publisher
    assert state_publisher(args(), 'motor1', installed=False) is None        # auto
    assert state_publisher(args(robot_state_publisher='false'), '', installed=True) is None
    rsp = state_publisher(args(model_config='paper_literal', real_time_factor='5'),
                          '/motor1', installed=True)
    assert rsp['frame_prefix'] == 'motor1/' and rsp['use_sim_time'] is True
    robot = yourdfpy.URDF.load(io.StringIO(rsp['robot_description']), load_meshes=False)
    mass = rotor_mass_properties(load_motor_config('paper_literal').rotor).mass_kg
    assert robot.link_map['rotor'].inertial.mass == pytest.approx(mass, rel=1e-8)
    # the model from the user's sim file when no argument names one
    user = tmp_path / 'sim.yaml'
    user.write_text('/**/sim_node:\n  ros__parameters:\n    model_config: paper_literal\n')
    rsp2 = state_publisher(args(sim_params=str(user), robot_state_publisher='true'), '',
                           installed=False)
    assert rsp2['robot_description'] == state_publisher(
        args(model_config='paper_literal'), '', installed=True)['robot_description']
    assert rsp2['frame_prefix'] == '' and rsp2['use_sim_time'] is False
    with pytest.raises(ValueError, match='auto, true or false'):
        state_publisher(args(robot_state_publisher='maybe'), '', installed=True)
    # beside it the sim does not publish the description, its markers on the prefixed root
    over = node_overrides(args(namespace='motor1', state_publisher='started'))
    assert over['sim_node'] == {'publish_robot_description': False,
                                'frame_id': 'motor1/motor'}


def test_record_holds_the_motor_until_the_recorder_subscribed():
    from ipmc_motor_ros.ros.launch_args import RECORDER_WAIT_S
    assert node_overrides(args(record='true'))['sim_node'] == {
        'wait_for_subscribers': RECORDER_WAIT_S}
    assert node_overrides(args(record='True'))['sim_node'] == node_overrides(
        args(record='1'))['sim_node'] == {'wait_for_subscribers': RECORDER_WAIT_S}
    assert 'wait_for_subscribers' not in node_overrides(args(record='false'))['sim_node']


def test_a_bad_real_time_factor_is_named():
    import pytest
    with pytest.raises(ValueError, match=r'real_time_factor:=abc: not a number'):
        node_overrides(args(real_time_factor='abc'))


def test_a_value_the_sim_would_refuse_in_its_file_is_named(tmp_path):
    # the launch reads the sim's file to decide the clock and the model: the sim's own
    # parameter ranges judge what it reads there
    user = tmp_path / 'sim.yaml'
    user.write_text('sim_node:\n  ros__parameters:\n    real_time_factor: -2.0\n')
    with pytest.raises(ValueError, match=r'real_time_factor.*-2\.0'):
        node_overrides(args(sim_params=str(user)))
    user.write_text('sim_node:\n  ros__parameters:\n    model_config: 7\n')
    from ipmc_motor_ros.ros.launch_args import state_publisher
    with pytest.raises(ValueError, match=r'model_config: expected a string, got 7'):
        state_publisher(args(sim_params=str(user)), '', installed=True)


def test_a_sim_file_keyed_by_its_namespace_applies_there(tmp_path):
    # the keys rcl accepts for /motor1/sim_node: the launch helper reads the same ones
    user = tmp_path / 'sim.yaml'
    for key in ('/motor1/sim_node', 'motor1/sim_node', '/*/sim_node', '/**', '/motor1/*'):
        user.write_text(f'{key}:\n  ros__parameters:\n    real_time_factor: 2.0\n')
        over = node_overrides(args(sim_params=str(user), namespace='motor1'))
        assert over['driver_node']['use_sim_time'], key
    # a file for another motor does not apply to this one: named, not ignored
    user.write_text('/motor2/sim_node:\n  ros__parameters:\n    real_time_factor: 2.0\n')
    with pytest.raises(ConfigError, match='/motor1/sim_node'):
        node_overrides(args(sim_params=str(user), namespace='motor1'))


def test_the_motor_is_mounted_on_a_parent_frame_when_one_is_given():
    from ipmc_motor_ros.ros.launch_args import mount_transform
    assert mount_transform('', '0 0 0 0 0 0', 'm1') is None
    assert mount_transform('base_link', '0.1 0 0.02 0 0 1.5708', 'm1') == [
        '--x', '0.1', '--y', '0.0', '--z', '0.02', '--roll', '0.0', '--pitch', '0.0',
        '--yaw', '1.5708', '--frame-id', 'base_link', '--child-frame-id', 'm1/motor']
    assert mount_transform('base_link', '0 0 0 0 0 0', '')[-1] == 'motor'
    with pytest.raises(ValueError, match='six numbers'):
        mount_transform('base_link', '0 0 0', '')


def test_managed_starts_the_lifecycle_nodes():
    from ipmc_motor_ros.ros.launch_args import executables
    from ipmc_motor_ros.settings.files import shipped_params_path
    assert executables('false') == {'sim_node': 'sim_node', 'driver_node': 'driver_node'}
    assert executables('true') == {'sim_node': 'sim_lifecycle_node',
                                   'driver_node': 'driver_lifecycle_node'}
    setup = (shipped_params_path('sim_node').parents[1] / 'setup.py')
    if setup.is_file():                     # (the source tree: each is a console script)
        for exe in executables('true').values():
            assert f"'{exe} = " in setup.read_text()
    with pytest.raises(ValueError, match='managed:=maybe'):
        executables('maybe')


def test_a_joint_prefix_names_the_description_the_frames_and_the_mount(tmp_path):
    from ipmc_motor_ros.ros.launch_args import mount_transform, state_publisher
    # given as an argument, or in the sim's parameter file
    user = tmp_path / 'sim.yaml'
    user.write_text('/**/sim_node:\n  ros__parameters:\n    joint_prefix: m1_\n')
    for given in (args(joint_prefix='m1_'), args(sim_params=str(user))):
        rsp = state_publisher({**given, 'robot_state_publisher': 'true'}, 'motor1', True)
        assert 'name="m1_rotor_joint"' in rsp['robot_description']
        over = node_overrides({**given, 'namespace': 'motor1', 'state_publisher': 'started'})
        assert over['sim_node']['frame_id'] == 'motor1/m1_motor'
        assert mount_transform('base_link', '0 0 0 0 0 0', 'motor1',
                               'm1_')[-1] == 'motor1/m1_motor'
    over = node_overrides(args(joint_prefix='m1_'))
    assert over['sim_node']['joint_prefix'] == over['driver_node']['joint_prefix'] == 'm1_'
