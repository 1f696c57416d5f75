# Given: this file works as it is; read it, use it, change it if you need to.
"""Load the parameters of the paper's client algorithms (section 6) from ``paper_parameters.toml``.

Every number of the algorithms lives in that one TOML file, next to the paper's symbol it stands
for. This module turns each table into a small frozen dataclass; a missing, unknown or
non-numeric key is reported with the table and key name.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from framework.student import field_by_name, robot_by_name

PARAMETERS_FILE = Path(__file__).with_name("paper_parameters.toml")

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

T = TypeVar("T", bound="DataclassInstance")


@dataclass(frozen=True)
class ReflectiveKickParameters:
    """Section 6.2, Eq. 15. Speeds in m/s, angles in rad.

    Attributes:
        tangential_restitution: e1, share of the ball's speed along the front face that is kept.
        normal_restitution: e2, share of the ball's speed into the front face that bounces back.
        kick_speed_mps: a, speed the kicker adds along the robot's front direction.
        max_iterations: Newton steps before giving up.
        tolerance_rad: Newton stops when a step is smaller than this.
        max_abs_theta_rad: largest |theta| accepted as a kick (the ball must meet the front face).
    """

    tangential_restitution: float
    normal_restitution: float
    kick_speed_mps: float
    max_iterations: int
    tolerance_rad: float
    max_abs_theta_rad: float


@dataclass(frozen=True)
class DangerParameters:
    """Table 4 and Eqs. 17-20. Lengths in m, times in s, speeds in m/s.

    Attributes:
        goalkeeper_acceleration_mps2: a, the goalkeeper's acceleration (Table 4).
        time_delay_s: t_delay, the goalkeeper's reaction delay (Table 4).
        shoot_speed_mps: v_bmax, speed of a shot (Table 4).
        pass_speed_mps: v_bpass, speed of a pass (Table 4).
        direct_weight: p of Eq. 19, in m (so alpha is a pure number).
        indirect_weight: q of Eq. 20, in m.
        goal_points: number of dividing points of the goal mouth (9: i = 0..8).
        defense_line_offset_m: how far outside the defense (penalty) area defenders stand (90 mm).
        goalkeeper_block_radius_m: reach of the goalkeeper's body, added to r_D and r_In: robot
            radius + ball radius when ``count_goalkeeper_body = true`` in the file, else 0.
        goalkeeper_line_depth_m: distance of the goalkeeper's line in front of the goal line.
    """

    goalkeeper_acceleration_mps2: float
    time_delay_s: float
    shoot_speed_mps: float
    pass_speed_mps: float
    direct_weight: float
    indirect_weight: float
    goal_points: int
    defense_line_offset_m: float
    goalkeeper_block_radius_m: float
    goalkeeper_line_depth_m: float


@dataclass(frozen=True)
class PlanningParameters:
    """Fig. 16 path planner. Lengths in m.

    Attributes:
        obstacle_radius_m: radius of another robot (from ``framework/world/robot.toml``).
        own_radius_m: our robot's radius, grown onto obstacles so our robot is a point (ditto).
        safety_margin_m: extra clearance added to every obstacle.
        corner_clearance_m: AABB corners are pushed out by this much so a path along a box edge
            stays strictly outside the grown obstacle.
        max_depth: most step-B detours on one path.
        max_expansions: most step-A calls in one plan (bounds the running time).
    """

    obstacle_radius_m: float
    own_radius_m: float
    safety_margin_m: float
    corner_clearance_m: float
    max_depth: int
    max_expansions: int

    @property
    def inflated_radius_m(self) -> float:
        """Radius of an obstacle robot grown so that our robot is a point (Fig. 16a)."""
        return self.obstacle_radius_m + self.own_radius_m + self.safety_margin_m


_TABLES: dict[str, type] = {
    "reflective_kick": ReflectiveKickParameters,
    "danger": DangerParameters,
    "planning": PlanningParameters,
}


def _derived(name: str, table: dict[str, Any], where: str) -> dict[str, Any]:
    """Values that come from the robot and field files, not from the parameters file."""
    robot_radius = robot_by_name().body.radius_m
    if name == "planning":
        return {"obstacle_radius_m": robot_radius, "own_radius_m": robot_radius}
    if name == "danger":
        body = table.get("count_goalkeeper_body")
        if not isinstance(body, bool):
            raise ValueError(f"{where}.count_goalkeeper_body must be true or false, got {body!r}")
        reach = robot_radius + field_by_name().ball_radius_m if body else 0.0
        return {"goalkeeper_block_radius_m": reach}
    return {}


def _build(cls: type[T], where: str, table: dict[str, Any], derived: dict[str, Any]) -> T:
    table = {key: value for key, value in table.items() if key != "count_goalkeeper_body"}
    fields = {f.name: f.type for f in dataclasses.fields(cls) if f.name not in derived}
    missing = sorted(fields.keys() - table.keys())
    unknown = sorted(table.keys() - fields.keys())
    if missing or unknown:
        raise ValueError(f"{where}: missing keys {missing}, unknown keys {unknown}; "
                         f"compare with {PARAMETERS_FILE}")
    values: dict[str, Any] = {}
    for name, kind in fields.items():
        value = table[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}.{name} must be a number, got {value!r}")
        if kind == "int":
            if value != int(value):
                raise ValueError(f"{where}.{name} must be a whole number, got {value!r}")
            value = int(value)
        values[name] = value
    return cls(**values, **derived)


def load_parameters(path: Path = PARAMETERS_FILE) -> dict[str, Any]:
    """Read every table of a parameters file laid out like ``paper_parameters.toml``.

    Args:
        path: the TOML file.

    Returns:
        A dict from table name (``reflective_kick``, ``danger``, ``planning``) to its dataclass.

    Robot and ball radii are not in the file: they come from ``framework/world/robot.toml`` and
    ``fields.toml`` (the 2010 field), so each fact has one home.

    Raises:
        ValueError: a table or key is missing, unknown or not a number.
    """
    with Path(path).open("rb") as handle:
        data = tomllib.load(handle)
    missing = sorted(_TABLES.keys() - data.keys())
    if missing:
        raise ValueError(f"{path}: missing tables {missing}")
    result: dict[str, Any] = {}
    for name, cls in _TABLES.items():
        where = f"{path} [{name}]"
        if not isinstance(data[name], dict):
            raise ValueError(f"{where} must be a table")
        result[name] = _build(cls, where, data[name], _derived(name, data[name], where))
    return result


@cache
def _defaults() -> dict[str, Any]:
    return load_parameters()


def reflective_kick_parameters() -> ReflectiveKickParameters:
    """The built-in reflective-kick parameters (e1 = 0.65, e2 = 0.34, a = 2 m/s)."""
    return _defaults()["reflective_kick"]


def danger_parameters() -> DangerParameters:
    """The built-in value-of-danger parameters (Table 4 plus our p, q)."""
    return _defaults()["danger"]


def planning_parameters() -> PlanningParameters:
    """The built-in path-planner parameters."""
    return _defaults()["planning"]
