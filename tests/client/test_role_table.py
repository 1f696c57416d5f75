"""The role layer: every cell of the role table against the paper's text, the reference team's
four conditions (solutions/role_assignment.py, as the client calls them) by hand-computed
positions, whole situations looked up end to end, the hysteresis around the team's conditions,
the framework's simple stand-ins and faulty condition functions."""

import pytest

from framework.client.geometry import Vec2
from framework.client.role_table import (
    SIMPLE_CONDITIONS,
    TABLE_FILE,
    ConditionCaller,
    Distance,
    Relation,
    RoleFunctions,
    RoleMemory,
    RoleTableConfig,
    load_role_table,
    ranking,
    remembered_conditions,
    role_table,
)
from framework.client.role_table import assign_role as framework_assign_role
from framework.client.role_table import assign_role_with_memory as framework_with_memory
from framework.world.field import field_by_name
from solutions import role_assignment
from tests.paths import REPOSITORY

REFERENCE = RoleFunctions(role_assignment.ball_area, role_assignment.distance_class,
                          role_assignment.relation, role_assignment.rank)
"""The reference team's conditions, as its team.toml names them."""


def reference_caller() -> ConditionCaller:
    return ConditionCaller(REFERENCE, role_table().config)


def assign_role(*args, **kwargs):
    """The framework's role assignment with the reference team's conditions."""
    return framework_assign_role(*args, **kwargs, conditions=reference_caller())


def assign_role_with_memory(*args):
    return framework_with_memory(*args, conditions=reference_caller())

# Table 2 as the paper's text extraction gives it (shared/seeds/000_8386815807bed648.txt, the
# 21 lines after "Rank Relation Position Distance"), tabs written as spaces, copied verbatim.
PAPER_ROWS = """\
1 possessed AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1 AT1
near BG AT1 AT1 AT1 AT1 AT1 BG AT1 AT1 AT1 AT1 AT1 BG BG BG BG BG BG BG BG BG BG BG BG
middle BG BG BG BG BG AT1 BG BG BG BG BG AT1 BG BG BG BG BG BG BG BG BG BG BG BG
2 far BG BG BG BG AT1 BG BG BG BG BG AT1 BG BG BG BG BG BG BG BG BG BG BG BG
possessed AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 GD GD AT2 AT2 AT2 AT2
near PC PC PC AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 GD PC AT2 AT2 AT2 AT2 GD GD AT2 AT2 AT2 AT2
3 middle GD GD GD AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 GD GD GD AT2 AT2 AT2 GD GD GD AT2 AT2 AT2
far GD GD GD AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 AT2 GD GD GD AT2 AT2 AT2 GD GD GD AT2 AT2 AT2
possessed GD GD GD PW2 PC PC GD GD GD PW2 PC PC GD GD GD PC PC PC GD GD GD GD PW2 PC
4 near GD GD GD PW2 PC PC GD GD GD PW2 PC PC GD GD GD PC PC PC GD GD GD GD PW2 PC
middle GD GD GD PW2 PC PC GD GD GD PW2 PC PC GD GD GD PC PC PC GD GD GD GD PW2 PC
far GD GD GD PW2 PC PC GD GD GD PW2 PC PC GD GD GD PC PC PC GD GD GD GD PW2 PC
5 possessed PW2 PW1 GD GD GD GD PW2 PW1 PW2 GD GD GD PW2 GD GD GD GD GD PW2 GD GD GD GD GD
near PW2 PW1 PW2 GD GD GD PW2 PW1 PW2 GD GD GD PW2 GD GD GD GD GD PW2 GD GD GD GD GD
middle PW2 PW1 PW2 GD GD GD PW2 PW1 PW2 GD GD GD PW2 PC GD GD GD GD PW2 PW1 PW2 GD GD GD
5 far PW2 PW1 PW2 GD GD GD PW2 PW1 PW2 GD GD GD PW2 PC GD GD GD GD PW2 PW1 PW2 GD GD GD
possessed PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 GD GD GD GD GD
near PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 GD GD GD GD GD
5 middle PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD
far PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD
possessed PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD PW2 PW2 PW2 GD GD GD
"""
# The course team's shared folder lies beside the checkout; a clone elsewhere (CI) has no seed.
SEED = REPOSITORY.parent / "shared" / "seeds" / "000_8386815807bed648.txt"
SYMBOLS = {"AT1", "AT2", "BG", "PC", "PW1", "PW2", "GD"}


