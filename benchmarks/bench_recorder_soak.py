"""Recorder soak: zero dropped messages from the running motor suite, and the highest rate.

Runs the main job's pipeline (sim_node + driver_node + recorder_node,
``ipmc_motor_ros.cli.demo_run``) at a real-time factor for a simulated duration, then counts
drops in the bag from the DDS publication sequence numbers the recorder stores with every
message: on a topic with one publisher, a gap in the sequence is a message the recorder
lost. /diagnostics has two publishers (sim and driver) and is checked by count only.

Usage:
  python benchmarks/bench_recorder_soak.py --rtf 1 --duration 600      # 10 min, real time
  python benchmarks/bench_recorder_soak.py --sweep 5,10,20,40 --duration 60
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections import defaultdict

from ipmc_motor_ros.bag.reader import BagReader
from ipmc_motor_ros.cli.demo_run import run_demo

SINGLE_PUBLISHER = ('/joint_states', '/actuator_currents', '/actuator_curvatures',
                    '/actuator_voltages', '/actuator_states', '/encoder', '/clock',
                    '/phase_voltages', '/visualization')


def drops(bag_dir) -> tuple[dict[str, int], dict[str, int]]:
    """Return (messages per topic, sequence gaps per single-publisher topic)."""
    seqs: dict[str, list[int]] = defaultdict(list)
    with BagReader(bag_dir) as bag:
        for m in bag.messages():
            seqs[m.topic].append(m.sequence)
    counts = {t: len(s) for t, s in seqs.items()}
    gaps = {}
    for t in SINGLE_PUBLISHER:
        s = sorted(set(seqs.get(t, [])))
        gaps[t] = (s[-1] - s[0] + 1 - len(s)) if s else 0
    return counts, gaps


def soak(rtf: float, duration: float, runs_dir: str) -> tuple[int, int, float]:
    t0 = time.monotonic()
    bag = run_demo(duration, rtf, runs_dir, out=lambda *_: None)
    wall = time.monotonic() - t0
    counts, gaps = drops(bag)
    total, lost = sum(counts.values()), sum(gaps.values())
    rate = total / max(duration / rtf, 1e-9)
    print(f'rtf {rtf:6.1f}  sim {duration:6.1f} s  wall {wall:6.1f} s  messages {total:8d}  '
          f'(~{rate:7.0f}/s wall)  dropped {lost}  ' + ', '.join(
              f'{t} {g}' for t, g in gaps.items() if g))
    return total, lost, rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--rtf', type=float, default=1.0)
    ap.add_argument('--duration', type=float, default=60.0, help='simulated seconds')
    ap.add_argument('--sweep', default='', help='comma-separated real-time factors')
    args = ap.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    with tempfile.TemporaryDirectory() as tmp:
        if not args.sweep:
            soak(args.rtf, args.duration, tmp)
            return
        best = None
        for rtf in [float(x) for x in args.sweep.split(',')]:
            _, lost, _ = soak(rtf, args.duration, tmp)
            if lost == 0:
                best = rtf
        print(f'highest real-time factor with zero drops: {best}')


if __name__ == '__main__':
    main()
