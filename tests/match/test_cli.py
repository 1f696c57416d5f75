"""``kickoff match``'s options, as a student types them."""

from __future__ import annotations

import json
import subprocess
import sys


def kickoff(*argv: str, timeout: float = 180) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "framework.cli", *argv], capture_output=True,
                          text=True, timeout=timeout)


def test_robots_sets_how_many_play_a_side(tmp_path):
    # the team exercise's graded matches are 3 a side: a student replays one with --robots 3
    run = kickoff("match", "--blue", "baseline", "--yellow", "baseline", "--robots", "3",
                  "--duration", "1", "--out", str(tmp_path))
    assert run.returncode == 0, run.stderr
    assert "3 a side" in run.stdout
    doc = json.loads((tmp_path / "result.json").read_text())
    assert sorted(doc["clients"]) == [f"{c}-{n}" for c in ("blue", "yellow") for n in (1, 2, 3)]


def test_a_number_of_robots_out_of_range_is_refused_with_the_range():
    for text, says in (("0", "give 1 to 5"), ("6", "give 1 to 5"), ("two", "not a whole")):
        run = kickoff("match", "--robots", text)
        assert run.returncode == 2 and says in run.stderr, run.stderr
