"""Matches in the simulator through the whole stack: the lockstep match runner behind
``kickoff match`` and ``make demo`` (:mod:`framework.match.runner`), its command line and its
bench."""
