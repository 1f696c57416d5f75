"""The role layer (paper section 6.1, Tables 2 and 3): which role each robot plays.

In "In play" the role comes from the role table, looked up by four conditions:

* **rank** of the robot's distance to the ball within its team (0 = nearest), the goalkeeper
  left out (it always plays ``GK``);
* **relation**: which team is near the ball (``neither``, ``ours``, ``theirs``, ``both``);
* **distance** class of the robot's own distance to the ball (``possessed``, ``near``,
  ``middle``, ``far``);
* **area** 0-5 of the field the ball is in (Fig. 15).

In every other game state the role comes from the rank alone (:attr:`RoleTable.by_rank`). The
table, the symbols and the thresholds of the classes live in ``role_table.toml`` beside this
module, the one place where they are defined. Everything here is a pure function.

**Hysteresis** (ours; the paper looks the table up afresh every frame). Read afresh, the
conditions flip every frame when two robots are almost equally far from the ball, or a distance
or the ball sits on a class's or an area's boundary, and so do the roles. The client therefore
keeps a :class:`RoleMemory` of the last frame's conditions and passes it to
:func:`assign_role_with_memory`: a robot keeps its place in the ranking unless another is nearer
to the ball by ``rank_margin_m``, and a distance class, a team's being near (the relation) or
the ball's area changes only once the distance or the ball is past the boundary by its margin
(``class_margins_m``, ``area_margin_m``). The margins live in ``[conditions]`` too; with no
memory (the first frame, :func:`assign_role`) the conditions are the plain ones. Every client of
a team sees the same frames and computes the same ranking, so the ranks stay consistent; a
client that missed frames may disagree for as long as two distances stay within the margin.
"""

from __future__ import annotations

import difflib
import enum
import math
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path

from framework.client.geometry import Vec2

__all__ = ["AREAS", "Distance", "Relation", "RoleConditions", "RoleMemory", "RoleTable",
           "RoleTableConfig", "assign_role", "assign_role_with_memory", "ball_area",
           "conditions_for", "distance_class", "kept_ball_area", "kept_distance_class",
           "kept_near", "load_role_table", "rank_of", "ranking", "relation_of",
           "remembered_conditions", "role_table"]

TABLE_FILE = Path(__file__).with_name("role_table.toml")
GOALKEEPER = "GK"
AREAS = range(6)


class Distance(enum.Enum):
    """Distance class of a robot's distance to the ball."""

    POSSESSED = "possessed"
    NEAR = "near"
    MIDDLE = "middle"
    FAR = "far"


class Relation(enum.Enum):
    """Which team is near the ball (the paper: "not both, own team, opp. team, or both")."""

    NEITHER = "neither"
    OURS = "ours"
    THEIRS = "theirs"
    BOTH = "both"