def paper_cells():
    """The 480 cells read straight from PAPER_ROWS with the reading documented in
    role_table.toml: 20 rows (the 21st dropped), a blank first cell filled in rows 4 and 5."""
    rows = []
    for line in PAPER_ROWS.splitlines():
        rows.append([word for word in line.split() if word in SYMBOLS])
    assert len(rows) == 21
    assert rows[20] == rows[19]                 # the dropped row repeats the one before it
    rows = rows[:20]
    assert [len(r) for r in rows].count(23) == 2 and len(rows[3]) == len(rows[4]) == 23
    rows[3] = ["BG"] + rows[3]
    rows[4] = ["AT2"] + rows[4]
    cells = {}
    for index, row in enumerate(rows):
        rank, distance = divmod(index, 4)
        for column, symbol in enumerate(row):
            relation, area = divmod(column, 6)
            cells[(rank, list(Relation)[relation], list(Distance)[distance], area)] = symbol
    return cells


def test_the_copied_rows_are_the_seed_text():
    if not SEED.exists():
        pytest.skip("the seed paper's text is not beside this checkout")
    lines = SEED.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("1\tpossessed\tAT1"))
    seed_rows = [" ".join(lines[start + k].split()) for k in range(21)]
    assert seed_rows == PAPER_ROWS.splitlines()


def test_every_cell_of_the_data_file_matches_the_paper():
    expected = paper_cells()
    table = role_table()
    assert len(table.cells) == len(expected) == 480
    differences = [key for key in expected if table.cells[key] != expected[key]]
    assert differences == []


def test_the_two_repaired_rows_equal_their_neighbours_as_the_header_claims():
    table = role_table()
    for relation in Relation:
        for area in range(6):
            assert (table.cells[(0, relation, Distance.FAR, area)]
                    == table.cells[(0, relation, Distance.MIDDLE, area)])
    assert [table.cells[(1, Relation.BOTH, Distance.POSSESSED, a)] for a in range(6)] == [
        "GD", "GD", "AT2", "AT2", "AT2", "AT2"]


def test_symbols_are_table_3_plus_the_goalkeeper():
    assert set(role_table().symbols) == SYMBOLS | {"GK"}
    assert role_table().symbols["PC"] == "PassCutter"


CONFIG = RoleTableConfig()
LENGTH = field_by_name().length_m   # 6.05 m


@pytest.mark.parametrize("x, area", [
    (-2.9, 0),      # (−2.9 + 3.025) / 6.05 = 0.021
    (-2.0, 1),      # 1.025 / 6.05 = 0.1694 >= 1/6: the first band is 1.008 m long
    (-1.02, 1),     # 2.005 / 6.05 = 0.3314 < 1/3
    (-1.0, 2),      # 2.025 / 6.05 = 0.3347 > 1/3
    (-0.01, 2),     # 0.4983
    (0.0, 3),       # exactly one half: the band that begins there
    (2.5, 5),       # 0.9132
    (3.2, 5),       # beyond their goal line: the end band
    (-3.2, 0),
])
def test_ball_area_by_hand(x, area):
    assert ConditionCaller(REFERENCE, CONFIG).area(x, LENGTH) == area


@pytest.mark.parametrize("distance, expected", [
    (0.0, Distance.POSSESSED), (0.13, Distance.POSSESSED), (0.1301, Distance.NEAR),
    (0.5, Distance.NEAR), (0.51, Distance.MIDDLE), (1.5, Distance.MIDDLE),
    (1.51, Distance.FAR), (9.0, Distance.FAR)])
def test_distance_classes(distance, expected):
    assert ConditionCaller(REFERENCE, CONFIG).distance(distance) is expected


