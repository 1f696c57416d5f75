"""``kickoff tournament``: a team against an opponent over many seeds, both colours."""

from __future__ import annotations

import argparse
from pathlib import Path

from framework.options import add_logging_options, positive, whole_number
from framework.paths import layout


def register(commands, bench_targets) -> None:
    """Add ``kickoff tournament``."""
    tournament = commands.add_parser(
        "tournament", help="play a team against an opponent over many seeds, both colours",
        description="Play TEAM against OPPONENT over --seeds seeds; for every seed one match "
                    "as blue and one as yellow, each through the whole stack in lockstep. "
                    "Prints a Markdown table (and with --roles the robots' role changes per "
                    "minute) and writes OUT/tournament.json and every match's result.json.")
    teams = layout()
    tournament.add_argument("--team", default=teams.default_blue,
                            help=f"the team that plays (a folder with a team.toml, or one of "
                                 f"{', '.join(teams.named_teams)}; default "
                                 f"{teams.default_blue})")
    tournament.add_argument("--opponent", default=teams.default_yellow,
                            help=f"the other team (default {teams.default_yellow})")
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
