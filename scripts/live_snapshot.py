"""Draw docs/live_view.png from a real live run, as the shipped layout arranges it.

Starts ``ipmc-motor motor --live`` (the model in real time), connects as a Foxglove
WebSocket client (test/fox_client.py: websockets + protobuf), subscribes to every channel
for ``--seconds``, changes the drive once through a parameter (amplitude 1.0 -> 1.5 V
half-way), and draws what it received: the last 3D scene seen from above (rotor, strips,
contact force arrows) and the layout's four plots. It is not a screenshot of the Foxglove
app (which this offline machine cannot run); it shows the same data the app receives.

Run: ``python scripts/live_snapshot.py [--seconds S] [--out docs/live_view.png]`` with the
test requirements installed (requirements-test.txt).
"""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))


def quat_yaw(q: dict) -> float:
    """Return the yaw of a decoded quaternion (protobuf leaves zero fields out)."""
    return 2.0 * math.atan2(q.get('z', 0.0), q.get('w', 0.0))


def xy(p: dict) -> tuple[float, float]:
    """Return x, y of a decoded point."""
    return p.get('x', 0.0), p.get('y', 0.0)


def main() -> int:
    """Run, receive, draw."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seconds', type=float, default=30.0)
    ap.add_argument('--out', default=str(ROOT / 'docs' / 'live_view.png'))
    args = ap.parse_args()
    import matplotlib
    from fox_client import FoxClient
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    proc = subprocess.Popen([sys.executable, '-m', 'ipmc_motor_ros.cli', 'motor', '--live',
                             '--port', '0', '--period', '6.0'],
                            stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        line = proc.stdout.readline()
        port = int(re.search(r'ws://[\d.]+:(\d+)', line)[1])
        c = FoxClient(f'ws://127.0.0.1:{port}')
        c.pump(lambda: '/scene' in c.channels)
        c.subscribe(*c.channels)
        t0 = time.monotonic()
        c.pump(lambda: time.monotonic() - t0 > args.seconds / 2, timeout_s=args.seconds + 30)
        c.set_parameters({'amplitude': 1.5}, 'amp')
        c.pump(lambda: time.monotonic() - t0 > args.seconds, timeout_s=args.seconds + 30)
        c.close()
    finally:
        proc.terminate()
        proc.wait(30)

    def series(topic: str, field: str) -> tuple[np.ndarray, np.ndarray]:
        msgs = c.received[topic]
        t = np.array([m['header']['stamp']['sec'] + 1e-9 * m['header']['stamp']['nanosec']
                      for m in c.received['/joint_states']][:len(msgs)])
        return t - t[0], np.array([m[field] for m in msgs[:len(t)]])

    fig = plt.figure(figsize=(13, 7.5))
    grid = fig.add_gridspec(4, 2, width_ratios=[1.05, 1.0])
    ax3 = fig.add_subplot(grid[:, 0])
    scene = c.received['/scene'][-1]
    ents = {e['id']: e for e in scene['entities']}
    tri = ents['rotor']['triangles'][0]
    yaw = quat_yaw(tri['pose']['orientation'])
    pts = np.array([xy(p) for p in tri['points']])
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    pts = pts @ rot.T * 1e3
    ax3.add_collection(PolyCollection(pts.reshape(-1, 3, 2), facecolor='#8c919e',
                                      edgecolor='none'))
    for line in ents['strips']['lines']:
        p = np.array([xy(q) for q in line['points']]) * 1e3
        col = line['color']
        ax3.plot(p[:, 0], p[:, 1], lw=3, color=(col.get('r', 0), col.get('g', 0),
                                                col.get('b', 0)))
    for a in ents['contacts'].get('arrows', []):
        x, y = xy(a['pose']['position'])
        ang = quat_yaw(a['pose']['orientation'])
        length = (a['shaft_length'] + a['head_length']) * 1e3
        ax3.annotate('', xy=(x * 1e3 + length * math.cos(ang), y * 1e3 + length * math.sin(ang)),
                     xytext=(x * 1e3, y * 1e3),
                     arrowprops=dict(arrowstyle='-|>', color='red', lw=2))
    ax3.set_aspect('equal')
    ax3.set_xlim(-11, 11)
    ax3.set_ylim(-11, 11)
    ax3.set_xlabel('x [mm] (frame motor)')
    ax3.set_ylabel('y [mm]')
    ax3.set_title('3D panel (/scene, seen from +z): rotor, strips, contact forces')
    plots = [('/joint_states', 'position', 'rotor angle [rad]', False),
             ('/actuator_currents', 'data', 'currents [A]', True),
             ('/actuator_curvatures', 'data', 'curvatures [1/m]', True),
             ('/actuator_states', 'effort', 'contact forces [N]', True)]
    for row, (topic, field, label, per_act) in enumerate(plots):
        ax = fig.add_subplot(grid[row, 1])
        t, v = series(topic, field)
        if per_act:
            for k in range(v.shape[1]):
                ax.plot(t, v[:, k], lw=1, label=f'{k + 1}')
            if row == 1:
                ax.legend(ncol=4, fontsize=7, loc='upper left')
        else:
            ax.plot(t, v[:, 0], color='k', lw=1.2)
        ax.axvline(args.seconds / 2, color='0.6', ls=':', lw=1)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
        if row == 3:
            ax.set_xlabel('time [s] (the dotted line: amplitude set to 1.5 V by a client)')
    fig.suptitle(f'ipmc-motor motor --live: what a Foxglove client received over '
                 f'{args.seconds:g} s ({sum(len(v) for v in c.received.values())} messages)')
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