def test_relations():
    relation = ConditionCaller(REFERENCE, CONFIG).relation
    assert relation([0.6, 2.0], [0.7], 0.5) is Relation.NEITHER
    assert relation([0.5, 2.0], [0.7], 0.5) is Relation.OURS
    assert relation([0.6], [0.2, 3.0], 0.5) is Relation.THEIRS
    assert relation([0.1], [0.2], 0.5) is Relation.BOTH
    assert relation([], [], 0.5) is Relation.NEITHER


def test_ranks_break_ties_by_the_lower_number():
    distances = ((2, 1.0), (3, 0.5), (4, 1.0), (5, 0.2))
    rank = ConditionCaller(REFERENCE, CONFIG).rank
    assert [rank(n, distances) for n in (5, 3, 2, 4)] == [0, 1, 2, 3]


def test_the_team_functions_get_plain_data():
    seen = {}

    def record(name, answer):
        def function(*args):
            seen[name] = args
            return answer
        return function

    caller = ConditionCaller(RoleFunctions(record("area", 2), record("distance", "near"),
                                           record("relation", "ours"), record("rank", 1)),
                             CONFIG)
    assert caller.area(0.25, LENGTH) == 2 and caller.distance(0.3) is Distance.NEAR
    assert caller.relation([0.4], [1.0], 0.5) is Relation.OURS
    assert caller.rank(3, [(2, 0.5), (3, 0.7)]) == 1
    assert seen["area"] == (0.25, LENGTH, CONFIG.area_ends)
    assert seen["distance"][0] == 0.3 and dict(seen["distance"][1]) == {
        "possessed_m": 0.13, "near_m": 0.50, "middle_m": 1.50}
    assert seen["relation"] == ((0.4,), (1.0,), 0.5)
    assert seen["rank"] == (3, ((2, 0.5), (3, 0.7)))


@pytest.mark.parametrize("broken", [
    RoleFunctions(lambda *a: 1 / 0, lambda *a: 1 / 0, lambda *a: 1 / 0, lambda *a: 1 / 0),
    RoleFunctions(lambda *a: 6, lambda *a: "close", lambda *a: None, lambda *a: 9),
    RoleFunctions(lambda *a: True, lambda *a: 0, lambda *a: "Ours", lambda *a: 0.0),
])
def test_faulty_conditions_are_reported_and_replaced_by_the_simple_ones(broken):
    reports = []
    caller = ConditionCaller(broken, role_table().config, reports.append)
    symbol, conditions = framework_assign_role(2, True, BALL, OURS, THEIRS, LENGTH,
                                               role_table(), 1, caller)
    assert (conditions.rank, conditions.relation, conditions.distance, conditions.area) == (
        0, Relation.NEITHER, Distance.FAR, 0)
    assert symbol == role_table().cells[(0, Relation.NEITHER, Distance.FAR, 0)]
    assert caller.faults == len(reports) >= 4
    assert all("Fix " in report for report in reports)


def test_without_a_role_table_section_every_field_player_has_rank_0_in_area_0():
    symbols = set()
    for number in (2, 3, 4, 5):
        symbol, conditions = framework_assign_role(number, True, BALL, OURS, THEIRS, LENGTH,
                                                   role_table(), 1)
        assert (conditions.rank, conditions.area) == (0, 0)
        symbols.add(symbol)
    assert len(symbols) == 1
    assert SIMPLE_CONDITIONS == RoleFunctions()


# A situation worked out by hand: ball at (2.5, 0), area 5. Ours: GK 1 on its line; 2 at
# (2.4, 0) is 0.1 m away (possessed, rank 0); 3 at (1.0, 0) 1.5 m (middle, rank 1); 4 at
# (0, 1) sqrt(2.5² + 1) = 2.69 m (far, rank 2); 5 at (-1, 0) 3.5 m (far, rank 3). Theirs: one
# at (2.5, 0.45), 0.45 m: near. Both teams are near. From the paper's rows: rank 1 (paper's 1)
# possessed/both/5 = AT1; rank 2 middle/both/5 = AT2; rank 3 far/both/5 = PC; rank 4
# far/both/5 = GD.
BALL = Vec2(2.5, 0.0)
OURS = {1: Vec2(-2.9, 0.0), 2: Vec2(2.4, 0.0), 3: Vec2(1.0, 0.0), 4: Vec2(0.0, 1.0),
        5: Vec2(-1.0, 0.0)}
