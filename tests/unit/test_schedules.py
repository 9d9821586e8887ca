from dataclasses import dataclass

import pytest

from wavebed.schedules import AnyOf, IterationInterval, TimeInterval


@dataclass
class Clock:
    iteration: int = 0
    dt: float = 1e-5

    @property
    def time(self):
        return self.iteration * self.dt


def actuations(schedule, steps, dt=1e-5):
    clock = Clock(dt=dt)
    schedule.initialize(clock)
    fired = []
    while clock.iteration <= steps:
        if schedule(clock):
            fired.append(clock.iteration)
        clock.iteration += schedule.steps_until(clock) or 1
    return fired


def test_time_interval_fires_on_every_multiple_including_zero():
    assert actuations(TimeInterval(0.05), 20000) == [0, 5000, 10000, 15000, 20000]


def test_time_interval_with_an_interval_that_is_no_multiple_of_dt():
    # fires on the first step at or after each multiple: 3.33 -> 4, 6.67 -> 7, 10, ...
    fired = actuations(TimeInterval(1e-4), 20, dt=3e-5)
    assert fired == [0, 4, 7, 10, 14, 17, 20]


def test_iteration_interval_and_any_of():
    assert actuations(IterationInterval(3), 10) == [0, 3, 6, 9]
    assert actuations(AnyOf(IterationInterval(4), IterationInterval(6)), 12) == [0, 4, 6, 8, 12]


def test_time_interval_after_a_restart_does_not_repeat_the_restart_time():
    schedule = TimeInterval(0.05)
    clock = Clock(iteration=5000)
    schedule.initialize(clock)
    assert not schedule(clock)
    assert schedule.steps_until(clock) == 5000


def test_bad_intervals_are_refused():
    with pytest.raises(ValueError):
        TimeInterval(0.0)
    with pytest.raises(ValueError):
        IterationInterval(0)
