"""The kicker of the firmware: C (kfw_kicker_step) and its numpy reference (firmware.kicker).

Hand-worked numbers (robot.toml [kicker]; seed Table 1: 3 solenoids, 240 V; Table 4: shoot
velocity 10 m/s): E = C U^2 / 2 = 0.0022 x 240^2 / 2 = 63.36 J = 63 360 000 uJ; the charger's
63.36 J / 2.0 s = 31.68 W puts 63 360 uJ into the capacitor every 2 ms, so an empty capacitor is
charged after exactly 1000 control periods. Power 7 of 15 draws (7/15)^2 x 63.36 J = 13.80 J and
the ball leaves at 10 x 7/15 = 4.667 m/s.
"""

from __future__ import annotations

import numpy as np
import pytest

from firmware.binding import FirmwareFleet
from firmware.kicker import KickerBank
from framework.world.robot import robot_by_name

PARAMS = robot_by_name()
FULL_UJ = 63_360_000
PER_TICK_UJ = 63_360


def _fleet(n: int = 1) -> FirmwareFleet:
    fleet = FirmwareFleet(PARAMS, n)
    fleet.set_commands(np.zeros(n), np.zeros(n), np.zeros(n), 0.0)  # out of fail-safe
    fleet.step(np.zeros((n, 4)), np.zeros(n), 0.0)
    return fleet


def test_the_stored_energy_and_the_charge_rate_are_the_hand_numbers():
    assert PARAMS.kicker.full_energy_j == pytest.approx(0.5 * 0.0022 * 240.0 ** 2)
    assert PARAMS.kicker.full_energy_j == pytest.approx(63.36)
    bank = KickerBank(PARAMS, 1)
    assert (bank.full_energy_uj, bank.charge_uj_per_tick) == (FULL_UJ, PER_TICK_UJ)
    # The ball's 0.5 x 0.046 kg x (10 m/s)^2 = 2.3 J is 3.6 % of the full capacitor.
    assert 0.5 * 0.046 * 10.0 ** 2 / PARAMS.kicker.full_energy_j == pytest.approx(0.0363, abs=1e-4)


@pytest.mark.parametrize("side", ["c", "numpy"])
def test_an_empty_capacitor_is_charged_after_the_charge_time(side):
    ticks = 0
    if side == "c":
        fleet = FirmwareFleet(PARAMS, 1)
        while not fleet.kickers_charged[0]:
            fleet.kick_step(np.zeros(1, dtype=bool))
            ticks += 1
    else:
        bank = KickerBank(PARAMS, 1)
        while not bank.charged[0]:
            bank.step(np.zeros(1, dtype=bool), np.zeros(1, dtype=bool))
            ticks += 1
    assert ticks * PARAMS.control.control_period_s == pytest.approx(2.0)


@pytest.mark.parametrize("power, speed", [(15, 10.0), (7, 10.0 * 7 / 15), (1, 10.0 / 15)])
def test_a_charged_kick_leaves_at_its_share_of_the_top_speed(power, speed):
    fleet = _fleet()
    fleet.fill_kickers()
    fleet.set_kick(0, 1, power)
    got = fleet.kick_step(np.ones(1, dtype=bool))[0]
    assert got == pytest.approx(speed, rel=1e-6)
    left = FULL_UJ - FULL_UJ * power * power // 225
    assert fleet.kick_energy_uj[0] == min(left + PER_TICK_UJ, FULL_UJ)


def test_a_kick_while_charging_does_nothing():
    """A full-power kick empties the capacitor; the request, repeated every control period with
    the ball at the kicker, fires again only when it is full, 2 s (1000 periods) later."""
    fleet = _fleet()
    fleet.fill_kickers()
    fired = []
    for tick in range(2500):
        fleet.set_kick(0, 1, 15)
        if fleet.kick_step(np.ones(1, dtype=bool))[0] > 0.0:
            fired.append(tick)
        fleet.set_commands(0.0, 0.0, 0.0, (tick + 1) * 0.002)  # stay out of fail-safe
        fleet.step(np.zeros((1, 4)), np.zeros(1), (tick + 1) * 0.002)
    assert fired == [0, 1000, 2000]


def test_no_kick_without_a_request_a_ball_or_a_command():
    fleet = FirmwareFleet(PARAMS, 3)
    fleet.fill_kickers()
    fleet.set_commands(np.zeros(3), np.zeros(3), np.zeros(3), 0.0)
    fleet.step(np.zeros((3, 4)), np.zeros(3), 0.0)
    fleet.set_kick(0, 0, 15)  # kicker off
    fleet.set_kick(1, 1, 0)   # no power
    fleet.set_kick(2, 1, 15)  # armed, but the ball sensor sees nothing
    assert not fleet.kick_step(np.array([True, True, False])).any()
    # In fail-safe (no command for 100 ms) an armed kick does not fire either.
    fleet.step(np.zeros((3, 4)), np.zeros(3), 0.2)
    assert fleet.failsafe.all()
    assert not fleet.kick_step(np.ones(3, dtype=bool)).any()


def test_the_c_kicker_equals_its_numpy_reference():
    """Random requests, ball sensors and fail-safes for 20 robots over 3000 control periods:
    the same kicks in the same periods at the same speeds, and the same stored energy."""
    rng = np.random.default_rng(21)
    n = 20
    fleet, bank = FirmwareFleet(PARAMS, n), KickerBank(PARAMS, n)
    kicks = 0
    for tick in range(3000):
        now = tick * 0.002
        talking = rng.random(n) < 0.9
        robots = np.flatnonzero(talking)
        fleet.set_commands(np.zeros(robots.size), np.zeros(robots.size), np.zeros(robots.size),
                           now, robots=robots)
        fleet.step(np.zeros((n, 4)), np.zeros(n), now)
        for robot in np.flatnonzero(rng.random(n) < 0.05):
            mode, power = int(rng.integers(0, 4)), int(rng.integers(0, 20))
            fleet.set_kick(int(robot), mode, power)
            bank.set_kick(int(robot), mode, power)
        sensed = rng.random(n) < 0.3
        c_speed = fleet.kick_step(sensed)
        np_speed = bank.step(sensed, fleet.failsafe)
        np.testing.assert_array_equal(c_speed, np_speed)
        kicks += int(np.count_nonzero(c_speed))
    np.testing.assert_array_equal(fleet.kick_energy_uj, bank.energy_uj)
    assert kicks > 20  # the comparison saw kicks, not only silence
