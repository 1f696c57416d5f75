"""Value of danger (Eqs. 17-20, Table 4) and defender placement (Fig. 19), scripted by hand.

Field: 2010 (goal line x = -3.025 m for our goal, goal 0.70 m wide, defense area quarter circles
of radius 0.5 m around (goal line, +-0.175 m), pushed out by 0.09 m -> radius 0.59 m).
Dividing points g_i = (-3.025, -0.35 + 0.0875 i), i = 0..8.
"""

import dataclasses
import math

import pytest

from framework.world.field import field_by_name
from solutions.danger import (
    defense_line_point,
    direct_lines,
    direct_reach,
    goal_dividing_points,
    goalkeeper_position,
    indirect_lines,
    indirect_reach,
    owner_of_ball,
    place_defenders,
    select_values,
)
from solutions.paper_parameters import danger_parameters

FIELD = field_by_name("ssl2010")
BALL = (-1.025, 0.0)         # 2 m in front of the goal centre
KEEPER = (-2.905, 0.0)       # 0.12 m in front of the goal centre
OPPONENT = (-2.025, 1.0)     # 1 m in front of the goal line, 1 m to the side


def test_table_4_is_transcribed():
    p = danger_parameters()
    assert p.goalkeeper_acceleration_mps2 == 2.627   # 2627 mm/s^2
    assert p.time_delay_s == 0.149
    assert p.shoot_speed_mps == 10.0
    assert p.pass_speed_mps == 5.0
    assert p.goal_points == 9 and p.defense_line_offset_m == 0.09


def test_dividing_points_split_the_mouth_in_eight():
    points = goal_dividing_points(FIELD)
    assert len(points) == 9
    assert points[0] == pytest.approx((-3.025, -0.35))
    assert points[1][1] - points[0][1] == pytest.approx(0.0875)
    assert points[8] == pytest.approx((-3.025, 0.35))
    assert goal_dividing_points(FIELD, our_goal_positive=True)[0][0] == pytest.approx(3.025)


def test_reach_of_eq_17_by_hand():
    # |keeper - ball| = 1.88 m; t_D = 1.88 / 10 - 0.149 = 0.039 s; r_D = 2.627 * 0.039^2 / 2
    # = 2.627 * 0.001521 / 2 = 0.0019978 m
    assert direct_reach(KEEPER, BALL) == pytest.approx(0.0019978335)
    # ball 1 m away: t_D = 0.1 - 0.149 < 0: no time to react
    assert direct_reach((0.0, 0.0), (1.0, 0.0)) == 0.0


def test_reach_of_eq_18_by_hand():
    # |ball - opp| = sqrt(1 + 1) = 1.414214 m -> / 5 m/s = 0.282843 s
    # |opp - keeper| = sqrt(0.88^2 + 1^2) = 1.332066 m -> / 10 m/s = 0.133207 s
    # t_In = 0.282843 + 0.133207 - 0.149 = 0.267049 s; r_In = 2.627 * 0.267049^2 / 2 = 0.093673 m
    assert indirect_reach(KEEPER, BALL, OPPONENT) == pytest.approx(0.093673, abs=1e-6)


def test_direct_lines_by_hand():
    # reach = r_D + body 0.109 = 0.110998 m. Distance from the keeper to line ball -> g_i:
    # i = 4: 0 (covered); i = 3, 5: 0.082171 (covered); i = 2, 6: 0.163874 (open); i = 0: 0.324075.
    lines = direct_lines(BALL, KEEPER, FIELD)
    assert [line.covered for line in lines] == [False, False, False, True, True, True,
                                                False, False, False]
    # alpha_i = p / |ball - g_i| with p = 1: i = 0: 1 / sqrt(2^2 + 0.35^2) = 1 / 2.030394
    assert lines[0].value == pytest.approx(0.492515, abs=1e-6)
    assert lines[2].value == pytest.approx(1 / math.sqrt(4 + 0.175 ** 2))   # 0.498097
    assert lines[4].value == 0.0


