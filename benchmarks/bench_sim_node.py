"""sim_node performance (issue 5, section 6), bounded to about a minute.

1. Free running (real_time_factor 0), every publisher on (visualization at its default
   10 Hz): the real-time factor achieved, read from the sim's own /diagnostics; first with
   no reader of the state topics (the sim's own cost: the goal), then with this probe
   reading joint_states and actuator_voltages (at 2,500 ticks/s that is 5,000 messages/s,
   more than a single-threaded rclpy executor receives here: the reader then takes a
   core of this 2-core machine and the publisher pays for the delivery).
2. Real time (real_time_factor 1) with driver_node: CPU % of one core of the sim process
   (from /proc, user + system) and the p99 publish-period jitter at 100 Hz, measured as
   receive times of joint_states at a subscriber (an upper bound: it includes DDS delivery).
   The same with the live view on (``live:=true``) and a Foxglove client subscribed to
   every channel of it (another process: websockets, decoding nothing), off and on twice
   each, interleaved in one run so that they compare on the same machine load; the
   client's message rates are printed.
3. Closed-loop latency driver -> sim -> driver: a probe in the driver's place publishes a
   distinct phase_voltages command and times its return in the sim's published state (the
   tick that applied it, published together with the encoder reading the driver uses).

Run: ``python benchmarks/bench_sim_node.py [--seconds S] [--free-only]`` with the ROS
environment set
(AMENT_PREFIX_PATH, ROS_DOMAIN_ID; localhost discovery is forced).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def start(name: str, *ros_args: str) -> subprocess.Popen:
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(ROOT), env.get('PYTHONPATH')) if p)
    return subprocess.Popen([sys.executable, '-m', f'ipmc_motor_ros.nodes.{name}', '--ros-args',
                             '--log-level', 'warn', *ros_args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def cpu_s(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


class Probe:
    """An in-process node: diagnostics, joint_states receive times, command round trips."""

    def __init__(self, ctx):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        self.node = Node('bench_probe', context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.diag: list[dict[str, str]] = []
        self.js_wall: list[float] = []
        self.volts: list[tuple[float, np.ndarray]] = []
        self.want_js = False
        self.want_volts = False
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)
        self.cmd = self.node.create_publisher(Float64MultiArray, 'phase_voltages', 10)
        self._state_types = (JointState, Float64MultiArray)
        self.listening = False

    def listen_to_state(self) -> None:
        """Subscribe joint_states and actuator_voltages (received and decoded here)."""
        if not self.listening:
            js, arr = self._state_types
            self.node.create_subscription(js, 'joint_states', self._on_js, 100)
            self.node.create_subscription(arr, 'actuator_voltages', self._on_v, 100)
            self.listening = True

    def _on_diag(self, m):
        for st in m.status:
            if st.name.startswith('/sim_node:'):     # the fully qualified name
                values = {kv.key: kv.value for kv in st.values}
                values['received_wall_s'] = time.monotonic()
                self.diag.append(values)

    def _on_js(self, m):
        if self.want_js:
            self.js_wall.append(time.perf_counter())

    def _on_v(self, m):
        if self.want_volts:
            self.volts.append((time.perf_counter(), np.asarray(m.data)))

    def spin_for(self, seconds: float, until=None) -> bool:
        """Spin for up to ``seconds``; return True as soon as ``until()`` holds."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.005)
            if until is not None and until():
                return True
        return False


def bench_free_running(probe, seconds: float) -> dict:
    """Return the free-running factor: simulated over wall time between two diagnostics.

    (Measured from the sim's ``sim_time_s`` at the probe's receive times, from the first
    diagnostics after the sim ticks, not as a mean of its per-second windows.)
    """
    sim = start('sim_node', '-p', 'real_time_factor:=0.0')
    try:
        if not probe.spin_for(60.0, lambda: any(float(d['publish_rate_hz']) > 0
                                                for d in probe.diag)):
            raise RuntimeError('no diagnostics of a ticking sim_node')
        probe.diag.clear()
        probe.spin_for(seconds)
        if len(probe.diag) < 2:
            raise RuntimeError('fewer than two diagnostics while free running')
        first, last = probe.diag[0], probe.diag[-1]
        wall = last['received_wall_s'] - first['received_wall_s']
        rtf = (float(last['sim_time_s']) - float(first['sim_time_s'])) / wall
        windows = [float(d['real_time_factor_achieved']) for d in probe.diag[1:]]
        return {'rtf': rtf, 'rtf_min': float(np.min(windows)),
                'physics_steps_per_wall_s': float(np.mean(
                    [float(d['physics_rate_hz']) for d in probe.diag[1:]])),
                'publish_ticks_per_wall_s': float(np.mean(
                    [float(d['publish_rate_hz']) for d in probe.diag[1:]]))}
    finally:
        stop([sim])


