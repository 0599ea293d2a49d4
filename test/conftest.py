"""Shared fixtures: the tests' ROS environment (domain id, localhost discovery), a Context.

Domain ids: each test that asks for ``ros_env`` gets the next id of the pool
``IPMC_TEST_DOMAIN_BASE`` .. ``IPMC_TEST_DOMAIN_BASE + IPMC_TEST_DOMAIN_SPAN - 1``
(``ros_fixtures.next_domain``; default: the run's ``ROS_DOMAIN_ID``, else 173, and a span
of 1), so that concurrent runs stay apart when each is given its own base, and consecutive
tests of one run use distinct domains when a span is given (scripts/test.sh gives 30).
Under pytest-xdist each worker's pool follows the previous one's (worker k: base + k *
span). Discovery is always localhost-only.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

#: The test tree's root: its shared helpers (geometry_check, node_harness, ros_fixtures)
#: are imported by name from every folder.
TEST_DIR = Path(__file__).resolve().parent
if str(TEST_DIR) not in sys.path:
    sys.path.insert(0, str(TEST_DIR))

from ros_fixtures import base_env, next_domain  # noqa: E402  (the one domain pool)

#: Markers by folder: what the folder's tests need (the fast lane is `-m "not slow and not
#: ros"`, the ROS-free packages' tests).
FOLDER_MARKERS = {'nodes': ('ros',), 'integration': ('ros', 'slow'),
                  'fuzz': ('slow',)}   # (the fuzzers: 45 s of the fast lane's 100 s)



def pytest_ignore_collect(collection_path, config):
    """Do not collect a folder whose every test the ``-m`` expression deselects.

    Its modules are then never imported: the fast lane (``-m "not slow and not ros"``)
    skips test/nodes, test/integration and test/fuzz, and with them rclpy's nodes and
    hypothesis, in each worker's collection. Judged with pytest's own ``-m`` parser for
    the folder's markers plus any of the others a test may add.
    """
    expr = config.getoption('markexpr', '') or ''
    path = Path(collection_path)
    if not expr or not path.is_dir() or path.parent.resolve() != TEST_DIR:
        return None
    own = set(FOLDER_MARKERS.get(path.name, ()))
    if not own:
        return None
    try:
        from _pytest.mark.expression import Expression
        compiled = Expression.compile(expr)
    except Exception:  # noqa: BLE001  (another pytest: collect, and let -m decide)
        return None
    import itertools
    others = sorted({'slow', 'ros'} - own)
    for k in range(len(others) + 1):
        for extra in itertools.combinations(others, k):
            names = own | set(extra)
            if compiled.evaluate(lambda name, /, names=names, **kw: name in names):
                return None                  # some test there may be selected
    return True


def pytest_collection_modifyitems(config, items):
    """Mark every test of a folder with the folder's markers."""
    for item in items:
        rel = Path(str(item.fspath)).resolve().relative_to(TEST_DIR)
        for name in FOLDER_MARKERS.get(rel.parts[0], ()) if len(rel.parts) > 1 else ():
            item.add_marker(getattr(pytest.mark, name))

@pytest.fixture
def ros_env(monkeypatch) -> dict[str, str]:
    """Return the environment of this test's ROS processes, applied to this one too.

    The pool's next domain, localhost-only discovery, the venv as AMENT_PREFIX_PATH (the
    PyPI ROS wheels need it), the source tree first on PYTHONPATH.
    """
    env = base_env()
    env['ROS_DOMAIN_ID'] = str(next_domain())
    for key in ('AMENT_PREFIX_PATH', 'RMW_IMPLEMENTATION', 'ROS_AUTOMATIC_DISCOVERY_RANGE',
                'ROS_DOMAIN_ID'):
        monkeypatch.setenv(key, env[key])
    import ipmc_motor_ros.bag.msgdefs as msgdefs
    monkeypatch.setattr(msgdefs, '_DEFAULT', None)
    return env


@pytest.fixture
def ament_env(monkeypatch) -> dict[str, str]:
    """Point AMENT_PREFIX_PATH at the venv (where the .msg files are) for in-process tests."""
    env = base_env()
    monkeypatch.setenv('AMENT_PREFIX_PATH', env['AMENT_PREFIX_PATH'])
    import ipmc_motor_ros.bag.msgdefs as msgdefs
    monkeypatch.setattr(msgdefs, '_DEFAULT', None)
    return env


@pytest.fixture
def rclpy_context(ros_env: dict[str, str]):
    """Yield an initialised rclpy Context on this test's domain; shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)
