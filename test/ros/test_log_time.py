"""The recorder's log times under use_sim_time, on receive/clock sequences the test writes."""

from ipmc_motor_ros.ros.log_time import LogTimes


def never():
    raise AssertionError('the node clock is asked only before any /clock')


def test_each_message_takes_the_newest_clock_received_before_it():
    t = LogTimes()
    t.begin()
    for k in range(5):                      # /clock k x 10 ms, received at 1000 + 100 k ns
        t.add_clock(1000 + 100 * k, k * 10_000_000)
    t.sort()
    # joint states received just after clock 0, 1, 2: logged at those clocks
    assert [t.of(1000 + 100 * k + 1, never) for k in range(3)] == [0, 10_000_000, 20_000_000]
    # one received before every clock of a first drain: the first clock of the batch
    assert t.of(999, never) == 0
    t.end()
    assert t.clock_ns == 40_000_000
    # the next drain, no clock yet: the newest known one, never a clock of the past
    t.begin()
    assert t.of(5000, never) == 40_000_000
    t.add_clock(6000, 50_000_000)
    t.sort()
    assert t.of(5500, never) == 40_000_000 and t.of(6001, never) == 50_000_000
    t.end()


def test_two_clock_streams_merge_by_receive_time():
    t = LogTimes()
    t.begin()
    t.add_clock(300, 3)                     # the recorder's own timing subscription
    t.add_clock(100, 1)                     # the recorded /clock, taken after it
    t.add_clock(200, 2)
    t.sort()
    assert [t.of(r, never) for r in (150, 250, 350)] == [1, 2, 3]


def test_before_any_clock_the_node_clock():
    t = LogTimes()
    t.begin()
    assert t.of(10, lambda: 77) == 77 and t.of(10, lambda: -5) == 0
    t.end()
    assert t.clock_ns == -1
