"""Shared helpers of the bag tests: environment, DDS domain, rclpy context, sample messages.

The sample messages are serialized by rosbags (a CDR implementation independent of rclpy).

The fixtures (``ros_env``, ``ament_env``, ``rclpy_context``) are conftest.py's.
Every DDS test runs on the next domain of the pool (``next_domain``; one domain,
``ROS_DOMAIN_ID`` or else 173, unless a span is given) with localhost-only discovery;
subprocesses get the same environment through ``ros_env``.
"""

from __future__ import annotations

import itertools
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DOMAIN = 173

# The tests' domain pool: IPMC_TEST_DOMAIN_BASE .. + IPMC_TEST_DOMAIN_SPAN - 1 (default: the
# run's ROS_DOMAIN_ID, a span of 1). scripts/test.sh gives a span, so that consecutive tests
# use different domains: a node a test left behind (or a killed one's discovery data) never
# meets the next test's namesakes. Under pytest-xdist each worker's pool follows the previous
# one's (worker k: base + k * span; Fast DDS domains go up to 232), ROS_DOMAIN_ID too, for
# every helper that reads it itself.
_BASE = int(os.environ.get('IPMC_TEST_DOMAIN_BASE',
                           os.environ.get('ROS_DOMAIN_ID', str(DEFAULT_DOMAIN))))
_SPAN = max(1, int(os.environ.get('IPMC_TEST_DOMAIN_SPAN', '1')))
_DOMAINS = 233                    # (Fast DDS: ids 0-232)
_WORKER = os.environ.get('PYTEST_XDIST_WORKER', '')
if _WORKER.startswith('gw') and _WORKER[2:].isdigit():
    _BASE = (_BASE + int(_WORKER[2:]) * _SPAN) % _DOMAINS
    os.environ['ROS_DOMAIN_ID'] = str(_BASE)
_NEXT = itertools.count()


def next_domain() -> int:
    """Return the next DDS domain of this run's pool (one per test that asks)."""
    return (_BASE + next(_NEXT) % _SPAN) % _DOMAINS


def base_env() -> dict[str, str]:
    """Return the environment for the package's subprocesses (PyPI ROS wheels need it)."""
    env = dict(os.environ)
    prefix = env.get('AMENT_PREFIX_PATH') or sys.prefix
    env['AMENT_PREFIX_PATH'] = prefix
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('ROS_DOMAIN_ID', str(DEFAULT_DOMAIN))
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO), env.get('PYTHONPATH')) if p)
    env['MPLBACKEND'] = 'Agg'
    env['PYTHONUNBUFFERED'] = '1'
    return env


