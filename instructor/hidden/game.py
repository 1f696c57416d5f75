"""Hidden checks of the game-layer exercise: every (state, character) pair and seeded random
sequences compared against the reference solution (``solutions/game_layer.py``, which ships
only to instructors; the framework holds no game layer that answers the exercise)."""

from __future__ import annotations

from framework.grading.checks import Check, Verdict
from framework.grading.public.game import STATES, state_name
from framework.grading.runner import StudentFault
from framework.protocol.referee import LEGACY_COMMANDS
from solutions import game_layer as reference

CHARS = "".join(sorted(LEGACY_COMMANDS))


def every_pair(ctx) -> Verdict:
    wrong = []
    for state in STATES:
        for char in CHARS:
            expected = reference.next_state(state, char)
            got = state_name(ctx.call("next_state", state, char), "next_state")
            if got != expected:
                wrong.append(f"({state!r}, {char!r}) -> {got!r}, expected {expected!r}")
    total = len(STATES) * len(CHARS)
    if wrong:
        return Verdict(False, f"{len(wrong)} of {total} transitions wrong, e.g. "
                              + "; ".join(wrong[:3]))
    return Verdict(True, f"all {total} (state, character) pairs right")


def random_sequences(ctx) -> Verdict:
    # Set-play characters weighted up so that the set-play states are visited often.
    weights = [3.0 if c in " skKpPfFiIc" else 1.0 for c in CHARS]
    total = sum(weights)
    for _ in range(8):
        start = STATES[int(ctx.rng.integers(len(STATES)))]
        chars = "".join(CHARS[int(i)] for i in ctx.rng.choice(
            len(CHARS), size=40, p=[w / total for w in weights]))
        expected, state = [], start
        for char in chars:
            state = reference.next_state(state, char)
            expected.append(state)
        got = ctx.call("run", start, chars)
        if not isinstance(got, (list, tuple)) or len(got) != len(chars):
            raise StudentFault("illegal output", f"run must return one state per character, "
                                                 f"got {got!r}")
        got = [state_name(s, "run(...)[i]") for s in got]
        if got != expected:
            first = next(i for i, (a, b) in enumerate(zip(got, expected)) if a != b)
            before = expected[first - 1] if first else start
            return Verdict(False, f"a random sequence from {start!r}: character {first} "
                                  f"({chars[first]!r}, after {before!r}) "
                                  f"gave {got[first]!r}, expected {expected[first]!r}")
    return Verdict(True, "8 random sequences of 40 characters followed")


def not_characters(ctx) -> Verdict:
    for args in (("halt", ""), ("set_play", "X"), ("out_of_play", "ss"), ("HALT", " ")):
        raised = ctx.raises("next_state", *args)
        if raised != "ValueError":
            return Verdict(False, f"next_state{args} must raise ValueError; got "
                                  f"{raised or 'no exception'}")
    return Verdict(True, "empty, unknown and two-character input and an unknown state rejected")


CHECKS = (
    Check("hidden_pairs", "every state and character against the game layer", 4, every_pair),
    Check("hidden_sequences", "random referee sequences", 3, random_sequences),
    Check("hidden_invalid", "input that is not a referee character", 1, not_characters),
)
