"""docs/control.md against the code: its tables and printed outputs are what the code produces.

The page quotes command outputs (the step-response table of ``python -m sim.control_figures``, the
motor summary of ``python -m firmware.motor``) and a gain-sweep code block with its table. These
tests rerun them and compare, so the page cannot drift from the code unnoticed.
"""

from __future__ import annotations

import contextlib
import io
import math
import re

import numpy as np
import pytest

from firmware import motor
from framework.world.robot import robot_by_name
from sim.control import ControlLaw, kinematics_matrix, least_squares_matrix
from sim.control_figures import curve_map, curve_table, step_response_table
from tests.paths import DOCS

DOC = DOCS / "control.md"
TEXT = DOC.read_text(encoding="utf-8")


def table_after(marker: str) -> str:
    """The Markdown table that follows the HTML comment containing ``marker``."""
    start = TEXT.index(marker)
    lines = TEXT[start:].splitlines()[1:]
    table = []
    for line in lines:
        if not line.startswith("|"):
            break
        table.append(line)
    return "\n".join(table) + "\n"


def code_block_after(heading: str, language: str) -> str:
    start = TEXT.index(heading)
    match = re.compile(rf"```{language}\n(.*?)```", re.S).search(TEXT, start)
    assert match is not None, f"no ```{language} block after {heading!r}"
    return match.group(1)


def test_step_response_table_is_what_sim_control_prints():
    assert table_after("step-response table") == step_response_table()


def test_curve_table_is_what_the_curve_bench_prints():
    assert table_after("curve table") == curve_table()


def test_curve_map_holds_what_the_page_says_of_it():
    """The figure is on the page and its data keeps the direction within 1.6 deg everywhere,
    reaching every curve below 80 % of the sideways grip (V Omega < 3.44 m/s^2) within 3 % (the
    friction compensation takes its share of the 80 %: 2.25 m/s with 1.5 rad/s reaches 98 %)."""
    assert "(img/control_curve_map.png)" in TEXT
    assert (DOCS / "img" / "control_curve_map.png").stat().st_size > 10_000
    data = curve_map()
    assert data.lag_deg.max() < 1.6
    ratio = data.achieved_mps / data.speed_mps[:, np.newaxis]
    within = data.speed_mps[:, np.newaxis] * data.omega_radps[np.newaxis, :] < 0.8 * 4.3
    assert np.all(ratio[within] > 0.97)
    assert np.all(np.abs(data.curvature_ratio - 1.0) < 0.01)


def test_gain_sweep_table_is_what_its_code_block_prints():
    source = code_block_after("**The gain sweep**", "python")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(source, str(DOC), "exec"), {})  # noqa: S102 - our own documentation
    assert table_after("gain-sweep table") == out.getvalue()


def test_motor_summary_block_is_what_sim_motor_prints():
    block = code_block_after("python -m firmware.motor` prints these", "")
    quoted = block.split("\n", 1)[1]  # drop the "$ ..." command line
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert motor.main([]) == 0
    assert quoted == out.getvalue()


def test_matrices_printed_on_the_page_are_eq2_and_eq5():
    matrix = kinematics_matrix(math.radians(57.0), math.radians(45.0), 0.080)
    for row in np.round(matrix, 4):
        assert " ".join(f"{v:+.4f}" if abs(v) != 0.08 else "0.080" for v in row) in (
            TEXT.replace("  ", " "))
    pseudo = np.round(least_squares_matrix(matrix), 4)
    for row in pseudo:
        assert " ".join(f"{v:+.4f}" for v in row) in TEXT.replace("  ", " ")
    assert f"AᵀA is {np.linalg.cond(matrix.T @ matrix):.0f}" in TEXT


@pytest.mark.parametrize("quoted, value", [
    ("**4.1355 m/s**", lambda law: law.max_contact_speed_mps),
    ("**4.931 m/s**", lambda law: law.max_contact_speed_mps / math.sin(math.radians(57))),
    ("**5.848 m/s**", lambda law: law.max_contact_speed_mps / math.cos(math.radians(45))),
])
def test_quoted_limits_are_the_laws(quoted, value):
    law = ControlLaw(robot_by_name())
    assert quoted in TEXT
    number = float(re.search(r"[\d.]+", quoted).group())
    decimals = len(str(number).split(".")[1])
    assert round(value(law), decimals) == number


def test_quoted_gains_are_robot_toml_values():
    control = robot_by_name().control
    assert (control.kp_x_per_s, control.ki_x_per_s2) == (60.0, 400.0)
    assert (control.kp_y_per_s, control.ki_y_per_s2) == (60.0, 400.0)
    assert (control.kp_theta_per_s, control.ki_theta_per_s2) == (80.0, 400.0)
    assert "k_P = 60 s⁻¹ and k_I = 400 s⁻² for x and y" in TEXT
    assert "k_P = 80 s⁻¹ and k_I = 400 s⁻² for θ" in TEXT
    # The poles quoted for s^2 + kP s + kI.
    for kp, ki, quoted in ((60, 400, ("−7.6", "−52.4")), (80, 400, ("−5.4", "−74.6"))):
        roots = sorted(np.roots([1.0, kp, ki]).real, reverse=True)
        assert [f"−{abs(r):.1f}" for r in roots] == list(quoted)
        assert all(q in TEXT for q in quoted)
