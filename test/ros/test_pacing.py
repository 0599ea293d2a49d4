"""sim_node's tick schedule (ros/pacing), without DDS."""

import math

import pytest

from ipmc_motor_ros.ros.pacing import TIMER_PERIOD_RANGE_S, Pacer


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
    # free running polls at the shortest period (a zero-period timer floods the queue)
    assert Pacer(0.01, 0.0).timer_period_s == TIMER_PERIOD_RANGE_S[0]


class FakeClock:
    """A steady clock each tick advances by ``cost_s`` (a tick's wall time)."""

    def __init__(self, t, cost_s):
        self.t, self.cost_s, self.ticks = t, cost_s, 0

    def tick(self):
        self.ticks += 1
        self.t += self.cost_s

    def __call__(self):
        return self.t


@pytest.mark.parametrize('rtf', [1.0, 100.0, 1000.0])
def test_a_callback_ends_within_its_wall_budget_at_any_factor(rtf):
    # ticks of 1 ms wall each: at 1000x a second late is 100,000 ticks due (25,000 within
    # the 0.25 s catch-up); the callback still runs only what fits in TICK_BUDGET_S
    from ipmc_motor_ros.ros.pacing import TICK_BUDGET_S
    p = Pacer(tick_s=0.01, rtf=rtf)
    p.start(0.0)
    clock = FakeClock(1.0, 1e-3)
    ran = p.run(1.0, clock.tick, clock)
    assert ran == clock.ticks                   # about 20 ticks: one past the budget at most
    assert TICK_BUDGET_S <= clock.t - 1.0 + 1e-12 <= TICK_BUDGET_S + 1.001e-3
    assert p.overruns == 2              # the backlog beyond 0.25 s, then the budget
    # the rest was dropped: a period later only that period's ticks are due
    period = p.timer_period_s
    since = clock.t + period - 1.0        # wall time since this callback began
    assert p.due(clock.t + period) <= math.ceil(since * rtf / 0.01)


def test_free_running_ticks_until_the_budget():
    from ipmc_motor_ros.ros.pacing import TICK_BUDGET_S
    p = Pacer(0.01, 0.0)
    clock = FakeClock(5.0, 1e-3)
    ran = p.run(5.0, clock.tick, clock)
    assert ran == clock.ticks
    assert TICK_BUDGET_S <= clock.t - 5.0 + 1e-12 <= TICK_BUDGET_S + 1.001e-3


@pytest.mark.parametrize('rtf', [1e-300, 1e-6, 0.5, 1.0, 5.0, 1000.0])
def test_every_factor_is_a_timer_period_rclpy_can_take(rtf):
    from ipmc_motor_ros.ros.pacing import TIMER_PERIOD_RANGE_S
    period = Pacer(0.01, rtf).timer_period_s
    assert TIMER_PERIOD_RANGE_S[0] <= period <= TIMER_PERIOD_RANGE_S[1]
    assert 0 < int(period * 1e9) < 2 ** 63
    p = Pacer(0.01, rtf)
    p.start(0.0)
    assert p.due(3600.0) >= 0          # an hour later: a count, no overflow
