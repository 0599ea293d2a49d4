"""The drive across hosts over DDS: three Linux network namespaces on one bridge.

Host A runs sim_node, host B driver_node, recorder_node and a probe on the same
ROS_DOMAIN_ID, host C an observer on another domain; a second case finds the nodes through
a Fast DDS discovery server on A instead of multicast. Every process talks UDP over its
veth (``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``: no shared memory between the "hosts") with
``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``. The rotor must turn (seen from B), the recorder
on B must record the sim's topics, and C must see nothing of it. Needs root and ``ip
netns`` (skipped with the reason where namespaces are not permitted).
"""

import os
import shutil
import signal
import subprocess
import sys
import textwrap

import pytest

from ipmc_motor_ros.bag.reader import BagReader

TAG = f'{os.getpid() % 100000}'
HOSTS = ('a', 'b', 'c')

PROBE = textwrap.dedent('''
    import signal, sys, time, rclpy
    from sensor_msgs.msg import JointState
    stop = []
    rclpy.init()
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))   # (the test: B is done)
    node = rclpy.create_node('probe_' + sys.argv[1])
    seen = []
    node.create_subscription(JointState, 'joint_states',
                             lambda m: seen.append(m.position[0]), 10)
    want, deadline = float(sys.argv[2]), time.monotonic() + float(sys.argv[3])
    while time.monotonic() < deadline and not stop:
        rclpy.spin_once(node, timeout_sec=0.1)
        if want > 0 and seen and max(seen) - seen[0] >= want:
            break
    topics = sorted(n for n, _ in node.get_topic_names_and_types())
    print(len(seen), (max(seen) - seen[0]) if seen else 0.0, ' '.join(topics), flush=True)
''')


def _ip(*args):
    return subprocess.run(['ip', *args], capture_output=True, text=True, timeout=30)


def _netns_problem() -> str:
    if shutil.which('ip') is None:
        return 'no ip command (iproute2)'
    if os.geteuid() != 0:
        return 'not root: network namespaces need CAP_SYS_ADMIN'
    probe = f'ipmcprobe{TAG}'
    r = _ip('netns', 'add', probe)
    if r.returncode != 0:
        return f'ip netns add is not permitted here ({r.stderr.strip()})'
    _ip('netns', 'del', probe)
    return ''


@pytest.fixture
def hosts():
    """Yield {host: netns name} of three namespaces joined by a bridge (10.231.x.0/24)."""
    problem = _netns_problem()
    if problem:
        pytest.skip(f'multi-host test skipped: {problem}')
    bridge = f'ipbr{TAG}'
    names = {h: f'ipmc{TAG}{h}' for h in HOSTS}
    subnet = f'10.231.{int(TAG) % 250}'
    cmds = [['link', 'add', bridge, 'type', 'bridge'], ['link', 'set', bridge, 'up']]
    for i, (h, ns) in enumerate(names.items(), start=1):
        outer, inner = f'v{TAG}{h}', f'e{TAG}{h}'
        cmds += [['netns', 'add', ns],
                 ['link', 'add', outer, 'type', 'veth', 'peer', 'name', inner],
                 ['link', 'set', inner, 'netns', ns],
                 ['link', 'set', outer, 'master', bridge], ['link', 'set', outer, 'up'],
                 ['-n', ns, 'link', 'set', 'lo', 'up'],
                 ['-n', ns, 'addr', 'add', f'{subnet}.{i}/24', 'dev', inner],
                 ['-n', ns, 'link', 'set', inner, 'up', 'multicast', 'on'],
                 ['-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', inner]]
    try:
        for c in cmds:
            r = _ip(*c)
            assert r.returncode == 0, (c, r.stderr)
        yield {**names, 'ip_a': f'{subnet}.1'}
    finally:
        for ns in names.values():
            _ip('netns', 'del', ns)
        _ip('link', 'del', bridge)


def _env(ros_env, domain, server=''):
    env = dict(ros_env)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET',
               FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
    if server:
        env['ROS_DISCOVERY_SERVER'] = server
    return env


