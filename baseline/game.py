"""The baseline's game layer: each referee character names a state, whatever the state before.

Deliberately simpler than the game-layer exercise (``docs/client.md``'s table; the exercise's
checks reject this one): it has no memory of the state it is in, so a normal start is always
"set play" (the client turns a set play into "in play" once the ball has moved, or after 10 s),
a cancel never ends a timeout and a cancelled goal or a card stops the game. That is enough to
play legally: the baseline walks to its own half for kick-offs, keeps away from the ball while
the other team takes a set play and takes its own.
"""

from __future__ import annotations

NAMED_STATES = {**dict.fromkeys("HhtT", "halt"), **dict.fromkeys("kKpP", "pre_set_play"),
                **dict.fromkeys("fFiI ", "set_play"), "s": "in_play"}
"""Referee character -> the state it names; any other character: out of play (a stop, a period,
a goal, a card, a cancel: keep away)."""


def referee_state(state: str, char: str) -> str:
    """The state a referee character names (``state`` is not looked at)."""
    return NAMED_STATES.get(char, "out_of_play")


__all__ = ["NAMED_STATES", "referee_state"]
