"""Where things are on disk: the one place that knows the layout of a Kickoff checkout.

A checkout (or a student release) has ``framework/`` at its top, beside ``exercises/``,
``docs/`` and, on the course team's side, ``solutions/``, ``baseline/`` and ``instructor/``.
"""

from __future__ import annotations

from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent
"""The top folder of the checkout or release this ``framework`` package was loaded from."""