def test_indirect_lines_by_hand():
    # reach = r_In + 0.109 = 0.202673 m; keeper to line opp -> g_i: i = 5: 0.145521 (covered),
    # i = 6: 0.212191 (open). beta_6 = 0.8 / |opp - g_6| = 0.8 / sqrt(1 + 0.825^2) = 0.617099
    lines = indirect_lines(BALL, KEEPER, [(-1.0, 0.0), OPPONENT], owner_index=0, field=FIELD)
    assert list(lines) == [1]  # the ball owner (index 0) shoots directly, it has no indirect line
    covered = [line.covered for line in lines[1]]
    assert covered == [True] * 6 + [False] * 3
    assert lines[1][6].value == pytest.approx(0.617099, abs=1e-6)
    assert lines[1][8].value == pytest.approx(0.8 / math.sqrt(1 + 0.65 ** 2))  # 0.670755


def test_selection_and_placement_scripted_situation():
    # gamma: max alpha = i=2 (0.498097; i=6 ties, the lower i wins); min alpha over open lines =
    # i=0 (0.492515); median of opp 1's beta = sorted [0 x6, 0.617, 0.644, 0.671][4] = 0 (i=4).
    lines = select_values(direct_lines(BALL, KEEPER, FIELD),
                          indirect_lines(BALL, KEEPER, [(-1.0, 0.0), OPPONENT], 0, FIELD))
    assert [(line.kind, line.goal_index) for line in lines] == [
        ("direct", 2), ("direct", 0), ("indirect", 4)]
    assert lines[2].value == 0.0
    # places: line ball -> g_2 from (depth 0, y -0.175) along (2, 0.175)/2.007642: it leaves the
    # grown area through its straight part, depth 0.59: y = -0.175 + 0.59 * 0.175 / 2 = -0.123375
    # -> (-3.025 + 0.59, -0.123375) = (-2.435, -0.123375).
    # line ball -> g_0 from (0, -0.35) along (0.985030, 0.172380): leaves the quarter circle
    # around (0, -0.175): s = 0.030167 + sqrt(0.030167^2 + 0.317475) = 0.594423 -> depth 0.585524,
    # y = -0.247533 -> (-2.439476, -0.247533).
    defenders = [(-2.5, 0.5), (-2.5, -0.5)]
    placed = place_defenders(BALL, KEEPER, [(-1.0, 0.0), OPPONENT], defenders, 0, FIELD)
    # highest value first: spot (-2.435, -0.1234) is 0.6268 m from defender 0, 0.3822 m from
    # defender 1 -> defender 1; the other spot goes to defender 0, the one left.
    assert [p.defender_index for p in placed] == [1, 0]
    assert placed[0].position == pytest.approx((-2.435, -0.123375), abs=1e-6)
    assert placed[1].position == pytest.approx((-2.439476, -0.247533), abs=1e-6)
    assert math.hypot(placed[1].position[0] + 3.025, placed[1].position[1] + 0.175) == \
        pytest.approx(0.59)


def test_without_goalkeeper_the_indirect_shot_ranks_first():
    # no keeper: nothing covered. Ball at the centre: alpha_i = 1 / |(0,0) - g_i| ~ 0.33.
    # Opponent at depth 1, y 1: beta_i = 0.8 / dist; the median is i = 4 (y = 0):
    # 0.8 / sqrt(2) = 0.565685 > max alpha = 1 / 3.025 = 0.330579.
    placed = place_defenders((0.0, 0.0), None, [(0.1, 0.0), OPPONENT], [(-2.0, 0.0)],
                             owner_index=0, field=FIELD)
    assert len(placed) == 1
    line = placed[0].line
    assert (line.kind, line.goal_index, line.opponent_index) == ("indirect", 4, 1)
    assert line.value == pytest.approx(0.4 * math.sqrt(2))
    # from (depth 0, y 0) along (1, 1)/sqrt 2 the ray leaves the quarter circle around
    # (0, 0.175) of radius 0.59: s = 0.1237437 + sqrt(0.1237437^2 + 0.317475) = 0.7006211
    # -> depth = y = 0.7006211 / sqrt 2 = 0.495414 -> (-3.025 + 0.495414, 0.495414)
    assert placed[0].position == pytest.approx((-2.529586, 0.495414), abs=1e-6)


def test_a_line_covered_by_the_keeper_is_worth_zero():
    lines = direct_lines((-1.0, 0.3), (-2.9, 0.2), FIELD)
    assert any(line.covered for line in lines) and not all(line.covered for line in lines)
    for line in lines:
        assert (line.value == 0.0) == line.covered
    # a keeper standing on the ball's line to g_4 always covers it
    keeper = (-2.0, 0.0)
    assert direct_lines((-1.0, 0.0), keeper, FIELD)[4].covered


