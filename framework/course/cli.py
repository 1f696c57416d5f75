"""``kickoff exercises`` (generate ``exercises/`` from ``solutions/``) and ``kickoff release``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from framework.options import add_logging_options, positive, whole_number


def register(commands, bench_targets) -> None:
    """Add ``kickoff exercises`` and ``kickoff release``."""
    exercises = commands.add_parser("exercises", help="generate exercises/ from solutions/",
                                    description="Regenerate exercises/ from solutions/ by "
                                                "stripping the solution regions.")
    exercises.add_argument("--check", action="store_true",
                           help="only compare; exit 1 if exercises/ is out of date")
    add_logging_options(exercises, default="WARNING")
    exercises.set_defaults(run=run_exercises)

    release = commands.add_parser("release", help="write the student release to a folder")
    release.add_argument("out", type=Path, metavar="OUT", help="a new folder")
    add_logging_options(release, default="WARNING")
    release.set_defaults(run=run_release)

    tournament = commands.add_parser(
        "tournament", help="play a team against an opponent over many seeds, both colours",
        description="Play TEAM against OPPONENT over --seeds seeds; for every seed one match "
                    "as blue and one as yellow, each through the whole stack in lockstep. "
                    "Prints a Markdown table (and with --roles the robots' role changes per "
                    "minute) and writes OUT/tournament.json and every match's result.json.")
    tournament.add_argument("--team", default="solutions",
                            help="the team that plays (a package with a team.toml; default "
                                 "solutions)")
    tournament.add_argument("--opponent", default="baseline",
                            help="the other team (default baseline)")
    tournament.add_argument("--seeds", type=whole_number(1, 100_000, "a number of seeds"),
                            default=10, help="number of seeds, from --first (default 10)")
    tournament.add_argument("--first", type=whole_number(0, 2**31 - 1, "a seed"), default=0,
                            help="the first seed (default 0)")
    tournament.add_argument("--duration", type=positive, default=60.0, metavar="S",
                            help="simulated seconds per match (default 60)")
    tournament.add_argument("--roles", action="store_true",
                            help="also print each match's role changes per robot per minute")
    tournament.add_argument("--out", type=Path, default=Path("tournament-out"), metavar="OUT",
                            help="output folder (default ./tournament-out)")
    add_logging_options(tournament, default="WARNING")
    tournament.set_defaults(run=run_tournament)


def run_exercises(args: argparse.Namespace) -> int:
    from framework.course import exercises
    return exercises.run(argparse.Namespace(check=args.check, solutions=exercises.SOLUTIONS_DIR,
                                            out=exercises.EXERCISES_DIR))


def run_release(args: argparse.Namespace) -> int:
    from framework.course.release import write_release
    try:
        written = write_release(args.out)
    except ValueError as error:
        print(f"kickoff release: {error}", file=sys.stderr)
        return 2
    print(f"wrote the student release to {args.out}: {', '.join(p.name for p in written)}")
    return 0


def run_tournament(args: argparse.Namespace) -> int:
    from framework.course import tournament

    args.out.mkdir(parents=True, exist_ok=True)
    rows = tournament.play(args.team, range(args.first, args.first + args.seeds), args.duration,
                           args.out, args.opponent)
    tournament.write_report(rows, args.team, args.opponent, args.duration, args.out)
    print(tournament.markdown(rows, args.team, args.opponent))
    if args.roles:
        print()
        print(tournament.role_changes_markdown(rows, args.team, args.opponent))
    return 0
