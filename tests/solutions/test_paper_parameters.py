"""The parameters file: the paper's numbers, derived radii, and clear errors for a broken file."""

import math

import pytest

from solutions.inputs import require_point, require_points
from solutions.paper_parameters import (
    PARAMETERS_FILE,
    danger_parameters,
    load_parameters,
    planning_parameters,
)


def test_radii_come_from_the_robot_and_field_files():
    assert planning_parameters().own_radius_m == 0.175 / 2            # robot.toml diameter
    assert danger_parameters().goalkeeper_block_radius_m == pytest.approx(0.0875 + 0.0215)


def write_variant(tmp_path, old, new):
    text = PARAMETERS_FILE.read_text()
    assert old in text
    path = tmp_path / "params.toml"
    path.write_text(text.replace(old, new))
    return path


def test_missing_key_is_named(tmp_path):
    path = write_variant(tmp_path, "time_delay_s = 0.149", "")
    with pytest.raises(ValueError, match=r"\[danger\].*missing keys \['time_delay_s'\]"):
        load_parameters(path)


def test_unknown_key_is_named(tmp_path):
    path = write_variant(tmp_path, "time_delay_s = 0.149", "time_delay_s = 0.149\ntime_dely = 1")
    with pytest.raises(ValueError, match=r"unknown keys \['time_dely'\]"):
        load_parameters(path)


def test_text_instead_of_a_number_is_named(tmp_path):
    path = write_variant(tmp_path, "time_delay_s = 0.149", 'time_delay_s = "0.149"')
    with pytest.raises(ValueError, match=r"time_delay_s must be a number"):
        load_parameters(path)


def test_goalkeeper_body_switch(tmp_path):
    path = write_variant(tmp_path, "count_goalkeeper_body = true", "count_goalkeeper_body = false")
    assert load_parameters(path)["danger"].goalkeeper_block_radius_m == 0.0
    path = write_variant(tmp_path, "count_goalkeeper_body = true", "count_goalkeeper_body = 1")
    with pytest.raises(ValueError, match="true or false"):
        load_parameters(path)


def test_fractional_iteration_count_is_refused(tmp_path):
    path = write_variant(tmp_path, "max_iterations = 30", "max_iterations = 2.5")
    with pytest.raises(ValueError, match="whole number"):
        load_parameters(path)


def test_points_are_checked():
    assert require_point("ball", [1, 2]) == (1.0, 2.0)
    with pytest.raises(ValueError, match="ball must be an"):
        require_point("ball", (1.0,))
    with pytest.raises(ValueError, match="ball must be finite"):
        require_point("ball", (math.nan, 0.0))
    assert require_points("obstacles", [[0, 1], (2.5, -3)]) == ((0.0, 1.0), (2.5, -3.0))
    with pytest.raises(ValueError, match=r"obstacles\[2\] must be finite"):
        require_points("obstacles", [(0, 0), (1, 1), (math.inf, 0), (2, 2)])
    with pytest.raises(ValueError, match=r"obstacles\[1\] must be an \(x, y\) pair"):
        require_points("obstacles", iter([(0, 0), "xy z"]))
