"""A class of known strength for the league: the reference weakened in known ways.

:func:`make_class` writes submission folders, laid out as students hand in the team exercise
(the reference's ``.py`` files with their imports naming ``exercises``, as the exercise generator
rewrites them), each with one weakness appended to one file, so the order of their strength is
known before a match is played: the reference (an anchor) above every variant, every variant
above the baseline (an anchor), the untouched stub (an empty folder) last. ``kickoff bench
league`` plays that class and reports the ranking, the wall time and the matches per hour.
"""

from __future__ import annotations

import time
from pathlib import Path

from framework.paths import layout

WEAKNESSES: dict[str, tuple[str, str]] = {
    # the planner ignores every obstacle: straight lines through robots
    "no_planner": ("skills.py", """

# --- weakened for the league bench: no obstacle avoidance ---
_planned_path = plan_path


def plan_path(start, target, obstacles, field=None, params=None):
    return _planned_path(start, target, (), field, params)
"""),
    # the attacker never passes, it always shoots
    "no_passes": ("roles.py", """

# --- weakened for the league bench: never a pass ---
def best_pass(world, number, min_advance_m=-0.3):
    return None
"""),
    # the goalkeeper moves at walking pace
    "slow_keeper": ("roles.py", """

# --- weakened for the league bench: a slow goalkeeper ---
import dataclasses as _dataclasses

_go_to = go_to


def go_to(world, number, params):
    if not params.field_player:   # only the goalkeeper's own moves
        params = _dataclasses.replace(params, max_speed_mps=min(params.max_speed_mps, 0.3))
    return _go_to(world, number, params)
"""),
}
STUB = "stub"
"""The untouched stub: an empty submission folder (every file is the stub of ``exercises/``)."""


def reference_files() -> dict[str, str]:
    """The reference team's ``.py`` files as a student hands them in (imports of
    ``exercises``)."""
    from framework.course.exercises import rewrite_imports

    reference = layout().reference
    if reference is None:
        raise ValueError("this checkout has no reference team (kickoff.toml [course] reference)")
    return {path.name: "\n".join(rewrite_imports(line) for line in
                                 path.read_text(encoding="utf-8").splitlines()) + "\n"
            for path in sorted(reference.glob("*.py"))}


def make_class(folder: Path, variants: tuple[str, ...] = tuple(WEAKNESSES),
               stub: bool = True) -> list[str]:
    """Write one submission folder per variant (and the stub) into ``folder``; their names."""
    files = reference_files()
    names = []
    for name in variants:
        target, patch = WEAKNESSES[name]
        student = folder / name
        student.mkdir(parents=True, exist_ok=True)
        for file, text in files.items():
            (student / file).write_text(text + (patch if file == target else ""),
                                        encoding="utf-8")
        names.append(name)
    if stub:
        (folder / STUB).mkdir(parents=True, exist_ok=True)
        names.append(STUB)
    return names


EXPECTED_TIERS: tuple[tuple[str, ...], ...] = (("@reference",), tuple(WEAKNESSES),
                                               ("@baseline",), (STUB,))
"""The known order of strength, best first; within a tier the order is not known."""


def tier_violations(standings: list[dict], by: str = "mu", beyond_sigmas: float = 0.0
                    ) -> list[str]:
    """Pairs of entrants from different tiers whose ratings are in the wrong order; with
    ``beyond_sigmas``, only those where the lower tier is ahead by more than that many combined
    sigmas (``sqrt(sigma_a^2 + sigma_b^2)``), i.e. wrong beyond the ratings' uncertainty."""
    value = {row["name"]: row[by] for row in standings}
    sigma = {row["name"]: row["sigma"] for row in standings}
    problems = []
    for upper_index, upper in enumerate(EXPECTED_TIERS):
        for lower in EXPECTED_TIERS[upper_index + 1:]:
            for a in upper:
                for b in lower:
                    if a not in value or b not in value:
                        continue
                    spread = (sigma[a] ** 2 + sigma[b] ** 2) ** 0.5
                    if value[b] - value[a] >= beyond_sigmas * spread and not value[a] > value[b]:
                        problems.append(f"{a} ({by} {value[a]:.2f}) is not above {b} "
                                        f"({value[b]:.2f}; combined sigma {spread:.2f})")
    return problems


def run_bench(out: Path, options, progress=print) -> dict:
    """Play the class of :func:`make_class` as a league into ``out``; the league document with
    ``bench`` (wall time, matches per hour, tier violations) added."""
    from framework.course import league

    submissions = out / "submissions"
    make_class(submissions)
    entrants, notes = league.entrants_of(submissions, anchors=True)
    started = time.monotonic()
    doc = league.run_league(entrants, out / "league", options, progress=progress, notes=notes)
    wall = time.monotonic() - started
    doc["bench"] = {"wall_s": round(wall, 1), "matches": len(doc["matches"]),
                    "played": doc["played_this_run"],
                    "matches_per_hour": round(doc["played_this_run"] / wall * 3600, 1)
                    if doc["played_this_run"] else None,
                    "violations_mu": tier_violations(doc["standings"], "mu"),
                    "violations_ordinal": tier_violations(doc["standings"], "ordinal"),
                    "violations_beyond_1_sigma": tier_violations(doc["standings"], "mu", 1.0)}
    return doc