def wait_until(predicate, timeout: float, spin=None, step: float = 0.02) -> bool:
    """Call ``spin(step)`` (or sleep) until ``predicate()`` or ``timeout`` s; return it."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        if spin is not None:
            spin(step)
        else:
            time.sleep(step)
    return bool(predicate())


def run_cli(*args: str, env: dict[str, str] | None = None, timeout: float = 120.0):
    """Run ``python -m ipmc_motor_ros.cli ARGS`` and return the CompletedProcess."""
    return subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.cli', *args],
                          capture_output=True, text=True, env=env or base_env(),
                          timeout=timeout, cwd=REPO)


def doctor_errors(mcap_file: Path) -> list[str]:
    """Return the error/warning findings of ``pymcap-cli doctor`` for ``mcap_file``."""
    import json
    import shutil

    exe = shutil.which('pymcap-cli') or str(Path(sys.executable).with_name('pymcap-cli'))
    if not Path(exe).exists():
        pytest.skip('pymcap-cli is not installed (pip install pymcap-cli)')
    proc = subprocess.run([exe, 'doctor', '--format', 'jsonl', str(mcap_file)],
                          capture_output=True, text=True, timeout=120)
    found = []
    summary = None
    for line in proc.stdout.splitlines():
        line = line.strip()
        if not line.startswith('{'):
            continue
        item = json.loads(line)
        if item.get('type') == 'finding' and item.get('severity') in ('error', 'warning'):
            found.append(f"{item['severity']} {item['code']}: {item['message']}")
        if item.get('type') == 'summary':
            summary = item
    assert summary is not None, f'doctor printed no summary: {proc.stdout} {proc.stderr}'
    if summary.get('errors') or summary.get('warnings'):
        found.append(f'summary: {summary}')
    return found


# -- synthetic messages ----------------------------------------------------------------

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
T = TYPESTORE.types
JS = 'sensor_msgs/msg/JointState'
FA = 'std_msgs/msg/Float64MultiArray'
CLOCK = 'rosgraph_msgs/msg/Clock'
DIAG = 'diagnostic_msgs/msg/DiagnosticArray'
T0 = 1_700_000_000_000_000_000


def stamp(ns: int):
    return T['builtin_interfaces/msg/Time'](sec=ns // 10**9, nanosec=ns % 10**9)


def header(ns: int):
    return T['std_msgs/msg/Header'](stamp=stamp(ns), frame_id='')


def joint_state(ns: int, names, pos, vel, eff):
    return T[JS](header=header(ns), name=list(names), position=np.array(pos, float),
                 velocity=np.array(vel, float), effort=np.array(eff, float))


def multi_array(values):
    dim = T['std_msgs/msg/MultiArrayDimension'](label='actuator', size=len(values),
                                                 stride=len(values))
    layout = T['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0)
    return T[FA](layout=layout, data=np.array(values, float))


def clock(ns: int):
    return T[CLOCK](clock=stamp(ns))


def diagnostics(ns: int, level: int, text: str):
    kv = T['diagnostic_msgs/msg/KeyValue'](key='k', value=text)
    status = T['diagnostic_msgs/msg/DiagnosticStatus'](level=level, name='sim',
                                                        message=text, hardware_id='',
                                                        values=[kv])
    return T[DIAG](header=header(ns), status=[status])


def cdr(msg, msgtype: str) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(msg, msgtype))


def motor_run(writer, *, seconds: float = 2.0, rate: float = 100.0, volts: float = 2.0,
              amps: float = 0.5, steps: int = 3, n: int = 4, ns_prefix: str = ''):
    """Write a synthetic sim run: constant V and I, rotor angle ramp of ``steps`` quarter turns.

    Returns the number of ticks written. Stamps are sim time from 0; log times are T0 + wall.
    """
    names = [f'ipmc_{k + 1}' for k in range(n)]
    topics = {k: writer.add_topic(f'{ns_prefix}/{k}', t) for k, t in (
        ('joint_states', JS), ('actuator_states', JS), ('actuator_voltages', FA),
        ('actuator_currents', FA), ('actuator_curvatures', FA))}
    ticks = int(round(seconds * rate)) + 1
    for i in range(ticks):
        sim = int(i * 1e9 / rate)
        wall = T0 + 3 * sim  # recorded at real-time factor 1/3: log time != sim time
        angle = steps * (math.pi / 2) * i / (ticks - 1)
        msgs = [
            ('joint_states', cdr(joint_state(sim, ['rotor_joint'], [angle], [0.1], [0.0]), JS)),
            ('actuator_states', cdr(joint_state(sim, names, [1e-3] * n, [0.0] * n,
                                                [0.01 * (k + 1) for k in range(n)]), JS)),
            ('actuator_voltages', cdr(multi_array([volts] * n), FA)),
            ('actuator_currents', cdr(multi_array([amps] * n), FA)),
            ('actuator_curvatures', cdr(multi_array([0.5 * (k + 1) for k in range(n)]), FA)),
        ]
        for j, (key, data) in enumerate(msgs):
            writer.write(topics[key], data, wall + 1000 * j + 500, wall + 1000 * j)
    return ticks


def complete_chunk_messages(path) -> int:
    """Count messages in the complete, CRC-valid chunks of a (truncated) file, with mcap."""
    from mcap.exceptions import McapError
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    count = 0
    with open(path, 'rb') as f:
        try:
            for record in StreamReader(f, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    try:
                        count += sum(isinstance(r, Message)
                                     for r in breakup_chunk(record, validate_crc=True))
                    except Exception:  # noqa: BLE001 - a damaged chunk counts nothing
                        pass
        except (McapError, EOFError, ValueError):
            pass
    return count
