# Your exercise: write your code where it says YOUR CODE HERE; the rest is given.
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
    # YOUR CODE HERE
    return 0


def distance_class(distance_m: float, conditions: Mapping[str, float]) -> str:
    """``"possessed"``, ``"near"``, ``"middle"`` or ``"far"`` for a robot ``distance_m`` from
    the ball; the thresholds are ``conditions["possessed_m"]``, ``["near_m"]``, ``["middle_m"]``
    (each bound belongs to the nearer class)."""
    # YOUR CODE HERE
    return "far"


def relation(our_distances: Sequence[float], their_distances: Sequence[float],
             near_m: float) -> str:
    """Which team is near the ball, from each team's robots' distances to it (m)."""
    # YOUR CODE HERE
    return "neither"


def rank(number: int, distances: Sequence[tuple[int, float]]) -> int:
    """Rank of robot ``number`` among ``distances``, pairs (RoboNum, distance to the ball in m)
    that include ``number``: how many robots are nearer, a tie going to the lower RoboNum."""
    # YOUR CODE HERE
    return 0


def lookup(table: Mapping, rank_: int, relation_: str, distance: str, area: int) -> str:
    """The symbol in the table's ``"row"`` of rank ``rank_`` (the last rank for higher ones) and
    distance class ``distance``, column ``relation_``, area ``area``."""
    # YOUR CODE HERE
    return ""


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
    # YOUR CODE HERE
    return ""
