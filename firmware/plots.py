"""The figures of ``docs/firmware.md``, after the seed's Figs. 7 and 8, from our motor model.

    python -m firmware.plots docs/img/

writes ``firmware_duty_current.png`` (Fig. 7: duty ratio against motor current at several motor
speeds, for both H-bridge freewheel models of ``firmware/motor.py``) and
``firmware_duty_surface.png`` (Fig. 8: the surface p = g^-1(i, omega) of the table the firmware
embeds, ``robot.toml``'s grid).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from firmware.motor import MotorModel, table_for_robot
from framework.world.robot import RobotParameters, robot_by_name

SPEEDS_RADPS = (0.0, 300.0, 600.0, 900.0)
"""Motor speeds of the Fig. 7 curves (the no-load speed at 14.8 V is 1104 rad/s)."""


def duty_current_figure(params: RobotParameters, path: Path) -> None:
    """Fig. 7: duty ratio against the average motor current i = g(p, omega)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    duty = np.linspace(-1.0, 1.0, 801)
    figure, axes = plt.subplots(figsize=(7.0, 4.6), dpi=110)
    for freewheel, style in (("synchronous", "-"), ("diode", "--")):
        model = MotorModel.from_parameters(dataclasses.replace(
            params, electronics=dataclasses.replace(params.electronics, freewheel=freewheel)))
        for k, omega in enumerate(SPEEDS_RADPS):
            axes.plot(model.current(duty, omega), duty, style, color=f"C{k}",
                      label=f"{omega:g} rad/s, {freewheel}")
    axes.set_xlabel("motor current i (A)")
    axes.set_ylabel("duty ratio p")
    axes.set_xlim(-3.5, 3.5)
    axes.axhline(0.0, color="0.7", linewidth=0.6)
    axes.axvline(0.0, color="0.7", linewidth=0.6)
    axes.set_title(f"Duty ratio and current, {params.motor.model.split(' (')[0]}, "
                   f"{params.electronics.battery_voltage_v:g} V (seed Fig. 7)", fontsize=10)
    axes.legend(fontsize=7, ncol=2, loc="upper left")
    axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def duty_surface_figure(params: RobotParameters, path: Path) -> None:
    """Fig. 8: the g^-1(i, omega) table the firmware looks duty ratios up in (Eq. 14)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = table_for_robot(params)
    current, speed = np.meshgrid(table.currents, table.speeds)
    figure = plt.figure(figsize=(7.0, 5.2), dpi=110)
    axes = figure.add_subplot(projection="3d")
    axes.plot_surface(current, speed, table.duty, cmap="viridis", linewidth=0,
                      antialiased=True, rstride=1, cstride=1)
    axes.set_xlabel("current i (A)")
    axes.set_ylabel("motor speed omega (rad/s)")
    axes.set_zlabel("duty ratio p")
    axes.set_title(f"p = g^-1(i, omega): {table.speed_points} x {table.current_points} table, "
                   f"freewheel {params.electronics.freewheel} (seed Fig. 8)", fontsize=10)
    axes.view_init(elev=25, azim=-125)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def main(argv: list[str] | None = None) -> int:
    """``python -m firmware.plots OUTDIR [--robot NAME]``."""
    parser = argparse.ArgumentParser(prog="python -m firmware.plots",
                                     description="Draw the duty-ratio figures of docs/firmware.md.")
    parser.add_argument("outdir", type=Path, help="directory for the PNG files (e.g. docs/img)")
    parser.add_argument("--robot", default="odens2010", help="robot type in robot.toml")
    args = parser.parse_args(argv)
    try:
        params = robot_by_name(args.robot)
    except KeyError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    args.outdir.mkdir(parents=True, exist_ok=True)
    for name, draw in (("firmware_duty_current.png", duty_current_figure),
                       ("firmware_duty_surface.png", duty_surface_figure)):
        draw(params, args.outdir / name)
        print(f"wrote {args.outdir / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
