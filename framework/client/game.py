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

Every legacy referee character has a transition, listed in :data:`TRANSITIONS` and in the table
of ``docs/client.md`` (a test holds the two together). Besides the referee, one thing moves the
game on: in ``SET_PLAY`` the ball is in play once it has moved :attr:`GameConfig.ball_moved_m`
from where it lay when the set play began, or :attr:`GameConfig.set_play_timeout_s` after it
began (the rules' 10 s: the referee would give a force start anyway).

The layer is a plain state machine: feed it characters (:meth:`GameLayer.on_referee`) and the
ball (:meth:`GameLayer.on_ball`), read :attr:`GameLayer.info`.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from dataclasses import field as dataclass_field
from types import MappingProxyType

from framework.protocol.referee import LEGACY_COMMANDS
from framework.world.state import Team

__all__ = ["GameConfig", "GameInfo", "GameLayer", "GameState", "SetPlay", "TRANSITIONS",
           "next_state"]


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


@dataclass(frozen=True)
class Transition:
    """What one referee character does: the new state for each current state, and the set play.

    ``targets`` maps a current state to the next; a state not listed goes to ``default``
    (``None``: stay). ``set_play`` is the set play the character announces (None: keep the
    current one if the state is kept, clear it otherwise).
    """

    default: GameState | None
    targets: Mapping[GameState, GameState] = dataclass_field(
        default_factory=lambda: MappingProxyType({}))
    set_play: SetPlay | None = None
    note: str = ""


_S = GameState
_STAY = None
_TEAMLESS = {
    "H": Transition(_S.HALT, note="halt: stop at once"),
    "S": Transition(_S.OUT_OF_PLAY, note="stop: keep 0.5 m from the ball"),
    " ": Transition(_S.IN_PLAY, MappingProxyType({_S.PRE_SET_PLAY: _S.SET_PLAY,
                                                  _S.SET_PLAY: _S.SET_PLAY}),
                    note="normal start: the prepared kick-off or penalty may be taken; without "
                         "one, play on"),
    "s": Transition(_S.IN_PLAY, note="force start: the ball is free for both teams"),
    "1": Transition(_S.OUT_OF_PLAY, note="first half: a kick-off will be prepared"),
    "2": Transition(_S.OUT_OF_PLAY, note="second half (the teams change ends)"),
    "o": Transition(_S.OUT_OF_PLAY, note="first overtime half"),
    "O": Transition(_S.OUT_OF_PLAY, note="second overtime half (the teams change ends)"),
    "a": Transition(_S.OUT_OF_PLAY, note="penalty shoot-out begins"),
    "h": Transition(_S.HALT, note="half time: stand still"),
    "z": Transition(_S.OUT_OF_PLAY, note="timeout end: a stop follows"),
    "c": Transition(_STAY, MappingProxyType({_S.HALT: _S.OUT_OF_PLAY}),
                    note="cancel: a timeout in progress ends; otherwise nothing changes"),
}
_PER_TEAM = {
    "k": Transition(_S.PRE_SET_PLAY, set_play=SetPlay.KICKOFF, note="kick-off: take positions"),
    "p": Transition(_S.PRE_SET_PLAY, set_play=SetPlay.PENALTY, note="penalty: take positions"),
    "f": Transition(_S.SET_PLAY, set_play=SetPlay.DIRECT_FREE_KICK,
                    note="direct free kick: may be taken at once"),
    "i": Transition(_S.SET_PLAY, set_play=SetPlay.INDIRECT_FREE_KICK,
                    note="indirect free kick: may be taken at once"),
    "t": Transition(_S.HALT, note="timeout: stand still (people may handle the robots)"),
    "g": Transition(_S.OUT_OF_PLAY, note="goal: the ball is dead; the score changes"),
    "d": Transition(_STAY, note="cancel goal: the score changes back"),
    "y": Transition(_STAY, note="yellow card: no change of state"),
    "r": Transition(_STAY, note="red card: no change of state"),
}
TRANSITIONS: Mapping[str, Transition] = MappingProxyType(
    {**_TEAMLESS, **_PER_TEAM, **{char.upper(): rule for char, rule in _PER_TEAM.items()}})
"""Referee character -> :class:`Transition`, one entry for each of
:data:`framework.protocol.referee.LEGACY_COMMANDS` (lower case: yellow's, upper case: blue's)."""

if set(TRANSITIONS) != set(LEGACY_COMMANDS):  # pragma: no cover - a programming error
    raise RuntimeError("the game layer must give every legacy referee character a transition")


def next_state(state: GameState, char: str) -> GameState:
    """The state after referee character ``char`` arrives in ``state`` (Fig. 14).

    Raises:
        KeyError: ``char`` is not a legacy referee character.
    """
    rule = TRANSITIONS[char]
    target = rule.targets.get(state, rule.default)
    return state if target is None else target


class GameLayer:
    """The game layer's state machine for one robot's client.

    Args:
        team: our colour (decides whose set play a character announces).
        config: when a set play becomes "In play" by itself.
    """

    def __init__(self, team: Team, config: GameConfig | None = None) -> None:
        self.team = team
        self.config = config or GameConfig()
        self.info = GameInfo()
        self._set_play_ball: tuple[float, float] | None = None
        self.unknown_commands = 0

    def on_referee(self, char: str, time_s: float,
                   ball: tuple[float, float] | None = None) -> GameInfo:
        """A referee character arrived at server time ``time_s``; ``ball`` is where it lies (m).

        An unknown character is counted in :attr:`unknown_commands` and changes nothing.
        """
        rule = TRANSITIONS.get(char)
        if rule is None:
            self.unknown_commands += 1
            return self.info
        info = self.info
        state = next_state(info.state, char)
        command = LEGACY_COMMANDS[char]
        ours = None if command.team is None else command.team is self.team
        our_score, their_score = info.our_score, info.their_score
        if char in "gG":
            our_score, their_score = (our_score + 1, their_score) if ours else (
                our_score, their_score + 1)
        elif char in "dD":
            our_score, their_score = (max(0, our_score - 1), their_score) if ours else (
                our_score, max(0, their_score - 1))
        if rule.set_play is not None:
            set_play, set_play_ours = rule.set_play, ours
        elif state in (GameState.SET_PLAY, GameState.PRE_SET_PLAY) and state is info.state:
            set_play, set_play_ours = info.set_play, info.set_play_ours
        elif state is GameState.SET_PLAY:  # " " after PRE_SET_PLAY keeps the prepared set play
            set_play, set_play_ours = info.set_play, info.set_play_ours
        else:
            set_play, set_play_ours = SetPlay.NONE, None
        if state is GameState.SET_PLAY and (info.state is not GameState.SET_PLAY
                                            or rule.set_play is not None):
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
