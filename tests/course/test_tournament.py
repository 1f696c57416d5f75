"""The reference team as a whole: a short real match through the whole stack (simulator, server,
one client process per robot), and the tournament's bookkeeping.

The match is small (two robots a side, 5 simulated seconds) so the test stays quick; it is
played twice with the same seed, the second time with the frame observer that writes down the
role announcements (:mod:`framework.course.role_flips`), and lockstep makes the two byte-identical.
"""

from __future__ import annotations

import json

from framework.course import role_flips, tournament
from framework.match.runner import MatchConfig, play_match


def test_a_short_match_runs_without_client_errors_and_repeats_exactly(tmp_path):
    config = MatchConfig("solutions", "baseline", seed=3, duration_s=5.0, robots_per_team=2)
    results = []
    for run in ("a", "b"):
        if run == "a":
            play_match(config, tmp_path / run)
        else:   # the same match, with the observer that writes down the role announcements
            _, roles = role_flips.play_counting_roles(config, tmp_path / run)
        results.append(json.loads((tmp_path / run / "result.json").read_text()))
        logs = "".join(p.read_text() for p in (tmp_path / run / "clients").glob("*.log"))
        # a role that raises or returns a bad command is logged as "the robot stands still"
        assert "stands still" not in logs and "Traceback" not in logs, logs[:2000]
    first, second = results
    # every robot announced its role at least once (blue defends +x in the first half: its
    # robots' roles come from the rank alone while the ball is dead, then from the table)
    assert {(team, number) for team, number, _, _ in roles.says} == {
        ("blue", 1), ("blue", 2), ("yellow", 1), ("yellow", 2)}
    assert all(code == 0 for code in first["clients"].values()), first["clients"]
    assert first["late_answers"] == 0
    assert first["events"] == second["events"]
    assert first["score"] == second["score"] and first["teams"] == second["teams"]
    # the match really was played: a kick-off was prepared and the ball came into play
    kinds = [event["kind"] for event in first["events"]]
    assert "kick_off" in kinds and "ball_in_play" in kinds


def test_the_tournament_summary_counts_by_hand():
    rows = [dict(seed=0, we_play="blue", goals_for=2, goals_against=0, fouls_for=1,
                 fouls_against=0, possession=0.6),
            dict(seed=0, we_play="yellow", goals_for=1, goals_against=1, fouls_for=0,
                 fouls_against=2, possession=0.5),
            dict(seed=1, we_play="blue", goals_for=0, goals_against=1, fouls_for=0,
                 fouls_against=0, possession=0.4)]
    summary = tournament.summary(rows)
    assert (summary["wins"], summary["draws"], summary["losses"]) == (1, 1, 1)
    assert summary["win_rate"] == 1 / 3
    assert (summary["goals_for"], summary["goals_against"], summary["goal_difference"]) == \
        (3, 2, 1)
    table = tournament.markdown(rows, "solutions")
    assert "| 0 | yellow | 1 : 1 | 0 : 2 | 50% |" in table
    assert "3 matches: 1 won, 1 drawn, 1 lost (win rate 33%)" in table
    # rows with the second defenders and the role changes: summed and averaged
    rows[0].update(second_defenders_for=1, role_changes_per_min=6.0,
                   role_changes_in_play_per_min=3.0)
    rows[1].update(second_defenders_for=0, role_changes_per_min=3.0,
                   role_changes_in_play_per_min=1.5)
    summary = tournament.summary(rows)
    assert (summary["fouls_for"], summary["second_defenders_for"]) == (1, 1)
    assert summary["role_changes_per_min"] == 3.0           # (6 + 3 + 0) / 3
    assert "1 second defenders" in tournament.markdown(rows, "solutions")


def test_role_changes_are_counted_per_robot_from_the_announcements():
    # robot 2: BG (first, no change) -> BG (a new game state only) -> AT1 in play -> GD out
    # of play: 2 changes, 1 in play; robot 3: AT2 only: 0. Mean over 2 robots in 0.5 min:
    # (2 + 0) / 2 / 0.5 = 2 per robot per minute, 1 in play. Yellow's are not ours.
    record = role_flips.RoleChanges([("blue", 2, "BG", 0), ("blue", 3, "AT2", 3),
                                     ("blue", 2, "BG", 3), ("yellow", 2, "PC", 3),
                                     ("blue", 2, "AT1", 3), ("blue", 2, "GD", 0)])
    assert record.changes("blue") == {2: 2, 3: 0}
    assert record.changes("blue", in_play_only=True) == {2: 1, 3: 0}
    assert record.per_robot_per_minute("blue", 0.5) == 2.0
    assert record.per_robot_per_minute("blue", 0.5, in_play_only=True) == 1.0
