"""The game layer (paper section 6.1, Fig. 14): five states switched by the referee's commands.

=================  ===========================================================================
state              meaning for the robots
=================  ===========================================================================
``HALT``           stand still (halt, timeouts, the half-time break)
``OUT_OF_PLAY``    the ball is dead (stop, after a goal, between periods): keep
                   ``stop_distance_m`` (0.5 m) from the ball and move slowly
``PRE_SET_PLAY``   a kick-off or penalty is being prepared: walk to the positions; nobody kicks
``SET_PLAY``       the set play may be taken: the kicking team kicks, the other keeps away
``IN_PLAY``        the game runs: roles come from the role table
=================  ===========================================================================

Which state each legacy referee character leads to is the team's own game layer (the game-layer
exercise, ``game_layer.py``; the table of ``docs/client.md`` is its specification),
named in ``[game]`` of the team's ``team.toml`` and called here. A team without one gets
:func:`simple_game_state`, a deliberately crude stand-in. Besides the referee, one thing moves
the game on, whatever the team's layer: in ``SET_PLAY`` the ball is in play once it has moved
:attr:`GameConfig.ball_moved_m` from where it lay when the set play began, or
:attr:`GameConfig.set_play_timeout_s` after it began (the rules' 10 s: the referee would give a
force start anyway).

The layer is a plain state machine: feed it characters (:meth:`GameLayer.on_referee`) and the
ball (:meth:`GameLayer.on_ball`), read :attr:`GameLayer.info`.
Which set play is prepared or taken (a kick-off, a penalty, a free kick; ours or theirs) comes
from the character itself (:attr:`framework.protocol.referee.LegacyCommand.set_play`), while the
team's layer says the state is ``PRE_SET_PLAY`` or ``SET_PLAY``.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from framework.protocol.referee import LEGACY_COMMANDS
from framework.world.state import Team

__all__ = ["GameConfig", "GameInfo", "GameLayer", "GameState", "NextState", "STATE_NAMES",
           "SetPlay", "simple_game_state"]


class GameState(enum.Enum):
    """The five states of the paper's Fig. 14."""

    OUT_OF_PLAY = "out_of_play"
    PRE_SET_PLAY = "pre_set_play"
    SET_PLAY = "set_play"
    IN_PLAY = "in_play"
    HALT = "halt"


class SetPlay(enum.Enum):
    """Which set play is prepared or being taken (``NONE`` outside set plays)."""

    NONE = "none"
    KICKOFF = "kickoff"
    PENALTY = "penalty"
    DIRECT_FREE_KICK = "direct_free_kick"
    INDIRECT_FREE_KICK = "indirect_free_kick"


@dataclass(frozen=True)
class GameConfig:
    """When a set play turns into "In play" without a referee command.

    Attributes:
        ball_moved_m: the ball is in play once it is this far (m) from where it lay when the set
            play began (the SSL rules: "the ball is in play when it has been kicked and moved";
            we take 0.05 m, more than the tracker's noise).
        set_play_timeout_s: ... or this long (s) after the set play began.
    """

    ball_moved_m: float = 0.05
    set_play_timeout_s: float = 10.0


@dataclass(frozen=True)
class GameInfo:
    """What the game layer says, as the world carries it (``world.game``).

    Attributes:
        state: one of the five :class:`GameState` values.
        set_play: the set play prepared or being taken; ``SetPlay.NONE`` otherwise.
        set_play_ours: True if our team takes the set play, False if they do, None if none.
        last_command: the last referee character heard (``""`` before the first).
        since_s: server time (s) at which ``state`` was entered.
        our_score: our goals; their_score: theirs.
    """

    state: GameState = GameState.HALT
    set_play: SetPlay = SetPlay.NONE
    set_play_ours: bool | None = None
    last_command: str = ""
    since_s: float = 0.0
    our_score: int = 0
    their_score: int = 0

    @property
    def our_set_play(self) -> bool:
        """True during a set play (prepared or taken) that our team takes."""
        return self.set_play is not SetPlay.NONE and self.set_play_ours is True

    @property
    def their_set_play(self) -> bool:
        """True during a set play that the other team takes."""
        return self.set_play is not SetPlay.NONE and self.set_play_ours is False


NextState = Callable[[str, str], str]
"""A team's game layer: ``next_state(state, char) -> state``, the states written as the
:class:`GameState` values (``"halt"``, ``"out_of_play"``, ...) and ``char`` a legacy referee
character (the signature of the game-layer exercise's ``next_state``)."""

STATE_NAMES = tuple(state.value for state in GameState)


_STAND_STILL = frozenset("HhtT")
_PLAY_ON = frozenset(" s")


def simple_game_state(state: str, char: str) -> str:
    """The framework's stand-in game layer, for a team whose ``team.toml`` has no ``[game]``.

    Deliberately crude, and *not* the game-layer exercise: halt (``H``), half time (``h``) and
    the timeouts (``t``, ``T``) stand the robots still, a normal or force start (``" "``,
    ``"s"``) plays on, and every other character means "out of play" (keep away from the ball).
    It never visits ``"pre_set_play"`` or ``"set_play"``: such a team walks to no kick-off
    position and takes no set play. The exercise's checks reject it.
    """
    if char in _STAND_STILL:
        return GameState.HALT.value
    return GameState.IN_PLAY.value if char in _PLAY_ON else GameState.OUT_OF_PLAY.value


