"""Where the tests find the checkout they test: one place, so no test counts ``parents[N]``."""

from __future__ import annotations

from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent
"""The top folder of the checkout (the one holding ``framework/`` and ``tests/``)."""
DOCS = REPOSITORY / "docs"
"""The documentation, whose examples the tests execute."""
