"""sim_node's tick schedule (ros/pacing), without DDS."""

import pytest

from ipmc_motor_ros.ros.pacing import Pacer


def test_pacer_catches_up_without_drift():
    p = Pacer(tick_s=0.01, rtf=1.0, max_catchup_s=0.25)
    p.start(100.0)
    total = 0
    t = 100.0
    for k in range(1, 1001):           # 10 s of callbacks, every 10 ms, with a 35 ms stall
        t = 100.0 + 0.01 * k + (0.035 if k == 500 else 0.0)
        n = p.due(t)
        p.ran(n)
        total += n
    assert total == 1000               # every tick ran: no drift, the stall caught up
    assert p.late_ticks == 4 and p.overruns == 0   # ticks 501-504 ran late, at 500


def test_pacer_overrun_reanchors_and_counts():
    p = Pacer(tick_s=0.01, rtf=2.0, max_catchup_s=0.1)
    p.start(0.0)
    assert p.timer_period_s == pytest.approx(0.005)
    n = p.due(1.0)                      # one second late: 200 ticks due, 20 allowed
    assert n == 20 and p.overruns == 1
    p.ran(n)
    assert p.due(1.0) == 0
    assert Pacer(0.01, 0.0).due(5.0) == -1