class GameLayer:
    """The game layer's state machine for one robot's client.

    The mechanism is the framework's: which set play a character announces (the legacy command
    table, :data:`framework.protocol.referee.LEGACY_COMMANDS`), whose it is, the score, and
    "In play" once a set play's ball has moved. *Which state* a referee character leads to is
    the team's: ``next_state`` (``[game]`` of its ``team.toml``), called with and returning the
    state as a string. A ``next_state`` that raises or returns something that is not a state
    name changes nothing (the state is kept); each time, ``on_fault`` is called with a message
    that says what went wrong and how to fix it, and :attr:`faults` counts it.

    Args:
        team: our colour (decides whose set play a character announces).
        config: when a set play becomes "In play" by itself.
        next_state: the team's game layer (default :func:`simple_game_state`).
        on_fault: told about each faulty answer of ``next_state``.
    """

    def __init__(self, team: Team, config: GameConfig | None = None,
                 next_state: NextState | None = None,
                 on_fault: Callable[[str], None] | None = None) -> None:
        self.team = team
        self.config = config or GameConfig()
        self.info = GameInfo()
        self.next_state: NextState = next_state or simple_game_state
        self.on_fault = on_fault
        self._set_play_ball: tuple[float, float] | None = None
        self.unknown_commands = 0
        self.faults = 0

    def _next(self, state: GameState, char: str) -> GameState:
        """The team's next state, or ``state`` if its ``next_state`` fails."""
        name = getattr(self.next_state, "__qualname__", repr(self.next_state))
        try:
            answer = self.next_state(state.value, char)
        except Exception as error:
            problem = f"raised {type(error).__name__}: {error}"
        else:
            if isinstance(answer, str) and answer in STATE_NAMES:
                return GameState(answer)
            problem = f"returned {answer!r}, which is not one of {', '.join(STATE_NAMES)}"
        self.faults += 1
        if self.on_fault is not None:
            self.on_fault(f"the game layer's {name}({state.value!r}, {char!r}) {problem}; the "
                          f"robots stay in {state.value!r}. Fix next_state so that it returns "
                          f"a state name for every referee character (docs/client.md)")
        return state

    def on_referee(self, char: str, time_s: float,
                   ball: tuple[float, float] | None = None) -> GameInfo:
        """A referee character arrived at server time ``time_s``; ``ball`` is where it lies (m).

        An unknown character is counted in :attr:`unknown_commands` and changes nothing (the
        team's ``next_state`` is not asked).
        """
        command = LEGACY_COMMANDS.get(char)
        if command is None:
            self.unknown_commands += 1
            return self.info
        info = self.info
        state = self._next(info.state, char)
        ours = None if command.team is None else command.team is self.team
        our_score, their_score = info.our_score, info.their_score
        if char in "gG":
            our_score, their_score = (our_score + 1, their_score) if ours else (
                our_score, their_score + 1)
        elif char in "dD":
            our_score, their_score = (max(0, our_score - 1), their_score) if ours else (
                our_score, max(0, their_score - 1))
        announced = SetPlay(command.set_play) if command.set_play is not None else None
        set_states = (GameState.SET_PLAY, GameState.PRE_SET_PLAY)
        if state not in set_states:
            set_play, set_play_ours = SetPlay.NONE, None
        elif announced is not None:
            set_play, set_play_ours = announced, ours
        else:  # e.g. " " after PRE_SET_PLAY keeps the prepared set play
            set_play, set_play_ours = info.set_play, info.set_play_ours
        if state is GameState.SET_PLAY and (info.state is not GameState.SET_PLAY
                                            or announced is not None):
            self._set_play_ball = ball
        since = time_s if state is not info.state else info.since_s
        self.info = GameInfo(state, set_play, set_play_ours, char, since, our_score, their_score)
        return self.info

    def on_ball(self, time_s: float, ball: tuple[float, float] | None) -> GameInfo:
        """A new position (m) of the ball (None if unseen) at server time ``time_s``."""
        info = self.info
        if info.state is not GameState.SET_PLAY:
            return info
        if ball is not None and self._set_play_ball is None:
            self._set_play_ball = ball  # the set play began while the ball was hidden
        moved = (ball is not None and self._set_play_ball is not None
                 and math.dist(ball, self._set_play_ball) >= self.config.ball_moved_m)
        if moved or time_s - info.since_s >= self.config.set_play_timeout_s:
            self.info = replace(info, state=GameState.IN_PLAY, set_play=SetPlay.NONE,
                                set_play_ours=None, since_s=time_s)
        return self.info

    def set_score(self, ours: int, theirs: int) -> None:
        """The score as the game controller states it (protocol version 2)."""
        self.info = replace(self.info, our_score=ours, their_score=theirs)
