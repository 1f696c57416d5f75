"""Play a team against an opponent over several seeds, with sides swapped, and report.

``kickoff tournament --team exercises --seeds 10 --duration 60`` (any team folder or name).
For every seed two matches are played, one with the team as blue and one as yellow (blue
defends +x in the first half, so the ends are swapped as well). Each match goes through the
whole stack (``kickoff match``: simulator, server, one client process per robot, lockstep,
deterministic for a seed). Prints a Markdown table and writes ``OUT/tournament.json`` plus every
match's ``result.json`` under ``OUT/``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from framework.course.role_flips import play_counting_roles
from framework.match.runner import MatchConfig


def play(team: str, seeds: range, duration_s: float, out: Path, opponent: str = "baseline",
         progress=print) -> list[dict]:
    """Play ``2 * len(seeds)`` matches and return one row per match.

    Each row: seed, our colour, our goals, theirs, our fouls, theirs, our second defenders in
    our defense area (the fouls that give penalty kicks), our possession (0-1), our and the
    opponent's role changes per robot per minute (all, and in "In play";
    :mod:`framework.course.role_flips`), the
    wall time (s), the real-time factor and the late answers (a client that missed the frame
    budget: then the match depends on the machine's load, not only on the seed).
    """
    rows = []
    for seed in seeds:
        for ours in ("blue", "yellow"):
            blue, yellow = (team, opponent) if ours == "blue" else (opponent, team)
            started = time.perf_counter()
            result, roles = play_counting_roles(
                MatchConfig(blue, yellow, seed=seed, duration_s=duration_s),
                out / f"seed{seed}-{ours}")
            data = result.to_json()
            minutes = result.simulated_s / 60.0
            theirs = "yellow" if ours == "blue" else "blue"
            row = {
                "seed": seed, "we_play": ours,
                "goals_for": data["score"][ours], "goals_against": data["score"][theirs],
                "fouls_for": data["teams"][ours]["fouls"],
                "fouls_against": data["teams"][theirs]["fouls"],
                "second_defenders_for": data["teams"][ours]["fouls_by_kind"].get(
                    "foul_multiple_defenders", 0),
                "possession": data["teams"][ours]["possession"],
                "role_changes_per_min": round(roles.per_robot_per_minute(ours, minutes), 2),
                "role_changes_in_play_per_min": round(
                    roles.per_robot_per_minute(ours, minutes, in_play_only=True), 2),
                "opponent_role_changes_per_min": round(
                    roles.per_robot_per_minute(theirs, minutes), 2),
                "opponent_role_changes_in_play_per_min": round(
                    roles.per_robot_per_minute(theirs, minutes, in_play_only=True), 2),
                "wall_s": round(time.perf_counter() - started, 1),
                "realtime_factor": data["realtime_factor"],
                "late_answers": data["late_answers"],
            }
            rows.append(row)
            progress(f"seed {seed:3d}, {team} {ours:6s}: {row['goals_for']} : "
                     f"{row['goals_against']}  ({row['wall_s']:.0f} s wall)")
    return rows


def summary(rows: list[dict]) -> dict:
    """Wins, draws, losses, win rate, goals and goal difference over ``rows``."""
    wins = sum(r["goals_for"] > r["goals_against"] for r in rows)
    draws = sum(r["goals_for"] == r["goals_against"] for r in rows)
    scored = sum(r["goals_for"] for r in rows)
    conceded = sum(r["goals_against"] for r in rows)
    count = len(rows) or 1
    return {"matches": len(rows), "wins": wins, "draws": draws, "losses": len(rows) - wins - draws,
            "win_rate": wins / len(rows) if rows else 0.0, "goals_for": scored,
            "goals_against": conceded, "goal_difference": scored - conceded,
            "mean_goal_difference": (scored - conceded) / len(rows) if rows else 0.0,
            "fouls_for": sum(r.get("fouls_for", 0) for r in rows),
            "second_defenders_for": sum(r.get("second_defenders_for", 0) for r in rows),
            "role_changes_per_min": sum(r.get("role_changes_per_min", 0.0) for r in rows) / count,
            "role_changes_in_play_per_min": sum(r.get("role_changes_in_play_per_min", 0.0)
                                                for r in rows) / count}


def markdown(rows: list[dict], team: str, opponent: str = "baseline") -> str:
    """The rows and their summary as a Markdown table."""
    lines = [f"| seed | {team} plays | score ({team} : {opponent}) | fouls | possession |",
             "|---:|:---|:---:|:---:|---:|"]
    for r in rows:
        lines.append(f"| {r['seed']} | {r['we_play']} | {r['goals_for']} : "
                     f"{r['goals_against']} | {r['fouls_for']} : {r['fouls_against']} | "
                     f"{r['possession']:.0%} |")
    s = summary(rows)
    lines.append("")
    lines.append(f"{s['matches']} matches: {s['wins']} won, {s['draws']} drawn, {s['losses']} "
                 f"lost (win rate {s['win_rate']:.0%}); goals {s['goals_for']} : "
                 f"{s['goals_against']} (difference {s['goal_difference']:+d}, "
                 f"{s['mean_goal_difference']:+.2f} a match).")
    lines.append(f"Fouls by {team}: {s['fouls_for']}, of them {s['second_defenders_for']} second "
                 f"defenders in our defense area (penalty kicks). Role changes: "
                 f"{s['role_changes_per_min']:.1f} per robot per minute "
                 f"({s['role_changes_in_play_per_min']:.1f} in \"In play\").")
    return "\n".join(lines)


def role_changes_markdown(rows: list[dict], team: str, opponent: str) -> str:
    """Per match, the role changes per robot per minute of ``team`` and of ``opponent`` (in
    "In play" in brackets), and the team's mean: what ``kickoff tournament --roles`` prints."""
    lines = [f"| seed | {team} plays | {team}: changes / robot / min (in play) | "
             f"{opponent}: (in play) |", "|---:|:---|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['seed']} | {r['we_play']} | {r['role_changes_per_min']:.1f} "
                     f"({r['role_changes_in_play_per_min']:.1f}) | "
                     f"{r['opponent_role_changes_per_min']:.1f} "
                     f"({r['opponent_role_changes_in_play_per_min']:.1f}) |")
    mean = [sum(r[key] for r in rows) / (len(rows) or 1)
            for key in ("role_changes_per_min", "role_changes_in_play_per_min")]
    lines.append("")
    lines.append(f"{team}: {mean[0]:.1f} role changes per robot per minute ({mean[1]:.1f} in "
                 f"play), mean of {len(rows)} matches")
    return "\n".join(lines)


def write_report(rows: list[dict], team: str, opponent: str, duration_s: float,
                 out: Path) -> None:
    """``OUT/tournament.json``: the team, the opponent, the rows and their summary."""
    with open(out / "tournament.json", "w", encoding="utf-8") as handle:
        json.dump({"team": team, "opponent": opponent, "duration_s": duration_s,
                   "rows": rows, "summary": summary(rows)}, handle, indent=2)
        handle.write("\n")