def free_port() -> int:
    import socket
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return int(s.getsockname()[1])


def live_client(port: int, seconds: float) -> int:
    """Subscribe to every channel of a live view for ``seconds``; print counts (JSON)."""
    import json

    from websockets.sync.client import connect
    deadline = time.monotonic() + 120.0
    while True:
        try:
            ws = connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1'],
                         max_size=None).__enter__()
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)
    channels = {}
    while '/scene' not in channels:
        msg = json.loads(ws.recv())
        if msg['op'] == 'advertise':
            channels.update({c['id']: c['topic'] for c in msg['channels']})
            channels.update({c['topic']: c['id'] for c in msg['channels']})
    subs = [{'id': i, 'channelId': channels[t]}
            for i, t in enumerate(sorted(t for t in channels if isinstance(t, str)))]
    ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
    counts, nbytes = {}, 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            frame = ws.recv(timeout=0.5)
        except TimeoutError:
            continue
        if isinstance(frame, bytes):
            sub = int.from_bytes(frame[1:5], 'little')
            counts[sub] = counts.get(sub, 0) + 1
            nbytes += len(frame)
    topics = {s['id']: channels[s['channelId']] for s in subs}
    print(json.dumps({'counts': {topics[k]: v for k, v in counts.items()},
                      'bytes': nbytes, 'seconds': seconds}), flush=True)
    ws.close()
    return 0


def bench_real_time(probe, seconds: float, live: bool = False,
                    live_rate: float | None = None) -> dict:
    port = free_port()
    rate = ('-p', f'live_rate:={live_rate}') if live_rate else ()
    sim = start('sim_node', *(('-p', 'live:=true', '-p', f'live_port:={port}', *rate)
                              if live else ()))
    drv = start('driver_node')
    client = (subprocess.Popen([sys.executable, __file__, '--live-client', str(port),
                                str(seconds + 6.0)], stdout=subprocess.PIPE, text=True)
              if live else None)
    try:
        probe.diag.clear()   # warm up: the driver's commands arrive, markers are built
        if not probe.spin_for(60.0, lambda: len(probe.diag) >= 2 and int(
                probe.diag[-1]['commands_received']) > 200):
            raise RuntimeError('no commands reached sim_node')
        probe.spin_for(2.0)
        probe.js_wall.clear()
        probe.want_js = True
        c0, w0 = cpu_s(sim.pid), time.monotonic()
        probe.spin_for(seconds)
        c1, w1 = cpu_s(sim.pid), time.monotonic()
        probe.want_js = False
        dt = np.diff(probe.js_wall) * 1e3
        jitter = np.abs(dt - 10.0)
        last = probe.diag[-1]
        seen = {}
        if client is not None:
            import json
            out, _ = client.communicate(timeout=120)
            got = json.loads(out.strip().splitlines()[-1])
            seen = {t: n / got['seconds'] for t, n in got['counts'].items()}
            seen['kbytes_per_s'] = got['bytes'] / got['seconds'] / 1e3
        return {'cpu_percent_one_core': 100.0 * (c1 - c0) / (w1 - w0), 'live_rates': seen,
                'period_ms_mean': float(dt.mean()),
                'jitter_ms_p50': float(np.percentile(jitter, 50)),
                'jitter_ms_p99': float(np.percentile(jitter, 99)),
                'jitter_ms_max': float(jitter.max()), 'samples': int(dt.size),
                'late_ticks': int(last['late_ticks']), 'overruns': int(last['overruns'])}
    finally:
        stop([drv, sim])