def test_moving_the_ball_closer_raises_alpha():
    far = direct_lines((0.0, 0.8), None, FIELD)
    near = direct_lines((-1.5, 0.8), None, FIELD)
    assert all(n.value > f.value for n, f in zip(near, far))


def test_rectangular_defense_area_grows_by_the_offset():
    field = field_by_name("division_b")
    line = direct_lines((0.0, 0.0), None, field)[4]   # straight down the middle
    # goal line x = -4.5; area depth 1.0 + 0.09 -> x = -3.41
    assert defense_line_point(line, field) == pytest.approx((-3.41, 0.0))


def test_our_goal_on_the_positive_side_mirrors():
    # the scripted situation reflected in the y axis (x -> -x)
    mirror = place_defenders((1.025, 0.0), (2.905, 0.0), [(1.0, 0.0), (2.025, 1.0)],
                             [(2.5, 0.5), (2.5, -0.5)], 0, FIELD, our_goal_positive=True)
    assert [p.defender_index for p in mirror] == [1, 0]
    assert mirror[0].position == pytest.approx((2.435, -0.123375), abs=1e-6)


def test_goalkeeper_stands_on_the_bisector():
    # ball straight in front: bisector is the centre line -> (-3.025 + 0.12, 0)
    position, heading = goalkeeper_position((0.0, 0.0), FIELD)
    assert position == pytest.approx((-2.905, 0.0)) and heading == pytest.approx(0.0)
    # ball at (-2.025, 1.0): distances to the posts: sqrt(1 + 1.35^2) = 1.680030 and
    # sqrt(1 + 0.65^2) = 1.192686; D = -0.35 + 0.7 * 1.680030 / 2.872716 = 0.059375;
    # at depth 0.12 (fraction 0.88 of the way from the ball): y = 1 + 0.88 (0.059375 - 1) = 0.172250
    position, _ = goalkeeper_position((-2.025, 1.0), FIELD)
    assert position == pytest.approx((-2.905, 0.172250), abs=1e-6)
    # ball behind the goalkeeper's line, far to the side: keep between the posts
    position, _ = goalkeeper_position((-3.0, -1.5), FIELD)
    assert position[1] == pytest.approx(-0.35)


def test_owner_is_the_nearest_opponent_within_reach():
    assert owner_of_ball((0.0, 0.0), [(1.0, 0.0), (0.1, 0.0)]) == 1
    assert owner_of_ball((0.0, 0.0), [(1.0, 0.0)]) is None
    assert owner_of_ball((0.0, 0.0), []) is None


def test_paper_exact_rule_without_the_keepers_body():
    params = dataclasses.replace(danger_parameters(), goalkeeper_block_radius_m=0.0)
    lines = direct_lines(BALL, KEEPER, FIELD, params=params)
    # r_D = 0.0019978 m: only the line straight through the keeper (i = 4) is covered
    assert [line.covered for line in lines] == [i == 4 for i in range(9)]


def test_seven_values_with_five_opponents_and_no_owner():
    opponents = [(-1.0, 1.5), (-1.5, -1.0), (0.0, 0.5), (-2.0, 0.8), (-0.5, -1.5)]
    direct = direct_lines((0.5, 0.2), KEEPER, FIELD)
    indirect = indirect_lines((0.5, 0.2), KEEPER, opponents, None, FIELD)
    selected = select_values(direct, indirect)
    assert len(selected) == 7
    assert [line.opponent_index for line in selected[2:]] == [0, 1, 2, 3, 4]
    # each median is the fifth smallest of its nine values
    for line in selected[2:]:
        values = sorted(other.value for other in indirect[line.opponent_index])
        assert line.value == values[4]
    # with an owner, its line set is left out: six values
    assert len(select_values(direct, indirect_lines((0.5, 0.2), KEEPER, opponents, 2, FIELD))) == 6


def test_owner_index_out_of_range_is_refused():
    with pytest.raises(ValueError, match="owner_index 3"):
        place_defenders(BALL, KEEPER, [OPPONENT], [(-2.5, 0.0)], owner_index=3)
