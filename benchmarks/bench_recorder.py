"""Recorder benchmarks (issue 6, section 6), figures printed; about two minutes by default.

1. Write path: the recorder's ``BagWriter.write`` (raw CDR bytes to disk, zstd chunks, its
   bookkeeping) against a plain ``mcap`` Writer writing the same serialized messages with the
   same chunk size and compression. Goal: >= 0.7x.
2. End to end over DDS: the highest publish rate (sensor_msgs/JointState, reliable) that the
   recorder takes with zero drops, against the highest rate the same receive loop takes when
   it writes nothing. Goal: >= 0.8x. Publisher and recorder are separate processes.

Usage: python benchmarks/bench_recorder.py [--messages N] [--rates 2000,5000,...]
       [--seconds S] [--skip-dds]. Set ROS_DOMAIN_ID; AMENT_PREFIX_PATH defaults to the venv.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', '173')


def sample_messages(n: int) -> list[tuple[str, str, bytes]]:
    """Return n serialized messages in the sim's mix (joint states, arrays, markers)."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension
    from visualization_msgs.msg import Marker, MarkerArray

    js = JointState(name=['rotor_joint'], position=[1.0], velocity=[0.5], effort=[1e-4])
    fa = Float64MultiArray(data=[0.1, 0.2, 0.3, 0.4])
    fa.layout.dim = [MultiArrayDimension(label='actuator', size=4, stride=4)]
    markers = MarkerArray(markers=[Marker(id=k, ns='strip') for k in range(5)])
    for m in markers.markers:
        m.points = [m.pose.position for _ in range(20)]
    kinds = [('/joint_states', 'sensor_msgs/msg/JointState', serialize_message(js)),
             ('/actuator_currents', 'std_msgs/msg/Float64MultiArray', serialize_message(fa)),
             ('/visualization', 'visualization_msgs/msg/MarkerArray',
              serialize_message(markers))]
    # mix: 10 small messages per marker array, as at 100 Hz state / 10 Hz markers
    mix = [kinds[0], kinds[1]] * 5 + [kinds[2]]
    return [mix[i % len(mix)] for i in range(n)]


def bench_write(n: int, chunk_size: int, repeats: int = 3) -> dict:
    from mcap.writer import CompressionType, IndexType, Writer

    from ipmc_motor_ros.bag.msgdefs import message_definition
    from ipmc_motor_ros.bag.writer import BagWriter

    msgs = sample_messages(n)
    nbytes = sum(len(m[2]) for m in msgs)
    types = {t: ty for t, ty, _ in msgs}
    best = {'recorder': float('inf'), 'mcap': float('inf')}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeats):
            t0 = time.perf_counter()
            w = BagWriter(Path(tmp) / f'rec{r}', chunk_size=chunk_size, chunk_interval=0)
            ids = {t: w.add_topic(t, ty) for t, ty in types.items()}
            write = w.write
            for i, (topic, _, data) in enumerate(msgs):
                write(ids[topic], data, 1000 + i, 1000 + i, i)
            w.close()
            best['recorder'] = min(best['recorder'], time.perf_counter() - t0)

            t0 = time.perf_counter()
            with open(Path(tmp) / f'plain{r}.mcap', 'wb') as f:
                mw = Writer(f, chunk_size=chunk_size, compression=CompressionType.ZSTD,
                            index_types=IndexType.CHUNK | IndexType.MESSAGE)
                mw.start(profile='ros2', library='bench')
                cids = {}
                for topic, ty in types.items():
                    sid = mw.register_schema(ty, 'ros2msg', message_definition(ty).encode())
                    cids[topic] = mw.register_channel(topic, 'cdr', sid,
                                                      {'offered_qos_profiles': ''})
                add = mw.add_message
                for i, (topic, _, data) in enumerate(msgs):
                    add(cids[topic], 1000 + i, data, 1000 + i, i)
                mw.finish()
            best['mcap'] = min(best['mcap'], time.perf_counter() - t0)
    return {'messages': n, 'bytes': nbytes,
            'recorder_msg_s': n / best['recorder'], 'mcap_msg_s': n / best['mcap'],
            'ratio': best['mcap'] / best['recorder']}