def _start(ns, env, args, log):
    return subprocess.Popen(['ip', 'netns', 'exec', ns, sys.executable, *args], env=env,
                            stdout=log, stderr=subprocess.STDOUT)


@pytest.mark.parametrize('discovery', ['multicast', 'server'])
def test_the_drive_across_hosts(hosts, ros_env, tmp_path, discovery):
    domain = int(ros_env['ROS_DOMAIN_ID'])
    server = f"{hosts['ip_a']}:11811" if discovery == 'server' else ''
    same, other = _env(ros_env, domain, server), _env(ros_env, (domain + 37) % 200 + 1)
    bag = tmp_path / 'bag'
    logs = {n: (tmp_path / f'{n}.log').open('w') for n in ('server', 'sim', 'driver', 'rec')}
    procs = []
    try:
        if server:     # a Fast DDS discovery server on A; the nodes find each other through it
            exe = shutil.which('fast-discovery-server') or str(
                os.path.join(os.path.dirname(sys.executable), 'fast-discovery-server'))
            procs.append(subprocess.Popen(
                ['ip', 'netns', 'exec', hosts['a'], exe, '-i', '0', '-l', hosts['ip_a'],
                 '-p', '11811'], env=same, stdout=logs['server'], stderr=subprocess.STDOUT))
        procs.append(_start(hosts['a'], same, ['-m', 'ipmc_motor_ros.nodes.sim_node', '--ros-args',
                                               '-p', 'real_time_factor:=4.0'], logs['sim']))
        procs.append(_start(hosts['b'], same, ['-m', 'ipmc_motor_ros.nodes.driver_node',
                                               '--ros-args', '-p', 'use_sim_time:=true'],
                            logs['driver']))
        # (the recorder finds its topics by discovery: with a discovery server it must be a
        # super client, as ros2 bag is; docs/nodes.md)
        rec_env = {**same, 'ROS_SUPER_CLIENT': 'TRUE'} if server else same
        procs.append(_start(hosts['b'], rec_env, ['-m', 'ipmc_motor_ros.nodes.recorder_node',
                                                  '--ros-args', '-p', f'output:={bag}',
                                                  '-p', 'use_sim_time:=true'], logs['rec']))
        # C (another domain) listens while B's probe waits for a stage and a half (until
        # told to stop: then it has listened as long as B needed)
        watcher = None if server else subprocess.Popen(
            ['ip', 'netns', 'exec', hosts['c'], sys.executable, '-c', PROBE, 'c', '0', '25'],
            env=other, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        # (a discovery-server client learns only what it subscribes to: the probe lists
        # topics, so it is a super client)
        probe_env = {**same, 'ROS_SUPER_CLIENT': 'TRUE'} if server else same
        probe = subprocess.run(
            ['ip', 'netns', 'exec', hosts['b'], sys.executable, '-c', PROBE, 'b', '2.4', '120'],
            env=probe_env, capture_output=True, text=True, timeout=180)
        if watcher:         # C listened all the while B's probe saw the motor turn
            watcher.send_signal(signal.SIGTERM)
        seen_c = watcher.communicate(timeout=60)[0] if watcher else ''
        for p in procs:
            assert p.poll() is None, (tmp_path / 'sim.log').read_text()[-2000:]
        n_b, turned_b, topics_b = probe.stdout.split('\n')[0].split(' ', 2)
        assert int(n_b) > 20 and float(turned_b) >= 2.4, probe.stdout + probe.stderr
        assert '/phase_voltages' in topics_b and '/clock' in topics_b
        if watcher:
            n_c, _, topics_c = (seen_c.strip().split('\n')[-1] + ' ').split(' ', 2)
            # (its own joint_states subscription is all it knows of)
            assert int(n_c) == 0, seen_c
            assert not {'/actuator_currents', '/clock', '/phase_voltages'} & set(
                topics_c.split()), seen_c
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in logs.values():
            f.close()
    # the recorder on B holds the sim's topics (from A) and the driver's
    with BagReader(bag) as reader:
        topics = set(reader.topics)
        assert {'/joint_states', '/actuator_currents', '/clock', '/phase_voltages'} <= topics
        assert reader.topics['/joint_states'].message_count > 20
