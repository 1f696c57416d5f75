"""The game layer's state machine (seed paper, section 6.1, Fig. 14), driven by the referee.

Five states, written as strings:

=================  ===========================================================================
``"halt"``         stand still (halt, timeouts, the half-time break)
``"out_of_play"``  the ball is dead (stop, after a goal, between periods)
``"pre_set_play"`` a kick-off or penalty is being prepared: walk to the positions
``"set_play"``     the set play may be taken (a free kick, or a prepared kick-off/penalty)
``"in_play"``      the game runs
=================  ===========================================================================

Every legacy referee character (one byte of the SSL referee box's old protocol; lower case
yellow's, upper case blue's) moves the machine as the table in ``docs/client.md`` says:

* ``H`` halt, ``h`` half time, ``t``/``T`` timeout: to ``"halt"`` (from anywhere);
* ``S`` stop, ``1`` ``2`` ``o`` ``O`` (periods), ``a`` (shoot-out), ``z`` (timeout end),
  ``g``/``G`` goal: to ``"out_of_play"``;
* ``k``/``K`` kick-off, ``p``/``P`` penalty: to ``"pre_set_play"``;
* ``f``/``F`` direct, ``i``/``I`` indirect free kick: to ``"set_play"`` (taken at once);
* ``" "`` normal start: a prepared set play may be taken (``"pre_set_play"`` -> ``"set_play"``,
  and ``"set_play"`` stays); from any other state, play on (``"in_play"``);
* ``s`` force start: ``"in_play"``;
* ``c`` cancel: ends a timeout (``"halt"`` -> ``"out_of_play"``); elsewhere nothing changes;
* ``d``/``D`` cancel goal, ``y``/``Y`` yellow card, ``r``/``R`` red card: nothing changes.

(Leaving ``"set_play"`` when the ball has moved is not a referee character: the client does it
from the ball, outside this function.)
"""

from __future__ import annotations

STATES = ("halt", "out_of_play", "pre_set_play", "set_play", "in_play")

STAND_IN = {"H": "halt", "h": "halt", "t": "halt", "T": "halt", " ": "in_play", "s": "in_play"}
"""Where the stub starts: the client's simple stand-in game layer (halt, play on, and "out of
play" for every other character). It never prepares or takes a set play; replace it."""


def next_state(state: str, char: str) -> str:
    """The state after referee character ``char`` arrives in ``state``.

    Raises:
        ValueError: ``state`` is not one of :data:`STATES`, or ``char`` is not a legacy referee
            character.
    """
    if state not in STATES:
        raise ValueError(f"unknown game state {state!r}; the states are {', '.join(STATES)}")
    # BEGIN SOLUTION
    # DEFAULT: return STAND_IN.get(char, "out_of_play")
    if char in ("H", "h", "t", "T"):
        return "halt"
    if char in ("S", "1", "2", "o", "O", "a", "z", "g", "G"):
        return "out_of_play"
    if char in ("k", "K", "p", "P"):
        return "pre_set_play"
    if char in ("f", "F", "i", "I"):
        return "set_play"
    if char == " ":
        return "set_play" if state in ("pre_set_play", "set_play") else "in_play"
    if char == "s":
        return "in_play"
    if char == "c":
        return "out_of_play" if state == "halt" else state
    if char in ("d", "D", "y", "Y", "r", "R"):
        return state
    raise ValueError(f"{char!r} is not a legacy referee character")
    # END SOLUTION


def run(state: str, chars: str) -> list[str]:
    """The states after each character of ``chars`` in turn, starting from ``state``."""
    # BEGIN SOLUTION
    visited = []
    for referee_char in chars:
        state = next_state(state, referee_char)
        visited.append(state)
    return visited
    # END SOLUTION