THEIRS = [Vec2(2.5, 0.45), Vec2(-2.0, 1.0)]


@pytest.mark.parametrize("number, in_play, expected", [
    (1, True, "GK"), (2, True, "AT1"), (3, True, "AT2"), (4, True, "PC"), (5, True, "GD"),
    # not in play: by rank only (AT1, AT2, GD, GD)
    (1, False, "GK"), (2, False, "AT1"), (3, False, "AT2"), (4, False, "GD"), (5, False, "GD"),
])
def test_a_hand_worked_situation(number, in_play, expected):
    symbol, conditions = assign_role(number, in_play, BALL, OURS, THEIRS, LENGTH, role_table(),
                                     goalkeeper=1)
    assert symbol == expected
    if number == 4:
        assert (conditions.rank, conditions.relation, conditions.distance, conditions.area) == (
            2, Relation.BOTH, Distance.FAR, 5)


def test_ball_by_our_goal_with_nobody_near_sends_the_nearest_to_get_it():
    # ball (-2.6, 0.5): area 0 (0.425 / 6.05 = 0.07); robot 2 at (-2.0, 0.5) is 0.6 m away
    # (middle); the goalkeeper at (-2.9, 0) is 0.58 m away: nobody is within 0.5 m -> neither.
    # Paper: rank 1, middle, both teams far, area 0 = BG.
    ours = {1: Vec2(-2.9, 0.0), 2: Vec2(-2.0, 0.5), 3: Vec2(0.0, 0.0)}
    symbol, conditions = assign_role(2, True, Vec2(-2.6, 0.5), ours, [Vec2(2.0, 0.0)], LENGTH,
                                     role_table(), goalkeeper=1)
    assert (conditions.relation, conditions.distance, conditions.area) == (
        Relation.NEITHER, Distance.MIDDLE, 0)
    assert symbol == "BG"


def test_a_broken_table_file_is_refused_with_the_row_named(tmp_path):
    text = TABLE_FILE.read_text()
    broken = tmp_path / "table.toml"
    broken.write_text(text.replace('neither = ["BG", "AT1"', 'neither = ["BGG", "AT1"', 1))
    with pytest.raises(ValueError, match=r"row\]\] number 2 neither\[0\]: unknown role symbol "
                                         r"'BGG'; did you mean 'BG'"):
        load_role_table(broken)
    broken.write_text(text.replace("near_m = 0.50", "near_m = 2.0"))
    with pytest.raises(ValueError, match="possessed_m < near_m < middle_m"):
        load_role_table(broken)


# --- hysteresis: scripted sequences of frames, roles worked out by hand ------------------------
#
# The margins of role_table.toml [conditions]: rank 0.10 m, classes 0.015 / 0.05 / 0.10 m at
# possessed_m / near_m / middle_m (0.13 / 0.50 / 1.50 m), area 0.10 m. Field 6.05 m, goalkeeper
# 1 on its line (3.4 m or more from the balls below), one opponent far away.

KEEPER = Vec2(-2.9, 0.0)
FAR_OPPONENT = [Vec2(3.0, -1.9)]


def play_frames(number, frames, memory=True):
    """The role symbols of robot ``number`` over ``frames`` (pairs: ball, our positions) with
    the role layer's memory (as the client runs it) or read afresh each frame."""
    table, kept, symbols = role_table(), RoleMemory(), []
    for ball, ours in frames:
        symbol, _, new = assign_role_with_memory(number, True, ball, {1: KEEPER, **ours},
                                                 FAR_OPPONENT, LENGTH, table, 1,
                                                 kept if memory else RoleMemory())
        kept = new
        symbols.append(symbol)
    return symbols