@dataclass(frozen=True)
class RoleTableConfig:
    """Thresholds of the four conditions, from ``[conditions]`` of ``role_table.toml``.

    Attributes:
        possessed_m: a robot this close to the ball (centre to centre, m) possesses it.
        near_m: up to this distance (m) a robot is near; a team is near when one robot is.
        middle_m: up to this distance (m) a robot is at middle distance; beyond, far.
        area_ends: where areas 0-4 end, as fractions of the field length from our goal line.
        rank_margin_m: hysteresis: a robot keeps its place in the ranking unless another robot
            is nearer to the ball by this much (m).
        class_margins_m: hysteresis of the distance classes at possessed_m, near_m and
            middle_m (m): a class changes once the distance is past the boundary by this much;
            the margin at near_m is also the one of the relation.
        area_margin_m: hysteresis of the ball's area (m): it changes once the ball is this far
            past the band's end.
    """

    possessed_m: float = 0.13
    near_m: float = 0.50
    middle_m: float = 1.50
    area_ends: tuple[float, ...] = (1 / 6, 2 / 6, 3 / 6, 4 / 6, 5 / 6)
    rank_margin_m: float = 0.0
    class_margins_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    area_margin_m: float = 0.0

    def __post_init__(self) -> None:
        values = (self.possessed_m, self.near_m, self.middle_m)
        if not all(math.isfinite(v) and v > 0 for v in values) or not (
                self.possessed_m < self.near_m < self.middle_m):
            raise ValueError("role table conditions: need 0 < possessed_m < near_m < middle_m "
                             f"(metres), found {values}")
        ends = self.area_ends
        if len(ends) != len(AREAS) - 1 or not all(0 < a < b <= 1 for a, b in
                                                  zip(ends, (*ends[1:], 1.0))):
            raise ValueError(f"role table conditions: area_ends must be {len(AREAS) - 1} "
                             f"increasing fractions between 0 and 1, found {list(ends)}")
        margins = (self.rank_margin_m, self.area_margin_m, *self.class_margins_m)
        if len(self.class_margins_m) != 3 or not all(math.isfinite(m) and m >= 0
                                                     for m in margins):
            raise ValueError("role table conditions: rank_margin_m, area_margin_m and the three "
                             "class_margins_m must be metres >= 0, found "
                             f"{self.rank_margin_m}, {self.area_margin_m}, "
                             f"{list(self.class_margins_m)}")
        bounds = self.class_bounds
        # each class keeps a core that is reached from both sides: possessed below
        # possessed_m - m0, near between possessed_m + m0 and near_m - m1, and so on
        low = (0.0, *(bound + margin for bound, margin in zip(bounds, self.class_margins_m)))
        high = tuple(bound - margin for bound, margin in zip(bounds, self.class_margins_m))
        if not all(lo < hi for lo, hi in zip(low, high)):
            raise ValueError("role table conditions: each class margin must be smaller than "
                             "the class it leads into, e.g. possessed_m - class_margins_m[0] > 0 "
                             f"and near_m + margin < middle_m - margin; found {list(bounds)} "
                             f"with margins {list(self.class_margins_m)}")

    @property
    def class_bounds(self) -> tuple[float, float, float]:
        """The distance class boundaries possessed_m, near_m, middle_m (m)."""
        return (self.possessed_m, self.near_m, self.middle_m)


@dataclass(frozen=True)
class RoleConditions:
    """The four conditions of one robot at one moment."""

    rank: int
    relation: Relation
    distance: Distance
    area: int


@dataclass(frozen=True)
class RoleMemory:
    """What the role layer remembers of the last frame, for the hysteresis (see the module's
    docstring). The empty memory ``RoleMemory()`` remembers nothing: the plain conditions.

    Attributes:
        order: RoboNums of the field players, nearest to the ball first (the goalkeeper left
            out), as ranked last frame.
        distance: this robot's distance class last frame.
        area: the ball's area last frame.
        ours_near: whether our team was near the ball (for the relation).
        theirs_near: whether their team was.
    """

    order: tuple[int, ...] = ()
    distance: Distance | None = None
    area: int | None = None
    ours_near: bool | None = None
    theirs_near: bool | None = None


@dataclass(frozen=True)
class RoleTable:
    """The role table (Table 2) and the roles by rank used outside "In play".

    Attributes:
        symbols: role symbol -> the role's name (Table 3, plus ``GK``).
        cells: (rank, relation, distance, area) -> role symbol, for ranks 0-4.
        by_rank: the role of rank r outside "In play" (the last entry for higher ranks).
        config: the thresholds of the conditions.
    """

    symbols: Mapping[str, str]
    cells: Mapping[tuple[int, Relation, Distance, int], str]
    by_rank: tuple[str, ...]
    config: RoleTableConfig

    @cached_property
    def ranks(self) -> int:
        """How many ranks the table has (5)."""
        return 1 + max(key[0] for key in self.cells)

    def lookup(self, conditions: RoleConditions) -> str:
        """The role symbol for these conditions; ranks beyond the table use its last rank."""
        rank = min(conditions.rank, self.ranks - 1)
        return self.cells[(rank, conditions.relation, conditions.distance, conditions.area)]

    def role_by_rank(self, rank: int) -> str:
        """The role outside "In play": by rank only."""
        return self.by_rank[min(rank, len(self.by_rank) - 1)]


def _fail(path: Path, where: str, reason: str) -> ValueError:
    return ValueError(f"{path}: {where}: {reason}")


def _three_margins(values: list[float] | tuple[float, ...]) -> tuple[float, float, float]:
    """``class_margins_m``: one margin for each of possessed_m, near_m and middle_m."""
    margins = tuple(float(v) for v in values)
    if len(margins) != 3:
        raise ValueError(f"class_margins_m must list 3 margins (at possessed_m, near_m and "
                         f"middle_m), found {list(values)!r}")
    return margins[0], margins[1], margins[2]


