"""A robot spun by a collision: the firmware's yaw control stops the spin (issue 21).

Why robots spun at 12-24 rad/s after contacts: the rotating-frame terms of Eqs. 9-10,
M (-Vy Omega, Vx Omega), were served first, as feedforward, with the gyro's Omega. A robot
driving at 1 m/s and spun at 10 rad/s then asked 2.2 x 1 x 10 = 22 N of its wheels for them, more
than the 4 x 3.78 N they can push, and nothing was left for the angular acceleration of Eq. 8: the
spin decayed only through the floor's damping. Now only the rotation the command explains is
feedforward (sim.control.feedforward_omega) and the angular acceleration comes before the linear
force.

What the law itself predicts for the decay: Eq. 8 asks alpha = kP_theta (Omega_c - Omega); with
80 1/s and a 10 rad/s error that is 800 rad/s^2, far beyond what the wheels give, so the
decay is first traction-limited: at most 4 wheels x 3.776 N x 0.080 m = 1.208 N m, of which the
gear delivers 90 %, over I = 0.0087 kg m^2: alpha_max = 125 rad/s^2 (without the gear loss the law
assumes 138.9). Below Omega_sat = alpha_max / kP = 1.56 rad/s the loop is linear and the error
falls with the loop's fast time constant, about 1 / kP = 12.5 ms. So from a peak Omega_0 the spin
is below 1 rad/s after (Omega_0 - Omega_sat) / alpha_max + ln(Omega_sat / 1) / kP.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from framework.world.state import RobotCommand, Team
from sim.simulator import SimConfig, Simulator

FRAME_S = 1.0 / 60.0
ALPHA_LAW = 4 * 0.7 * 2.2 * 9.80665 / 4 * 0.080 / 0.0087  # rad/s^2, the traction-limited torque
ALPHA_GEAR = 0.9 * ALPHA_LAW                               # what the 90 % gear delivers
KP_THETA = 80.0


def _predicted_decay_s(peak: float, alpha: float, end: float = 1.0) -> float:
    saturated = alpha / KP_THETA
    return (peak - saturated) / alpha + math.log(saturated / end) / KP_THETA


def _collision(controller: str, ram_mps: float = 5.0, offset_m: float = 0.12):
    """Blue 0 drives straight at 1 m/s; yellow 0 rams it from the side, off its centre, and is
    then left alone. Returns (times, |Omega| of blue 0) at every frame."""
    sim = Simulator(SimConfig(referee=None, controller=controller), seed=5)
    for team in (Team.BLUE, Team.YELLOW):
        for i in range(sim.n_per_team):
            sim.place_robot(team, i, -2.5 + 0.4 * i, 2.0 if team is Team.BLUE else -2.0)
    ahead = RobotCommand(speed_mps=1.0, direction_rad=0.0, omega_radps=0.0)
    ram = RobotCommand(speed_mps=ram_mps, direction_rad=0.0, omega_radps=0.0)
    sim.place_robot(Team.BLUE, 0, -1.0, 0.0, heading_rad=0.0, vx_mps=1.0)
    sim.place_robot(Team.YELLOW, 0, -0.9 + offset_m, -0.2 - ram_mps * 0.1 + 0.2,
                    heading_rad=math.pi / 2, vy_mps=ram_mps)
    times, spin = [], []
    for frame in range(40):
        sim.command_robot(Team.BLUE, 0, ahead)
        if frame < 4:
            sim.command_robot(Team.YELLOW, 0, ram)
        sim.step()
        times.append(sim.time_s)
        spin.append(abs(sim.world().robot(Team.BLUE, 0).omega_radps))
    return np.array(times), np.array(spin)


@pytest.mark.parametrize("controller", ["firmware", "numpy"])
def test_spin_after_a_collision_decays_as_the_yaw_law_predicts(controller):
    times, spin = _collision(controller)
    peak = int(np.argmax(spin))
    assert spin[peak] > 8.0, "the collision should spin the robot hard"
    below = np.flatnonzero(spin[peak:] < 1.0)
    assert below.size, "the spin never fell below 1 rad/s"
    measured = times[peak + below[0]] - times[peak]
    fastest = _predicted_decay_s(spin[peak], ALPHA_LAW)
    expected = _predicted_decay_s(spin[peak], ALPHA_GEAR)
    # Measured at frame resolution (16.7 ms): not faster than the wheels' traction allows, and
    # within 40 % (plus a frame) of the law's own prediction. Before the fix the spin of this
    # collision stayed above 4 rad/s for more than 0.5 s.
    assert fastest - FRAME_S <= measured <= 1.4 * expected + FRAME_S, (
        f"peak {spin[peak]:.1f} rad/s fell below 1 rad/s in {measured * 1000:.0f} ms; the law "
        f"predicts {expected * 1000:.0f} ms (at least {fastest * 1000:.0f} ms)")
