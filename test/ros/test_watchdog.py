"""The command watchdog's logic, without DDS (sim_node applies it every tick)."""

from ipmc_motor_ros.ros.watchdog import NO_COMMAND, OFF, OK, TIMED_OUT, CommandWatchdog


def test_stale_needs_both_clocks_and_trips_once():
    w = CommandWatchdog(0.5)
    assert w.check(0.0, 0.0) == (False, False) and w.state == NO_COMMAND
    w.command(1.0, 10.0)
    assert w.check(1.4, 10.4) == (True, False) and w.state == OK
    # the wall clock past the timeout but not the simulation (a slow sim): still fresh
    assert w.check(2.0, 10.3) == (True, False)
    # the simulation past it but not the wall clock (a fast sim): still fresh
    assert w.check(1.3, 20.0) == (True, False)
    # both: stale, tripped once, with the command's age at that moment
    assert w.check(1.6, 10.6) == (False, True) and w.state == TIMED_OUT
    assert w.trips == 1 and abs(w.trip_age_s - 0.6) < 1e-12
    assert w.check(3.0, 12.0) == (False, False) and w.trips == 1
    # a new command revives it; the next staleness is a second trip
    w.command(3.1, 12.1)
    assert w.check(3.2, 12.2) == (True, False) and w.state == OK
    assert w.check(4.0, 13.0) == (False, True) and w.trips == 2
    assert abs(w.age_s(4.0) - 0.9) < 1e-12


def test_off_applies_everything():
    w = CommandWatchdog(0.0)
    assert w.state == OFF and w.age_s(5.0) == -1.0
    assert w.check(100.0, 100.0) == (True, False) and w.state == OFF
    w.set_timeout(0.5)
    assert w.check(100.0, 100.0) == (False, False) and w.state == NO_COMMAND
