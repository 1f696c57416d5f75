"""Role assignment (seed paper, section 6.1, Tables 2 and 3, Fig. 15): which role a robot plays.

In "In play" the role comes from the role table, looked up by four conditions of the robot:

* **area** 0-5 of the field the ball is in (Fig. 15): six bands across the field, numbered from
  our goal line (0) to the opponent's (5); ``area_ends`` says where bands 0-4 end, as fractions
  of the field length measured from our goal line. A ball beyond a goal line is in the end band.
* **distance** class of the robot's own distance d to the ball: ``"possessed"`` if
  d <= possessed_m, ``"near"`` if d <= near_m, ``"middle"`` if d <= middle_m, ``"far"`` beyond.
* **relation**: which team is near the ball (a team is near when one of its robots is within
  near_m): ``"neither"``, ``"ours"``, ``"theirs"`` or ``"both"``.
* **rank**: the robot's place when the team's field players are sorted by distance to the ball
  (0 = nearest; a tie goes to the lower RoboNum, so every client computes the same ranks).

Outside "In play" the role comes from the rank alone (``by_rank``). The goalkeeper always plays
``"GK"`` and is left out of the ranks (but counts for the relation: it is one of our robots).

The table is given as data: the dictionary ``tomllib`` reads from
``framework/client/role_table.toml`` (keys ``"conditions"``, ``"by_rank"``, ``"row"``). Each
``"row"`` entry has ``"rank"``, ``"distance"`` and, for each relation, a list of six symbols
(areas 0-5). Ranks beyond the table's last rank use its last rank; ranks beyond ``by_rank``
use its last entry.

Everything here is a pure function of plain numbers, tuples, lists and dictionaries.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

Point = tuple[float, float]

GOALKEEPER_ROLE = "GK"
DISTANCES = ("possessed", "near", "middle", "far")
RELATIONS = ("neither", "ours", "theirs", "both")


def ball_area(ball_x_m: float, field_length_m: float, area_ends: Sequence[float]) -> int:
    """The area 0-5 of a ball at ``ball_x_m`` (our frame: our goal line at -length/2).

    The fraction ``f = (x + L/2) / L`` is 0 at our goal line and 1 at theirs; the area is the
    first band whose end is greater than f (``f < area_ends[i]``), else the last band.
    """
    # BEGIN SOLUTION
    share = (ball_x_m + 0.5 * field_length_m) / field_length_m
    for area, end in enumerate(area_ends):
        if share < end:
            return area
    return len(area_ends)
    # END SOLUTION


def distance_class(distance_m: float, conditions: Mapping[str, float]) -> str:
    """``"possessed"``, ``"near"``, ``"middle"`` or ``"far"`` for a robot ``distance_m`` from
    the ball; the thresholds are ``conditions["possessed_m"]``, ``["near_m"]``, ``["middle_m"]``
    (each bound belongs to the nearer class)."""
    # BEGIN SOLUTION
    # DEFAULT: return "far"
    if distance_m <= conditions["possessed_m"]:
        return "possessed"
    if distance_m <= conditions["near_m"]:
        return "near"
    if distance_m <= conditions["middle_m"]:
        return "middle"
    return "far"
    # END SOLUTION


def relation(our_distances: Sequence[float], their_distances: Sequence[float],
             near_m: float) -> str:
    """Which team is near the ball, from each team's robots' distances to it (m)."""
    # BEGIN SOLUTION
    # DEFAULT: return "neither"
    ours = any(d <= near_m for d in our_distances)
    theirs = any(d <= near_m for d in their_distances)
    if ours and theirs:
        return "both"
    if ours:
        return "ours"
    return "theirs" if theirs else "neither"
    # END SOLUTION


def rank(number: int, distances: Sequence[tuple[int, float]]) -> int:
    """Rank of robot ``number`` among ``distances``, pairs (RoboNum, distance to the ball in m)
    that include ``number``: how many robots are nearer, a tie going to the lower RoboNum."""
    # BEGIN SOLUTION
    mine = next(d for n, d in distances if n == number)
    return sum(1 for n, d in distances if (d, n) < (mine, number))
    # END SOLUTION


def lookup(table: Mapping, rank_: int, relation_: str, distance: str, area: int) -> str:
    """The symbol in the table's ``"row"`` of rank ``rank_`` (the last rank for higher ones) and
    distance class ``distance``, column ``relation_``, area ``area``."""
    # BEGIN SOLUTION
    last = max(row["rank"] for row in table["row"])
    wanted = min(rank_, last)
    for row in table["row"]:
        if row["rank"] == wanted and row["distance"] == distance:
            return row[relation_][area]
    raise KeyError(f"the table has no row for rank {wanted}, distance {distance!r}")
    # END SOLUTION


def choose_role(number: int, in_play: bool, ball: Point,
                our_robots: Sequence[tuple[int, Point]], their_robots: Sequence[Point],
                field_length_m: float, table: Mapping, goalkeeper: int | None = None) -> str:
    """The role symbol of our robot ``number``.

    Args:
        number: the robot's RoboNum; it is one of ``our_robots``.
        in_play: True in the game state "In play" (the table decides), False otherwise (the
            rank alone: ``table["by_rank"]["roles"]``).
        ball: the ball (x, y), m, our frame (we attack +x).
        our_robots: (RoboNum, (x, y)) of every robot of ours that is seen, the goalkeeper too.
        their_robots: (x, y) of their robots.
        field_length_m: the field's length (m), for the areas.
        table: the role table as read from ``role_table.toml``.
        goalkeeper: our goalkeeper's RoboNum (None: nobody); it plays ``"GK"`` and is left out
            of the field players' ranks.
    """
    # BEGIN SOLUTION
    if goalkeeper == number:
        return GOALKEEPER_ROLE
    conditions = table["conditions"]
    distances = [(n, math.dist(xy, ball)) for n, xy in our_robots]
    field_players = [(n, d) for n, d in distances if n != goalkeeper]
    place = rank(number, field_players)
    if not in_play:
        roles = table["by_rank"]["roles"]
        return roles[min(place, len(roles) - 1)]
    mine = next(d for n, d in distances if n == number)
    theirs = [math.dist(xy, ball) for xy in their_robots]
    return lookup(table, place, relation([d for _, d in distances], theirs, conditions["near_m"]),
                  distance_class(mine, conditions),
                  ball_area(ball[0], field_length_m, conditions["area_ends"]))
    # END SOLUTION
