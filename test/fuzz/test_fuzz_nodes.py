"""Property-based parameter sets on running nodes (issue 13, item 7).

Random lists of parameter changes, typed and in range or any value at all, are set on a
running sim_node and driver_node: every call answers with a result (a refusal names its
reason in bounded words), no callback raises, and the node still runs afterwards. The
wide version runs in benchmarks/fuzz_wide.py (IPMC_FUZZ_EXAMPLES).
"""

from __future__ import annotations

import math

import pytest
from fuzz_examples import EXAMPLES as FUZZ_EXAMPLES
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip('rclpy')
from rclpy.parameter import Parameter  # noqa: E402

from ipmc_motor_ros.nodes import driver_node, sim_node  # noqa: E402

EXAMPLES = max(10, FUZZ_EXAMPLES // 3)
NODE_FUZZ = settings(max_examples=EXAMPLES, deadline=None,
                     suppress_health_check=[HealthCheck.too_slow,
                                            HealthCheck.function_scoped_fixture])
anything = st.none() | st.booleans() | st.integers(-2**63, 2**63 - 1) | st.floats() | \
    st.text(max_size=80) | st.lists(st.floats(), max_size=6) | \
    st.lists(st.text(max_size=10), max_size=6)


def typed(spec):
    """Values of the spec's own type, mostly in its range (what a careful user sends)."""
    if spec.kind == 'double':
        lo = -1e6 if spec.low is None else spec.low
        hi = 1e6 if spec.high is None else spec.high
        return st.floats(lo, hi) | st.sampled_from([lo, hi])
    if spec.kind == 'integer':
        lo = -10**6 if spec.low is None else int(spec.low)
        hi = 10**6 if spec.high is None else int(spec.high)
        return st.integers(lo, hi)
    if spec.kind == 'bool':
        return st.booleans()
    if spec.kind == 'string':
        return st.sampled_from(spec.choices) if spec.choices else st.text(max_size=40)
    if spec.kind == 'double_array':
        lo = -10.0 if spec.elem_low is None else spec.elem_low
        hi = 10.0 if spec.elem_high is None else spec.elem_high
        return st.lists(st.floats(lo, hi), min_size=max(1, spec.length),
                        max_size=max(1, spec.length))
    return st.lists(st.text(max_size=12), min_size=1, max_size=6)


def changes(mod):
    specs = [s for s in mod.SPECS if not s.read_only and s.name != 'model_config']
    one = st.sampled_from(specs).flatmap(
        lambda s: st.tuples(st.just(s.name), typed(s) | anything))
    return st.lists(one, min_size=1, max_size=4)


def as_parameters(pairs):
    out = []
    for name, value in pairs:
        try:
            out.append(Parameter(name, value=value))
        except (TypeError, ValueError, OverflowError):  # not a ROS parameter value at all
            assume(False)
    return out


@pytest.mark.parametrize('mod', [sim_node, driver_node], ids=['sim_node', 'driver_node'])
def test_random_parameter_sets_answer_and_leave_the_node_running(mod, rclpy_context):
    from rclpy.executors import SingleThreadedExecutor
    cls = mod.SimNode if mod is sim_node else mod.DriverNode
    node = cls(context=rclpy_context,
               cli_args=['--ros-args', '-p', 'visualization_rate:=0.0'] if mod is sim_node
               else None)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    refused = []
    try:
        @NODE_FUZZ
        @given(pairs=changes(mod))
        def check(pairs):
            params = as_parameters(pairs)
            results = node.set_parameters(params)
            assert len(results) == len(params)
            for r in results:
                if not r.successful:
                    assert 0 < len(r.reason) <= 600, r.reason[:200]
                    refused.append(r.reason)
            for _ in range(3):               # a few callbacks under the new values
                ex.spin_once(timeout_sec=0.01)
        check()
        if mod is sim_node:                  # the physics still runs (or says why not)
            t0 = node.sim_time_s
            sim_ok = node.set_parameters([Parameter('real_time_factor', value=1.0),
                                          Parameter('physics_rate', value=1000.0),
                                          Parameter('publish_rate', value=100.0)])
            assert all(r.successful for r in sim_ok), [r.reason for r in sim_ok]
            for _ in range(200):
                ex.spin_once(timeout_sec=0.01)
                if node.sim_time_s > t0 + 0.05 or node._run.stopped:
                    break
            assert node.sim_time_s > t0 or node._run.stopped, 'the physics froze'
            assert math.isfinite(node.sim_time_s)
    finally:
        ex.shutdown()
        node.destroy_node()
    assert refused, 'no example was refused: the strategy tests nothing hostile'