def test_the_margins_are_read_from_the_table_file():
    config = role_table().config
    assert config.rank_margin_m == 0.10
    assert config.class_margins_m == (0.015, 0.05, 0.10)
    assert config.area_margin_m == 0.10


def test_a_robot_keeps_its_rank_unless_another_is_nearer_by_the_margin():
    # Ball (0.5, 0): area 3 (3.525 / 6.05 = 0.583). Robot 2 at (0.5, d2), robot 3 at
    # (0.5, -d3): both 0.5-1.5 m away (middle), nobody within 0.5 m (neither). Table: rank 0
    # middle neither area 3 = BG, rank 1 = AT2.
    #   d2    d3   | fresh: nearer  | kept: rank 0 is ...
    #  0.80  0.85  |   2 -> BG      | 2 (first frame)            BG
    #  0.85  0.80  |   3 -> AT2     | 2: 3 nearer by 0.05 < 0.10 BG
    #  0.84  0.78  |   3 -> AT2     | 2: by 0.06                 BG
    #  0.90  0.79  |   3 -> AT2     | 3: by 0.11 > 0.10          AT2
    #  0.82  0.86  |   2 -> BG      | 3: 2 nearer by 0.04        AT2
    ball = Vec2(0.5, 0.0)
    frames = [(ball, {2: Vec2(0.5, d2), 3: Vec2(0.5, -d3)}) for d2, d3 in
              [(0.80, 0.85), (0.85, 0.80), (0.84, 0.78), (0.90, 0.79), (0.82, 0.86)]]
    assert play_frames(2, frames) == ["BG", "BG", "BG", "AT2", "AT2"]
    assert play_frames(3, frames) == ["AT2", "AT2", "AT2", "BG", "BG"]
    assert play_frames(2, frames, memory=False) == ["BG", "AT2", "AT2", "AT2", "BG"]


def test_a_distance_class_and_the_relation_change_only_past_the_margin():
    # One field player, robot 2 at (0.5, d), ball (0.5, 0), area 3; rank 0. Near (<= 0.50 m)
    # also makes our team near (relation "ours"): rank 0 near ours area 3 = AT1; middle and
    # nobody near (neither) = BG. With the memory, near lasts until d > 0.55 and comes back
    # once d <= 0.45:
    #   d:      0.48  0.53  0.54  0.56  0.47  0.44
    #   fresh:  AT1   BG    BG    BG    AT1   AT1
    #   kept:   AT1   AT1   AT1   BG    BG    AT1
    frames = [(Vec2(0.5, 0.0), {2: Vec2(0.5, d)}) for d in (0.48, 0.53, 0.54, 0.56, 0.47, 0.44)]
    assert play_frames(2, frames) == ["AT1", "AT1", "AT1", "BG", "BG", "AT1"]
    assert play_frames(2, frames, memory=False) == ["AT1", "BG", "BG", "BG", "AT1", "AT1"]


def test_the_ball_area_changes_only_past_the_margin():
    # Area 4 ends at f = 0.8333, x = 0.8333 * 6.05 - 3.025 = 2.0165 m; the margin 0.10 m. Robot 2
    # 1.0 m beside the ball (middle, neither): rank 0 middle neither = BG in area 4, AT1 in 5.
    #   ball x:  1.98  2.03  2.10  2.13  1.95  1.90
    #   fresh:   4     5     5     5     4     4
    #   kept:    4     4     4     5     5     4      (4 until x > 2.1165, 5 until x < 1.9165)
    frames = [(Vec2(x, 0.0), {2: Vec2(x, 1.0)}) for x in (1.98, 2.03, 2.10, 2.13, 1.95, 1.90)]
    assert play_frames(2, frames) == ["BG", "BG", "BG", "AT1", "AT1", "BG"]
    assert play_frames(2, frames, memory=False) == ["BG", "AT1", "AT1", "AT1", "BG", "BG"]


