"""Value of safety (section 6.3, Eq. 16), small cases computed by hand."""

import math

import pytest

from framework.world.field import field_by_name
from solutions.safety import (
    best_course,
    best_reflective_course,
    goal_mouth_targets,
    goal_posts,
    perpendicular_foot,
    reflective_course_safety,
    value_of_safety,
)


def test_feet_and_perpendiculars_by_hand():
    # course along +x from (0, 0) to (4, 0); obstacle (1, 2): foot (1, 0), A = 1, B = 2
    assert perpendicular_foot((0, 0), (4, 0), (1, 2)) == pytest.approx((1.0, 2.0))
    # diagonal course (0,0) -> (3,3); obstacle (2,0): A = (2*3 + 0*3)/|(3,3)| = 6/4.2426 = 1.41421,
    # B = |2*3 - 0*3| / 4.2426 = 1.41421
    assert perpendicular_foot((0, 0), (3, 3), (2, 0)) == pytest.approx((math.sqrt(2), math.sqrt(2)))


def test_value_is_the_smallest_ratio():
    # obstacles (1, 2): 2/1 = 2.0; (3, -0.6): 0.6/3 = 0.2; (2, 1): 1/2 = 0.5 -> alpha = 0.2
    alpha = value_of_safety((0, 0), (4, 0), [(1, 2), (3, -0.6), (2, 1)])
    assert alpha == pytest.approx(0.2)


def test_obstacles_off_the_segment_do_not_count():
    # (-1, 0.1) is behind P (A = -1), (5, 0.1) beyond Q (A = 5 > 4): both ignored
    assert value_of_safety((0, 0), (4, 0), [(-1, 0.1), (5, 0.1)]) == math.inf
    # add (2, 0.5): 0.5 / 2 = 0.25
    assert value_of_safety((0, 0), (4, 0), [(-1, 0.1), (5, 0.1), (2, 0.5)]) == pytest.approx(0.25)


def test_obstacle_on_the_line_gives_zero():
    assert value_of_safety((1, 1), (1, 5), [(1, 3)]) == 0.0


def test_value_is_independent_of_the_frame():
    # the case above rotated by 90 deg and shifted by (10, -3): same ratios, same alpha = 0.2
    def move(p):
        return (10 - p[1], -3 + p[0])
    obstacles = [move(p) for p in [(1, 2), (3, -0.6), (2, 1)]]
    assert value_of_safety(move((0, 0)), move((4, 0)), obstacles) == pytest.approx(0.2)


def test_reflective_course_is_the_sum_of_both_segments():
    # P (0,0) -> R (2,0) -> Q (2,3); obstacles (1, 0.5) and (2.4, 2)
    # segment PR: (1, 0.5): A = 1, B = 0.5 -> 0.5; (2.4, 2): A = 2.4 > 2, ignored. alpha1 = 0.5
    # segment RQ (along +y from (2,0)): (1, 0.5): A = 0.5, B = 1 -> 2.0; (2.4, 2): A = 2, B = 0.4
    #   -> 0.2. alpha2 = 0.2. Total 0.7.
    total = reflective_course_safety((0, 0), (2, 0), (2, 3), [(1, 0.5), (2.4, 2)])
    assert total == pytest.approx(0.7)


def test_best_course_picks_the_freest_receiver():
    # receivers (3, 0) and (0, 3) from (0,0); obstacle (2, 0.2): for (3,0) A=2, B=0.2 -> 0.1;
    # for (0,3) A = 0.2, B = 2 -> 10. The second receiver is safer.
    choice = best_course((0, 0), [(3, 0), (0, 3)], [(2, 0.2)])
    assert choice.index == 1 and choice.target == (0, 3)
    assert choice.safety == pytest.approx(10.0)
    with pytest.raises(ValueError, match="at least one target"):
        best_course((0, 0), [], [])


def test_zero_length_course_is_refused():
    with pytest.raises(ValueError, match="zero length"):
        value_of_safety((1, 1), (1, 1), [])


def test_goal_posts_and_aiming_points_of_the_2010_field():
    field = field_by_name("ssl2010")
    assert goal_posts(field) == ((3.025, -0.35), (3.025, 0.35))
    points = goal_mouth_targets(field, positive_side=False, count=3, post_margin_m=0.05)
    expected = [(-3.025, -0.3), (-3.025, 0.0), (-3.025, 0.3)]
    assert [c for p in points for c in p] == pytest.approx([c for p in expected for c in p])


def test_shot_avoids_the_goalkeeper_side():
    field = field_by_name("ssl2010")
    # ball at (2, 0); goalkeeper at (2.9, 0.1) covers the left half; posts count as obstacles
    obstacles = [(2.9, 0.1), *goal_posts(field)]
    choice = best_course((2.0, 0.0), goal_mouth_targets(field), obstacles)
    assert choice.target[1] < 0.0


def test_best_reflective_course_sums_both_segments():
    # P (0,0), Q (4,0); obstacles (2, 0.3) and (3, 1.0).
    # via R1 = (2, 1): PR1 along (2,1)/sqrt5: (2,0.3): A = 4.3/2.236068 = 1.923018,
    #   B = |2*1 - 0.3*2|/2.236068 = 0.626099 -> 1.4/4.3 = 0.325581;
    #   (3,1): A = 7/2.236 = 3.130495 > |PR1| = 2.236, ignored.
    #   R1Q along (2,-1)/sqrt5 from (2,1): (2,0.3): A = (0*2 + (-0.7)(-1))/2.236 = 0.313050,
    #   B = |0*(-1) - (-0.7)*2|/2.236 = 0.626099 -> 2.0; (3,1): A = 2/2.236 = 0.894427,
    #   B = |1*(-1) - 0*2|/2.236 = 0.447214 -> 0.5. Total 0.325581 + 0.5 = 0.825581.
    # via R2 = (2, -1): PR2: (2,0.3): A = (4 - 0.3)/2.236 = 1.654705,
    #   B = |2*(-1) - 0.3*2|/2.236 = 1.162755 -> 0.702703; (3,1): A = 5/2.236 = |PR2|, its foot
    #   is R2 itself; counted or not, its ratio 2.236068/2.236068 = 1.0 is not the minimum.
    #   R2Q along (2,1)/sqrt5 from (2,-1): (2,0.3): A = 1.3/2.236 = 0.581378,
    #   B = |0*1 - 1.3*2|/2.236 = 1.162755 -> 2.0; (3,1): A = 4/2.236 = 1.788854,
    #   B = |1*1 - 2*2|/2.236 = 1.341641 -> 0.75. Total 0.702703 + 0.75 = 1.452703: R2 wins.
    choice = best_reflective_course((0, 0), [(2, 1), (2, -1)], (4, 0), [(2, 0.3), (3, 1.0)])
    assert choice.index == 1
    assert choice.safety == pytest.approx(1.452703, abs=1e-6)
    assert reflective_course_safety((0, 0), (2, 1), (4, 0), [(2, 0.3), (3, 1.0)]) == \
        pytest.approx(0.825581, abs=1e-6)


def test_bad_points_are_named():
    with pytest.raises(ValueError, match=r"obstacles\[1\] must be finite"):
        value_of_safety((0, 0), (1, 0), [(0.5, 0.5), (float("nan"), 0.0)])
