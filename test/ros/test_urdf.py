"""The motor's URDF: parsed and validated by yourdfpy, its numbers the model's."""

import io
import math

import numpy as np
import pytest
import yourdfpy

from ipmc_motor_ros.cli import main
from ipmc_motor_ros.model.fem import rotor_mass_properties
from ipmc_motor_ros.model.motor import load_motor_config, strip_mounts
from ipmc_motor_ros.ros.conversions import ROTOR_JOINT
from ipmc_motor_ros.ros.urdf import TOPIC_BASED_PLUGIN, robot_description


def load(text: str) -> yourdfpy.URDF:
    robot = yourdfpy.URDF.load(io.StringIO(text), build_scene_graph=True,
                               load_meshes=False)
    assert robot.validate(), robot.errors
    return robot


@pytest.fixture(scope='module')
def config():
    return load_motor_config('paper_stepping')


def test_the_urdf_is_valid_and_holds_the_models_rotor(config):
    robot = load(robot_description(config))
    assert set(robot.link_map) == {'motor', 'stator', 'rotor'} and robot.base_link == 'motor'
    joint = robot.joint_map[ROTOR_JOINT]
    assert joint.type == 'continuous' and (joint.parent, joint.child) == ('motor', 'rotor')
    assert np.allclose(joint.axis, [0, 0, 1])
    mass = rotor_mass_properties(config.rotor)
    inertial = robot.link_map['rotor'].inertial
    assert inertial.mass == pytest.approx(mass.mass_kg, rel=1e-8)
    ixx, iyy = mass.transverse_inertia_kg_m2
    assert np.allclose(np.diag(inertial.inertia), [ixx, iyy, mass.polar_inertia_kg_m2],
                       rtol=1e-8, atol=0)
    # the rotor turns with the joint from where the model starts it: tooth 1 at the
    # model's initial angle + the joint (render.rotor_triangles draws the model's teeth)
    from ipmc_motor_ros.model.render import rotor_triangles
    tris = rotor_triangles(config).reshape(-1, 3)
    tips = tris[np.hypot(tris[:, 0], tris[:, 1]) > 0.999 * config.rotor.tooth_tip_radius_m]
    ang = np.arctan2(tips[:, 1], tips[:, 0])
    ang = ang[np.abs(ang - config.rotor_dynamics.initial_angle_rad) < 0.5]   # tooth 1's tip
    tooth1 = 0.5 * (ang.min() + ang.max())               # the middle of its tip edge
    for q in (0.0, math.pi / 2):
        robot.update_cfg({ROTOR_JOINT: q})
        tooth = next(v for v in robot.link_map['rotor'].visuals if v.name == 'tooth_1')
        at = robot.get_transform('rotor', 'motor') @ tooth.origin
        assert math.atan2(at[1, 3], at[0, 3]) == pytest.approx(tooth1 + q, abs=1e-9)
        assert math.hypot(at[0, 3], at[1, 3]) < config.rotor.tooth_tip_radius_m


def test_the_strips_stand_where_the_simulator_clamps_them(config):
    robot = load(robot_description(config))
    clamps, axes = strip_mounts(config.stator)
    g = config.actuator.geometry
    strips = [v for v in robot.link_map['stator'].visuals if v.name.startswith('strip_')]
    assert len(strips) == config.n_actuators == len(clamps)
    for v, c, e in zip(strips, clamps, axes):
        assert np.allclose(v.geometry.box.size, [g.length_m, g.thickness_m, g.width_m])
        assert np.allclose(v.origin[:2, 3], c + 0.5 * g.length_m * e, atol=1e-12)
        assert np.allclose(v.origin[:2, 0], e, atol=1e-9)       # its length along the axis


def test_sim_nodes_marker_frame_is_the_root_link(config):
    from ipmc_motor_ros.settings import SimSettings
    p = SimSettings.shipped_defaults()
    assert p['frame_id'] == ''                  # '': the root link, <joint_prefix>motor
    assert f"{p['joint_prefix']}motor" == load(robot_description(config)).base_link
    assert load(robot_description(config, prefix='m1_')).base_link == 'm1_motor'


def test_ros2_control_block_for_topic_based_ros2_control(config):
    import xml.etree.ElementTree as ET
    text = robot_description(config, prefix='m1_', ros2_control=True,
                             joint_commands_topic='/m1/joint_commands',
                             joint_states_topic='/m1/joint_states')
    robot = load(text)
    assert set(robot.link_map) == {'m1_motor', 'm1_stator', 'm1_rotor'}
    block = ET.fromstring(text).find('ros2_control')
    assert block.find('hardware/plugin').text == TOPIC_BASED_PLUGIN
    params = {p.get('name'): p.text for p in block.findall('hardware/param')}
    assert params == {'joint_commands_topic': '/m1/joint_commands',
                      'joint_states_topic': '/m1/joint_states',
                      'trigger_joint_command_threshold': '-1'}     # every cycle
    joint = block.find('joint')
    assert joint.get('name') == f'm1_{ROTOR_JOINT}'
    assert [c.get('name') for c in joint.findall('command_interface')] == ['position',
                                                                           'velocity']
    # the bridge's commands start where joint_states starts: 0, the rotation since t = 0
    initial = {s.get('name'): s.find('param[@name="initial_value"]')
               for s in joint.findall('state_interface')}
    assert float(initial['position'].text) == 0.0
    assert float(initial['velocity'].text) == 0.0 and initial['effort'] is None