def load_role_table(path: Path = TABLE_FILE) -> RoleTable:
    """Read and check a role table file laid out like ``framework/client/role_table.toml``.

    Raises:
        ValueError: naming the file, the row and what is wrong.
    """
    path = Path(path)
    try:
        with path.open("rb") as handle:
            data = tomllib.load(handle)
    except tomllib.TOMLDecodeError as error:
        raise _fail(path, "not valid TOML", str(error)) from None
    for key in ("symbols", "conditions", "by_rank", "row"):
        if key not in data:
            raise _fail(path, "top level", f"lacks [{key}]")
    symbols = dict(data["symbols"])
    conditions = dict(data["conditions"])
    try:
        config = RoleTableConfig(
            possessed_m=float(conditions.pop("possessed_m")),
            near_m=float(conditions.pop("near_m")),
            middle_m=float(conditions.pop("middle_m")),
            area_ends=tuple(float(v) for v in conditions.pop("area_ends")),
            # the hysteresis margins are optional: a table without them has none
            rank_margin_m=float(conditions.pop("rank_margin_m", 0.0)),
            class_margins_m=_three_margins(conditions.pop("class_margins_m", (0.0, 0.0, 0.0))),
            area_margin_m=float(conditions.pop("area_margin_m", 0.0)))
    except KeyError as error:
        raise _fail(path, "[conditions]", f"lacks {error.args[0]}") from None
    except (TypeError, ValueError) as error:
        raise _fail(path, "[conditions]", str(error)) from None
    if conditions:
        raise _fail(path, "[conditions]", f"unknown keys {sorted(conditions)}")

    def symbol(value: object, where: str) -> str:
        if value not in symbols:
            hint = difflib.get_close_matches(str(value), symbols, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise _fail(path, where, f"unknown role symbol {value!r}{tip} (known: "
                                     f"{', '.join(symbols)})")
        return str(value)

    by_rank = tuple(symbol(v, f"[by_rank] roles[{i}]")
                    for i, v in enumerate(data["by_rank"].get("roles", ())))
    if not by_rank:
        raise _fail(path, "[by_rank]", "roles must list at least one symbol")
    cells: dict[tuple[int, Relation, Distance, int], str] = {}
    for index, row in enumerate(data["row"]):
        where = f"[[row]] number {index + 1}"
        rank = row.get("rank")
        if not isinstance(rank, int) or rank < 0:
            raise _fail(path, where, f"rank must be a whole number >= 0, found {rank!r}")
        try:
            distance = Distance(row.get("distance"))
        except ValueError:
            raise _fail(path, where, f"distance must be one of "
                                     f"{[d.value for d in Distance]}, found "
                                     f"{row.get('distance')!r}") from None
        for relation in Relation:
            values = row.get(relation.value)
            if not isinstance(values, list) or len(values) != len(AREAS):
                raise _fail(path, where, f"{relation.value} must list {len(AREAS)} role "
                                         f"symbols (areas 0-5), found {values!r}")
            for area, value in zip(AREAS, values):
                cell = (rank, relation, distance, area)
                if cell in cells:
                    raise _fail(path, where, f"rank {rank} {distance.value} is given twice")
                cells[cell] = symbol(value, f"{where} {relation.value}[{area}]")
    ranks = {key[0] for key in cells}
    expected = len(ranks) * len(Relation) * len(Distance) * len(AREAS)
    if ranks != set(range(len(ranks))) or len(cells) != expected:
        raise _fail(path, "[[row]]", f"every rank 0-{len(ranks) - 1} needs one row for each "
                                     f"distance ({', '.join(d.value for d in Distance)})")
    return RoleTable(symbols, cells, by_rank, config)


@cache
def role_table() -> RoleTable:
    """The built-in role table (``framework/client/role_table.toml``), read once."""
    return load_role_table()


# --- the four conditions --------------------------------------------------------------------

def distance_class(distance_m: float, config: RoleTableConfig) -> Distance:
    """The distance class of a robot ``distance_m`` from the ball."""
    if distance_m <= config.possessed_m:
        return Distance.POSSESSED
    if distance_m <= config.near_m:
        return Distance.NEAR
    if distance_m <= config.middle_m:
        return Distance.MIDDLE
    return Distance.FAR


def ball_area(ball_x_m: float, field_length_m: float, config: RoleTableConfig) -> int:
    """The area 0-5 (Fig. 15) of a ball at ``ball_x_m`` in our frame (we attack +x)."""
    fraction = (ball_x_m + field_length_m / 2.0) / field_length_m  # 0 at our goal line
    for area, end in enumerate(config.area_ends):
        if fraction < end:
            return area
    return len(config.area_ends)


def relation_of(our_distances: Iterable[float], their_distances: Iterable[float],
                config: RoleTableConfig) -> Relation:
    """Which team is near the ball, given each team's robots' distances to it (m)."""
    ours = any(d <= config.near_m for d in our_distances)
    theirs = any(d <= config.near_m for d in their_distances)
    return _RELATIONS[(ours, theirs)]


_RELATIONS = {(False, False): Relation.NEITHER, (True, False): Relation.OURS,
              (False, True): Relation.THEIRS, (True, True): Relation.BOTH}
"""(our team near, their team near) -> the relation."""


def rank_of(number: int, distances: Mapping[int, float]) -> int:
    """Rank of robot ``number`` among ``distances`` (RoboNum -> distance to the ball, m).

    Rank 0 is the nearest; a tie goes to the lower RoboNum, so that every client of the team
    computes the same ranks.
    """
    mine = (distances[number], number)
    return sum(1 for other, d in distances.items() if (d, other) < mine)


# --- the four conditions with hysteresis ----------------------------------------------------

def ranking(distances: Mapping[int, float], previous: Iterable[int] = (),
            margin_m: float = 0.0) -> tuple[int, ...]:
    """The RoboNums of ``distances`` (RoboNum -> distance to the ball, m), nearest first.

    Without a ``previous`` order: sorted by distance, a tie going to the lower RoboNum (as
    :func:`rank_of`). With one: the robots keep their previous order unless one is nearer than
    the robot ahead of it by more than ``margin_m``; robots new to the ranking are placed by
    distance alone. (Adjacent swaps until none is due: each swap makes the sum of place x
    distance grow, by more than the margin for two ranked robots, so it ends.)
    """
    known = [n for n in dict.fromkeys(previous) if n in distances]
    kept = set(known)
    order = known + sorted((n for n in distances if n not in kept),
                           key=lambda n: (distances[n], n))

    def before(a: int, b: int) -> bool:
        """True if ``a`` must go ahead of ``b``, which is ahead of it now."""
        if a in kept and b in kept:
            return distances[a] + margin_m < distances[b]
        return (distances[a], a) < (distances[b], b)

    for _ in range(len(order) ** 2 + 1):
        swapped = False
        for i in range(len(order) - 1):
            if before(order[i + 1], order[i]):
                order[i], order[i + 1] = order[i + 1], order[i]
                swapped = True
        if not swapped:
            break
    return tuple(order)


def kept_distance_class(distance_m: float, config: RoleTableConfig,
                        previous: Distance | None) -> Distance:
    """The distance class, with hysteresis: ``previous`` is kept while the distance is not past
    either of its boundaries by that boundary's margin (``class_margins_m``)."""
    fresh = distance_class(distance_m, config)
    if previous is None or previous is fresh:
        return fresh
    index = list(Distance).index(previous)
    bounds, margins = config.class_bounds, config.class_margins_m
    above_low = index == 0 or distance_m > bounds[index - 1] - margins[index - 1]
    below_high = index == len(bounds) or distance_m <= bounds[index] + margins[index]
    return previous if above_low and below_high else fresh


def kept_ball_area(ball_x_m: float, field_length_m: float, config: RoleTableConfig,
                   previous: int | None) -> int:
    """The ball's area, with hysteresis: ``previous`` is kept while the ball is not past
    either of its ends by ``area_margin_m``."""
    fresh = ball_area(ball_x_m, field_length_m, config)
    if previous is None or previous == fresh:
        return fresh
    fraction = (ball_x_m + field_length_m / 2.0) / field_length_m
    margin = config.area_margin_m / field_length_m
    ends = config.area_ends
    above_start = previous == 0 or fraction >= ends[previous - 1] - margin
    below_end = previous == len(ends) or fraction < ends[previous] + margin
    return previous if above_start and below_end else fresh


def kept_near(distances: Iterable[float], config: RoleTableConfig,
              previous: bool | None) -> bool:
    """Whether a team is near the ball (one robot within ``near_m``), with hysteresis: a team
    that was near stays near until all its robots are beyond ``near_m`` + the margin; a team
    that was not becomes near once one is within ``near_m`` - the margin."""
    nearest = min(distances, default=math.inf)
    if previous is None:
        return nearest <= config.near_m
    margin = config.class_margins_m[1]
    return nearest <= config.near_m + (margin if previous else -margin)


def remembered_conditions(number: int, ball: Vec2, our_positions: Mapping[int, Vec2],
                          their_positions: Iterable[Vec2], field_length_m: float,
                          config: RoleTableConfig, goalkeeper: int | None = None,
                          memory: RoleMemory = RoleMemory()
                          ) -> tuple[RoleConditions, RoleMemory]:
    """The four conditions of robot ``number`` with hysteresis, and the memory for the next
    frame (the arguments as for :func:`conditions_for`). With the empty memory the conditions
    are exactly those of :func:`conditions_for`."""
    distances = {n: p.distance_to(ball) for n, p in our_positions.items()}
    theirs = [p.distance_to(ball) for p in their_positions]
    field_players = {n: d for n, d in distances.items() if n != goalkeeper}
    order = ranking(field_players, memory.order, config.rank_margin_m)
    if number in order:
        rank = order.index(number)
    else:  # the goalkeeper: ranked among the field players, as conditions_for does
        rank = rank_of(number, {**field_players, number: distances[number]})
    ours_near = kept_near(distances.values(), config, memory.ours_near)
    theirs_near = kept_near(theirs, config, memory.theirs_near)
    relation = _RELATIONS[(ours_near, theirs_near)]
    distance = kept_distance_class(distances[number], config, memory.distance)
    area = kept_ball_area(ball.x, field_length_m, config, memory.area)
    return (RoleConditions(rank, relation, distance, area),
            RoleMemory(order, distance, area, ours_near, theirs_near))


def conditions_for(number: int, ball: Vec2, our_positions: Mapping[int, Vec2],
                   their_positions: Iterable[Vec2], field_length_m: float,
                   config: RoleTableConfig, goalkeeper: int | None = None) -> RoleConditions:
    """The four conditions of robot ``number`` (which must be in ``our_positions``).

    Args:
        number: the robot's RoboNum.
        ball: the ball's position (m, our frame).
        our_positions: RoboNum -> position of every robot of ours that is seen.
        their_positions: positions of their robots.
        field_length_m: for the areas.
        config: the thresholds.
        goalkeeper: RoboNum of our goalkeeper, left out of the ranks (None: nobody).
    """
    distances = {n: p.distance_to(ball) for n, p in our_positions.items()}
    field_players = {n: d for n, d in distances.items() if n != goalkeeper or n == number}
    theirs = [p.distance_to(ball) for p in their_positions]
    return RoleConditions(rank=rank_of(number, field_players),
                          relation=relation_of(distances.values(), theirs, config),
                          distance=distance_class(distances[number], config),
                          area=ball_area(ball.x, field_length_m, config))


def assign_role(number: int, in_play: bool, ball: Vec2, our_positions: Mapping[int, Vec2],
                their_positions: Iterable[Vec2], field_length_m: float, table: RoleTable,
                goalkeeper: int | None = None) -> tuple[str, RoleConditions]:
    """The role symbol of robot ``number`` and the conditions it was chosen by.

    The goalkeeper always plays ``GK``. Otherwise, in "In play" the role table decides; in every
    other state the rank alone.
    """
    conditions = conditions_for(number, ball, our_positions, their_positions, field_length_m,
                                table.config, goalkeeper)
    return _symbol(number, in_play, conditions, table, goalkeeper), conditions


def _symbol(number: int, in_play: bool, conditions: RoleConditions, table: RoleTable,
            goalkeeper: int | None) -> str:
    """GK for the goalkeeper; in "In play" the table's cell; otherwise the role by rank."""
    if number == goalkeeper:
        return GOALKEEPER
    if in_play:
        return table.lookup(conditions)
    return table.role_by_rank(conditions.rank)


def assign_role_with_memory(number: int, in_play: bool, ball: Vec2,
                            our_positions: Mapping[int, Vec2], their_positions: Iterable[Vec2],
                            field_length_m: float, table: RoleTable,
                            goalkeeper: int | None = None, memory: RoleMemory = RoleMemory()
                            ) -> tuple[str, RoleConditions, RoleMemory]:
    """:func:`assign_role` with hysteresis: the role symbol, the conditions it was chosen by,
    and the memory to pass in next frame (see :func:`remembered_conditions`)."""
    conditions, memory = remembered_conditions(number, ball, our_positions, their_positions,
                                               field_length_m, table.config, goalkeeper, memory)
    return _symbol(number, in_play, conditions, table, goalkeeper), conditions, memory
