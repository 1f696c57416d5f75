"""The course itself still works: your team (exercises/) plays a short match against the
baseline through the whole stack, and ``kickoff check`` runs. If this fails after a change of
yours, the message says which robot or check broke."""

import json
import subprocess
import sys
from pathlib import Path

TOP = Path(__file__).resolve().parent.parent


def test_your_team_plays_a_short_match(tmp_path):
    out = tmp_path / "match"
    done = subprocess.run(
        [sys.executable, "-m", "framework.cli", "match", "--blue", "exercises", "--yellow",
         "baseline", "--duration", "6", "--out", str(out)],
        cwd=TOP, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    result = json.loads((out / "result.json").read_text())
    assert set(result["score"]) == {"blue", "yellow"}


def test_the_public_checks_run(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "framework.cli", "check", "turn", "--pictures",
         str(tmp_path / "pictures")],
        cwd=TOP, capture_output=True, text=True, timeout=600)
    assert "Traceback" not in done.stdout + done.stderr, done.stdout + done.stderr
    assert "turn:" in done.stdout
