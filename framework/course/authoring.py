"""``kickoff exercises`` (generate the exercises from the reference team) and ``kickoff release``
(the student release): the course team's tools, which the student release does not ship."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from framework.options import add_logging_options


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
