"""Shared fixtures: the tests' ROS environment (domain id, localhost discovery), a Context.

Domain ids: each test that asks for ``ros_env`` gets the next id of the pool
``IPMC_TEST_DOMAIN_BASE`` .. ``IPMC_TEST_DOMAIN_BASE + IPMC_TEST_DOMAIN_SPAN - 1``
(default: the run's ``ROS_DOMAIN_ID``, or 0, and a span of 1), so that concurrent runs
stay apart when each is given its own base, and tests in one run use distinct domains
when a span is given. Under pytest-xdist each worker's pool follows the previous one's
(worker k: base + k * span). Discovery is always localhost-only.
"""

from __future__ import annotations

import itertools
import os
import sys
from pathlib import Path

import pytest

#: The test tree's root: its shared helpers (geometry_check, node_harness, ros_fixtures)
#: are imported by name from every folder.
TEST_DIR = Path(__file__).resolve().parent
if str(TEST_DIR) not in sys.path:
    sys.path.insert(0, str(TEST_DIR))

#: Markers by folder: what the folder's tests need (the fast lane is `-m "not slow and not
#: ros"`, the ROS-free packages' tests).
FOLDER_MARKERS = {'nodes': ('ros',), 'integration': ('ros', 'slow')}

# The fuzz properties draw the same examples on every run of the suite (a clean clone's CI
# run is then the run seen here, not a new draw); benchmarks/fuzz_wide.py sets
# IPMC_FUZZ_RANDOM=1 for its wide, random search.
if os.environ.get('IPMC_FUZZ_RANDOM') != '1':
    from hypothesis import settings as _settings
    _settings.register_profile('suite', derandomize=True, database=None)
    _settings.load_profile('suite')


def pytest_collection_modifyitems(config, items):
    """Mark every test of a folder with the folder's markers."""
    for item in items:
        rel = Path(str(item.fspath)).resolve().relative_to(TEST_DIR)
        for name in FOLDER_MARKERS.get(rel.parts[0], ()) if len(rel.parts) > 1 else ():
            item.add_marker(getattr(pytest.mark, name))

_BASE = int(os.environ.get('IPMC_TEST_DOMAIN_BASE', os.environ.get('ROS_DOMAIN_ID', '0')))
_SPAN = max(1, int(os.environ.get('IPMC_TEST_DOMAIN_SPAN', '1')))
# pytest-xdist: each worker (gw0, gw1, ...) a pool of its own, the next one up, so that
# one worker's nodes (of the same names) never meet another's; the environment too, for
# every helper that reads ROS_DOMAIN_ID itself. (Fast DDS domains go up to 232.)
_WORKER = os.environ.get('PYTEST_XDIST_WORKER', '')
if _WORKER.startswith('gw') and _WORKER[2:].isdigit():
    _BASE = (_BASE + int(_WORKER[2:]) * _SPAN) % 233
    os.environ['ROS_DOMAIN_ID'] = str(_BASE)
_NEXT = itertools.count()


@pytest.fixture
def ros_env() -> dict[str, str]:
    """Return an environment for ROS processes of this test: the pool's domain, localhost."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(_BASE + next(_NEXT) % _SPAN)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env.setdefault('AMENT_PREFIX_PATH', sys.prefix)   # the PyPI ROS wheels need it
    env['PYTHONUNBUFFERED'] = '1'
    return env


@pytest.fixture
def rclpy_context(ros_env: dict[str, str]):
    """Yield an initialised rclpy Context on this test's domain; shut down afterwards."""
    os.environ.setdefault('AMENT_PREFIX_PATH', ros_env['AMENT_PREFIX_PATH'])
    os.environ.setdefault('RMW_IMPLEMENTATION', ros_env['RMW_IMPLEMENTATION'])
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)
