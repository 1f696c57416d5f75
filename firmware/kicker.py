"""The kicker of the robot firmware: a capacitor, a constant-power charger and 3 solenoids.

The readable reference of the C firmware's kicker task (``kfw_kicker_step`` in
``firmware/src/kfw_control.c``), vectorised over robots; the two count the capacitor's energy in
the same whole microjoules, so they fire in the same control periods (``tests/firmware``).

The seed gives the kicking device as "3 solenoids, 240 [V]" (Table 1) and the shoot velocity
10 m/s (Table 4); the capacitor and the charger are assumptions (``robot.toml`` says which and
why):

* stored energy ``E = C U^2 / 2`` = 0.0022 F x (240 V)^2 / 2 = 63.36 J when charged;
* the charger adds a constant power ``P = E_full / t_charge`` = 63.36 J / 2.0 s = 31.68 W, i.e.
  63 360 uJ per 2 ms control period, up to full;
* "charged" means full; a kick requested while the capacitor is charging does nothing;
* a kick of power k (1..15) draws ``(k / 15)^2 E_full`` and the ball leaves at
  ``v_top sqrt(E_drawn / E_full)``: the solenoids give the ball a fixed fraction of the energy
  drawn (0.046 kg x (10 m/s)^2 / 2 / 63.36 J = 3.6 %), so a charged robot kicks at k/15 of the
  top speed, as ``docs/protocol.md`` promises.

There is no reply channel in the seed's radio protocol (commands are one-sided; the switches
byte is full with kick mode, kick power and dribble mode), so the charged state is not sent to
the server: the simulator exposes it (``Simulator.kicker_charged``).
"""

from __future__ import annotations

import numpy as np

from firmware.config import kicker_values
from framework.world.robot import RobotParameters, robot_by_name


class KickerBank:
    """The kickers of ``n_robots`` robots of one type, stepped once per control period.

    Args:
        params: the robot type (``robot.toml``, ``[kicker]``).
        n_robots: number of robots.
        charged: start with full capacitors (robots switched on before the match) instead of
            empty ones (power-up).
    """

    def __init__(self, params: RobotParameters | None = None, n_robots: int = 1,
                 charged: bool = False) -> None:
        self.params = params or robot_by_name()
        values = kicker_values(self.params)
        self.top_speed_mps = float(values["kick_top_speed_mps"])
        self.full_energy_uj = int(values["kick_full_energy_uj"])
        self.charge_uj_per_tick = int(values["kick_charge_uj_per_tick"])
        self.power_levels = int(values["kick_power_levels"])
        self.energy_uj = np.full(n_robots, self.full_energy_uj if charged else 0, dtype=np.int64)
        self.mode = np.zeros(n_robots, dtype=np.int64)
        self.power = np.zeros(n_robots, dtype=np.int64)

    @property
    def charged(self) -> np.ndarray:
        """True where the capacitor is full (a kick can fire), shape (n,)."""
        return self.energy_uj >= self.full_energy_uj

    @property
    def armed(self) -> np.ndarray:
        """True where a kick is requested (kick mode 1 with a power above 0), shape (n,)."""
        return self.mode == 1

    def set_kick(self, robot: int, kick_mode: int, kick_power: int) -> None:
        """Take a valid command's kicker fields: mode 1 with power > 0 arms, anything else
        disarms; the power is clipped to the number of levels."""
        armed = kick_mode == 1 and kick_power > 0
        self.mode[robot] = 1 if armed else 0
        self.power[robot] = min(int(kick_power), self.power_levels) if armed else 0

    def fill(self) -> None:
        """Charge every capacitor fully at once."""
        self.energy_uj[:] = self.full_energy_uj

    def reset(self, robots: np.ndarray | None = None) -> None:
        """Forget the kick requests (as ``kfw_robot_reset``); the capacitors keep their charge."""
        index = slice(None) if robots is None else robots
        self.mode[index] = 0
        self.power[index] = 0

    def step(self, ball_sensed: np.ndarray, failsafe: np.ndarray) -> np.ndarray:
        """One control period: fire where armed, not in fail-safe, the ball sensed and the
        capacitor charged; then charge.

        Args:
            ball_sensed: the ball sensors, True where the ball touches the kicker, shape (n,).
            failsafe: True where the control law is in fail-safe (no valid command), shape (n,).

        Returns:
            The ball speed of each robot's kick (m/s), 0 where none fired, shape (n,).
        """
        fire = (self.mode == 1) & (self.power > 0) & ~np.asarray(failsafe, dtype=bool) \
            & np.asarray(ball_sensed, dtype=bool) & self.charged
        speed = np.zeros(self.energy_uj.shape)
        if np.any(fire):
            levels = self.power_levels
            drawn = np.minimum(self.full_energy_uj * self.power[fire] ** 2 // (levels * levels),
                               self.energy_uj[fire])
            self.energy_uj[fire] -= drawn
            # float32 as in the C firmware, so both give the same speed to the last bit.
            ratio = np.float32(drawn.astype(np.float32) / np.float32(self.full_energy_uj))
            speed[fire] = np.float32(self.top_speed_mps) * np.sqrt(ratio, dtype=np.float32)
            self.mode[fire] = 0
            self.power[fire] = 0
        self.energy_uj = np.minimum(self.energy_uj + self.charge_uj_per_tick, self.full_energy_uj)
        return speed