PUBLISHER = r'''
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
rate, seconds = float(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = rclpy.create_node('bench_publisher')
pub = node.create_publisher(JointState, '/joint_states',
                            QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
deadline = time.monotonic() + 30
while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
    time.sleep(0.01)
time.sleep(0.5)
msg = JointState(name=['rotor_joint'], position=[0.0], velocity=[0.5], effort=[0.0])
n = int(rate * seconds)
t0 = time.monotonic()
for i in range(n):
    msg.position[0] = float(i)
    pub.publish(msg)
    target = t0 + (i + 1) / rate
    while time.monotonic() < target:
        pass
elapsed = time.monotonic() - t0
print(n, n / elapsed, flush=True)
time.sleep(1.0)
'''

# The recorder's receive loop; with "null" it counts instead of writing.
RECEIVER = r'''
import signal, sys, rclpy
from rclpy.signals import SignalHandlerOptions
sys.path.insert(0, sys.argv[3])
from ipmc_motor_ros.nodes.recorder_node import RecorderNode
from rclpy.parameter import Parameter
rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
node = RecorderNode(parameter_overrides=[
    Parameter('output', value=sys.argv[1]), Parameter('topics', value=['/joint_states']),
    Parameter('discovery_period', value=0.05), Parameter('status_period', value=0.0)])
count = [0]
if sys.argv[2] == 'null':
    def write(tid, data, log_time, pub_time, seq=0):
        count[0] += 1
    node.writer.write = write
signal.signal(signal.SIGINT, node.request_stop)
signal.signal(signal.SIGTERM, node.request_stop)
node.run()
result = node.writer.close()
print(count[0] if sys.argv[2] == 'null' else result.message_count, flush=True)
node.destroy_node()
rclpy.try_shutdown()
'''


def run_dds(mode: str, rate: float, seconds: float) -> tuple[int, int, float]:
    """Return (published, received, achieved publish rate) for one run."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO), env.get('PYTHONPATH')) if p)
    with tempfile.TemporaryDirectory() as tmp:
        rec = subprocess.Popen([sys.executable, '-c', RECEIVER, str(Path(tmp) / 'bag'), mode,
                                str(REPO)], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
        try:
            pub = subprocess.run([sys.executable, '-c', PUBLISHER, str(rate), str(seconds)],
                                 env=env, capture_output=True, text=True,
                                 timeout=seconds * 3 + 60)
            published, achieved = pub.stdout.split()
            rec.send_signal(2)
            out, _ = rec.communicate(timeout=60)
        finally:
            if rec.poll() is None:
                rec.kill()
                rec.wait()
    return int(published), int(out.split()[-1]), float(achieved)


def max_zero_drop(mode: str, rates: list[float], seconds: float) -> tuple[float, list]:
    best, rows = 0.0, []
    for rate in rates:
        published, received, achieved = run_dds(mode, rate, seconds)
        rows.append((rate, achieved, published, received))
        print(f'  {mode:6s} {rate:8.0f}/s (achieved {achieved:8.0f}/s): '
              f'{received}/{published} received', flush=True)
        if received == published:
            best = max(best, achieved)
        else:
            break
    return best, rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--messages', type=int, default=200_000)
    parser.add_argument('--chunk-size', type=int, default=256 * 1024)
    parser.add_argument('--rates', default='2000,5000,8000,11000,14000,17000,20000')
    parser.add_argument('--seconds', type=float, default=3.0, help='per DDS run')
    parser.add_argument('--skip-dds', action='store_true')
    args = parser.parse_args()

    w = bench_write(args.messages, args.chunk_size)
    print(f'write path, {w["messages"]} messages ({w["bytes"] / 1e6:.1f} MB, sim mix), '
          f'chunk {args.chunk_size} B zstd:')
    print(f'  recorder BagWriter : {w["recorder_msg_s"]:10.0f} msg/s')
    print(f'  plain mcap Writer  : {w["mcap_msg_s"]:10.0f} msg/s')
    print(f'  ratio              : {w["ratio"]:.2f}x (goal >= 0.7x)')
    if args.skip_dds:
        return 0
    rates = [float(r) for r in args.rates.split(',')]
    print(f'end to end over DDS (JointState, reliable, {args.seconds:.0f} s per rate):',
          flush=True)
    null_best, _ = max_zero_drop('null', rates, args.seconds)
    rec_best, _ = max_zero_drop('record', rates, args.seconds)
    print(f'  max zero-drop rate, receive only : {null_best:8.0f} msg/s')
    print(f'  max zero-drop rate, recording    : {rec_best:8.0f} msg/s')
    if null_best:
        print(f'  ratio                            : {rec_best / null_best:.2f}x (goal >= 0.8x)')
    if null_best >= rates[-1] * 0.95:
        print('  (the receive-only loop took the highest rate tried: the publisher or '
              '--rates is the limit)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