def test_the_hysteresis_follows_the_teams_own_boundaries_not_the_tables():
    # A team whose areas end at x = 0 (area 2 behind the halfway line, area 3 in front) and
    # whose "near" ends at 1.0 m, far from the table's 2.0165 m and 0.50 m: the framework keeps
    # an area or class only by asking the team's functions again at the ball (or distance)
    # moved back by the margin (area 0.10 m, near/middle 0.05 m), so the margins sit around the
    # team's boundaries. Worked by hand:
    #   ball x:  -0.05  0.05  0.09  0.11  -0.05  -0.11
    #   fresh:    2     3     3     3      2      2
    #   kept:     2     2     2     3      3      2      (x - 0.10 < 0 keeps 2; x + 0.10 > 0 keeps 3)
    def area(ball_x_m, field_length_m, area_ends):
        return 2 if ball_x_m < 0.0 else 3

    def distance(distance_m, thresholds):
        return "near" if distance_m <= 1.0 else "middle"

    config = role_table().config
    caller = ConditionCaller(RoleFunctions(area, distance), config)
    memory, areas = RoleMemory(), []
    for x in (-0.05, 0.05, 0.09, 0.11, -0.05, -0.11):
        found, memory = remembered_conditions(2, Vec2(x, 0.0), {2: Vec2(x, 3.0)}, [], LENGTH,
                                              caller, None, memory)
        areas.append(found.area)
    assert areas == [2, 2, 2, 3, 3, 2]
    #   d:       0.98  1.03  1.06  0.97  0.94
    #   fresh:   near  mid   mid   near  near
    #   kept:    near  near  mid   mid   near   (d - 0.05 <= 1.0 keeps near; d + 0.05 > 1.0 mid)
    memory, classes = RoleMemory(), []
    for d in (0.98, 1.03, 1.06, 0.97, 0.94):
        found, memory = remembered_conditions(2, Vec2(0.0, 0.0), {2: Vec2(0.0, d)}, [], LENGTH,
                                              caller, None, memory)
        classes.append(found.distance.value)
    assert classes == ["near", "near", "middle", "middle", "near"]
    assert caller.faults == 0


def test_with_no_memory_the_conditions_are_the_plain_ones():
    for number in OURS:
        plain = assign_role(number, True, BALL, OURS, THEIRS, LENGTH, role_table(), 1)
        kept = assign_role_with_memory(number, True, BALL, OURS, THEIRS, LENGTH, role_table(), 1)
        assert kept[:2] == plain


def test_the_ranking_keeps_close_robots_in_their_order_and_places_newcomers_by_rank():
    distances = {2: 1.0, 3: 0.95, 4: 0.5, 5: 1.02}
    fresh = {4: 0, 3: 1, 2: 2, 5: 3}      # the team's ranks: by distance
    # 3 is within 0.1 of 2 (stays behind it); 4 is 0.5 nearer than both (goes first); 5 is new
    assert ranking(distances, fresh, (2, 3, 4), 0.1) == (4, 2, 3, 5)
    assert ranking(distances, fresh) == (4, 3, 2, 5)
    assert ranking({2: 1.0, 3: 1.0}, {2: 0, 3: 1}) == (2, 3)


def test_the_ranking_follows_the_teams_ranks_not_the_distances():
    distances = {2: 0.2, 3: 3.0}
    assert ranking(distances, {2: 1, 3: 0}) == (3, 2)
    # with a memory the framework only keeps the old order; it never overrules the team's ranks
    assert ranking(distances, {2: 0, 3: 0}, (3, 2), 0.1) == (3, 2)


def test_margins_that_would_swallow_a_class_are_refused(tmp_path):
    text = TABLE_FILE.read_text()
    broken = tmp_path / "table.toml"
    broken.write_text(text.replace("class_margins_m = [0.015, 0.05, 0.10]",
                                   "class_margins_m = [0.2, 0.05, 0.10]"))
    with pytest.raises(ValueError, match="possessed_m - class_margins_m"):
        load_role_table(broken)
    broken.write_text(text.replace("rank_margin_m = 0.10", "rank_margin_m = -0.1"))
    with pytest.raises(ValueError, match="metres >= 0"):
        load_role_table(broken)