def bench_latency(probe, n: int) -> dict:
    from std_msgs.msg import Float64MultiArray

    sim = start('sim_node', '-p', 'visualization_rate:=0.0')
    try:
        if not probe.spin_for(60.0, lambda: probe.cmd.get_subscription_count() > 0
                              and len(probe.diag) >= 1):
            raise RuntimeError('sim_node did not come up')
        probe.want_volts = True
        lat = []
        rng = np.random.default_rng(0)
        for k in range(n):
            probe.spin_for(rng.uniform(0.0, 0.02))          # random phase to the tick
            u = 0.001 * (k + 1)
            probe.volts.clear()
            t0 = time.perf_counter()
            probe.cmd.publish(Float64MultiArray(data=[u, -u, -u, u]))
            if probe.spin_for(1.0, lambda u=u: probe.volts
                              and abs(probe.volts[-1][1][0] - u) < 1e-12):
                lat.append((probe.volts[-1][0] - t0) * 1e3)
        lat = np.array(lat)
        return {'round_trips': int(lat.size), 'latency_ms_p50': float(np.median(lat)),
                'latency_ms_p99': float(np.percentile(lat, 99)),
                'latency_ms_max': float(lat.max())}
    finally:
        stop([sim])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seconds', type=float, default=10.0, help='measurement window each')
    ap.add_argument('--round-trips', type=int, default=200)
    ap.add_argument('--live-only', action='store_true',
                    help='only the live view off / on runs (no free running, no latency)')
    ap.add_argument('--free-only', action='store_true', help='only the free running run')
    ap.add_argument('--live-rates', default='',
                    help='comma-separated live_rate values (Hz) to run the view at, each '
                    'after an off run (default: the node\'s own, twice)')
    ap.add_argument('--live-client', nargs=2, type=float, metavar=('PORT', 'S'),
                    help=argparse.SUPPRESS)     # (the live view's client process)
    args = ap.parse_args()
    if args.live_client:
        return live_client(int(args.live_client[0]), args.live_client[1])
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        probe = Probe(ctx)
        if not args.live_only:
            for reader in (False, True):
                if reader:
                    probe.listen_to_state()
                free = bench_free_running(probe, args.seconds)
                who = ('this probe reading joint_states and actuator_voltages in Python'
                       if reader else 'no reader of the state topics, /diagnostics read')
                print(f'free running (real_time_factor 0, all publishers, markers 10 Hz; '
                      f'{who}): {free["rtf"]:.1f}x real time (its 1 s windows from '
                      f'{free["rtf_min"]:.1f}x), {free["physics_steps_per_wall_s"]:.0f} physics '
                      'steps/s, '
                      f'{free["publish_ticks_per_wall_s"]:.0f} publish ticks/s'
                      + ('' if reader else '  [goal >= 30x]'))
            if args.free_only:
                return 0
        probe.listen_to_state()
        view_rates = [float(r) for r in args.live_rates.split(',') if r] or [None, None]
        for live, rate in [(x, r) for r in view_rates for x in (False, True)]:  # (interleaved:
            rt = bench_real_time(probe, args.seconds, live=live,       # the load drifts)
                                 live_rate=rate)
            what = (f'live view ON{f" at {rate:g} Hz" if rate else ""}, a client on '
                    'every channel' if live else 'live view off')
            print(f'real time (with driver_node, {what}): sim CPU '
                  f'{rt["cpu_percent_one_core"]:.1f} % of one core [goal <= 15 %]; '
                  f'joint_states period {rt["period_ms_mean"]:.3f} ms, jitter p50 '
                  f'{rt["jitter_ms_p50"]:.3f} ms, p99 {rt["jitter_ms_p99"]:.3f} ms '
                  f'[goal <= 2 ms], max {rt["jitter_ms_max"]:.2f} ms over {rt["samples"]} '
                  f'periods; late ticks {rt["late_ticks"]}, overruns {rt["overruns"]}')
            if live:
                rates = rt['live_rates']
                print('  the client received per second: ' + ', '.join(
                    f'{t} {v:.1f}' for t, v in sorted(rates.items()) if t != 'kbytes_per_s')
                    + f' ({rates.get("kbytes_per_s", 0.0):.0f} kB/s)')
        if args.live_only:
            return 0
        lat = bench_latency(probe, args.round_trips)
        print(f'closed-loop latency command -> sim tick -> state back: p50 '
              f'{lat["latency_ms_p50"]:.2f} ms, p99 {lat["latency_ms_p99"]:.2f} ms, max '
              f'{lat["latency_ms_max"]:.2f} ms over {lat["round_trips"]} round trips '
              f'(100 Hz tick: the command waits for the next tick, <= 10 ms)')
    finally:
        rclpy.try_shutdown(context=ctx)
    return 0


if __name__ == '__main__':
    sys.exit(main())