def test_cli_prints_and_writes_it(tmp_path, capsys):
    assert main(['urdf']) == 0
    load(capsys.readouterr().out)
    out = tmp_path / 'motor.urdf'
    assert main(['urdf', '--ros2-control', '--out', str(out)]) == 0
    assert '<ros2_control' in out.read_text()
    assert main(['urdf', '--prefix', 'm1_', '--ros2-control']) == 0
    robot = load(capsys.readouterr().out)
    assert 'm1_rotor_joint' in robot.joint_map and robot.base_link == 'm1_motor'
    assert main(['urdf', '--model', str(tmp_path / 'nope.yaml')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('ipmc-motor urdf: error:'), err


def test_the_shipped_controllers_fit_the_ros2_control_block(config):
    import xml.etree.ElementTree as ET
    from pathlib import Path

    import yaml
    path = Path(__file__).resolve().parents[2] / 'config' / 'ros2_control' / 'controllers.yaml'
    ctl = yaml.safe_load(path.read_text())
    types = {k: v['type'] for k, v in ctl['controller_manager']['ros__parameters'].items()
             if isinstance(v, dict)}
    assert types['rotor_trajectory_controller'].startswith('joint_trajectory_controller/')
    jtc = ctl['rotor_trajectory_controller']['ros__parameters']
    joint = ET.fromstring(robot_description(config, ros2_control=True)).find(
        'ros2_control/joint')
    assert jtc['joints'] == [joint.get('name')] == [ROTOR_JOINT]
    offered = {c.get('name') for c in joint.findall('command_interface')}
    states = {c.get('name') for c in joint.findall('state_interface')}
    assert set(jtc['command_interfaces']) <= offered and set(jtc['state_interfaces']) <= states


def test_the_shipped_xacro_is_current_and_mounts_two_motors(config, tmp_path):
    # the shipped macro is the generator's output for paper_stepping; expanded by xacro
    # into a robot with two motors on its base_link, it parses and holds both, each as
    # robot_description(prefix) has it, one of them with the ros2_control block
    from pathlib import Path

    import xacro

    from ipmc_motor_ros.ros.urdf import xacro_macro
    shipped = Path(__file__).resolve().parents[2] / 'urdf' / 'ipmc_motor.urdf.xacro'
    assert shipped.read_text() == xacro_macro(config), \
        'regenerate: ipmc-motor urdf --xacro --out urdf/ipmc_motor.urdf.xacro'
    robot_file = tmp_path / 'robot.urdf.xacro'
    robot_file.write_text(f'''<?xml version="1.0"?>
<robot name="two_motors" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="{shipped}"/>
  <link name="base_link"/>
  <xacro:ipmc_motor prefix="m1_" parent="base_link"><origin xyz="0.1 0 0" rpy="0 0 0"/>
  </xacro:ipmc_motor>
  <xacro:ipmc_motor prefix="m2_" parent="base_link" ros2_control="true"
      joint_commands_topic="/m2/joint_commands" joint_states_topic="/m2/joint_states">
    <origin xyz="-0.1 0 0" rpy="0 0 1.5708"/>
  </xacro:ipmc_motor>
</robot>
''')
    text = xacro.process_file(str(robot_file)).toxml()
    robot = load(text)
    assert robot.base_link == 'base_link'
    for p in ('m1_', 'm2_'):
        alone = load(robot_description(config, prefix=p))
        assert set(alone.link_map) <= set(robot.link_map)
        assert robot.joint_map[f'{p}mount_joint'].parent == 'base_link'
        assert robot.joint_map[f'{p}{ROTOR_JOINT}'].type == 'continuous'
    at = robot.get_transform('m1_motor', 'base_link')
    assert np.allclose(at[:3, 3], [0.1, 0, 0])
    import xml.etree.ElementTree as ET
    blocks = ET.fromstring(text).findall('ros2_control')
    assert [b.get('name') for b in blocks] == ['m2_ipmc_motor']
    params = {p.get('name'): p.text for p in blocks[0].findall('hardware/param')}
    assert params['joint_commands_topic'] == '/m2/joint_commands'
    assert blocks[0].find('joint').get('name') == f'm2_{ROTOR_JOINT}'
