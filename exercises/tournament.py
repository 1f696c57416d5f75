# GENERATED from solutions/tournament.py by `kickoff exercises`: do not edit; edit solutions/tournament.py and regenerate.
"""Play this team against the baseline over several seeds, with sides swapped, and report.

Run from the repository: ``python -m solutions.tournament --seeds 10 --duration 60`` (or
``python -m exercises.tournament`` for your own team). For every seed two matches are played,
one with this team as blue and one as yellow (blue defends +x in the first half, so the ends are
swapped as well). Each match goes through the whole stack (``kickoff match``: simulator, server,
one client process per robot, lockstep, deterministic for a seed). Prints a Markdown table and
writes ``OUT/tournament.json`` plus every match's ``result.json`` under ``OUT/``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from framework.grading.match import MatchConfig

from exercises.role_flips import play_counting_roles

TEAM = __package__ or "solutions"
"""This package's name: the team that plays (``solutions`` or ``exercises``)."""


def play(seeds: range, duration_s: float, out: Path, opponent: str = "baseline",
         progress=print) -> list[dict]:
    """Play ``2 * len(seeds)`` matches and return one row per match.

    Each row: seed, our colour, our goals, theirs, our fouls, theirs, our second defenders in
    our defense area (the fouls that give penalty kicks), our possession (0-1), our and the
    opponent's role changes per robot per minute (all, and in "In play";
    :mod:`solutions.role_flips`), the
    wall time (s), the real-time factor and the late answers (a client that missed the frame
    budget: then the match depends on the machine's load, not only on the seed).
    """
    rows = []
    for seed in seeds:
        for ours in ("blue", "yellow"):
            blue, yellow = (TEAM, opponent) if ours == "blue" else (opponent, TEAM)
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
            progress(f"seed {seed:3d}, {TEAM} {ours:6s}: {row['goals_for']} : "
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


def markdown(rows: list[dict], opponent: str = "baseline") -> str:
    """The rows and their summary as a Markdown table."""
    lines = [f"| seed | {TEAM} plays | score ({TEAM} : {opponent}) | fouls | possession |",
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
    lines.append(f"Fouls by {TEAM}: {s['fouls_for']}, of them {s['second_defenders_for']} second "
                 f"defenders in our defense area (penalty kicks). Role changes: "
                 f"{s['role_changes_per_min']:.1f} per robot per minute "
                 f"({s['role_changes_in_play_per_min']:.1f} in \"In play\").")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=f"python -m {TEAM}.tournament", description=__doc__)
    parser.add_argument("--seeds", type=int, default=10, help="number of seeds (from --first)")
    parser.add_argument("--first", type=int, default=0, help="first seed")
    parser.add_argument("--duration", type=float, default=60.0, help="simulated s per match")
    parser.add_argument("--opponent", default="baseline", help="the other team")
    parser.add_argument("--out", default="tournament-out", help="output folder")
    args = parser.parse_args(argv)
    if args.seeds < 1 or not args.duration > 0:
        parser.error("--seeds must be >= 1 and --duration > 0 seconds")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = play(range(args.first, args.first + args.seeds), args.duration, out, args.opponent)
    table = markdown(rows, args.opponent)
    with open(out / "tournament.json", "w", encoding="utf-8") as handle:
        json.dump({"team": TEAM, "opponent": args.opponent, "duration_s": args.duration,
                   "rows": rows, "summary": summary(rows)}, handle, indent=2)
        handle.write("\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
