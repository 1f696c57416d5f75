"""The game layer: the reference team's transitions (solutions/game_layer.py) for every legacy
referee character in every state, cell by cell, against docs/client.md; the framework's
GameLayer driven by a team's next_state (set plays, score, faults) and its simple stand-in."""

import re

import pytest

from framework.client.game import GameLayer, GameState, SetPlay, simple_game_state
from framework.protocol.referee import LEGACY_COMMANDS
from framework.world.state import Team
from solutions import game_layer
from tests.paths import DOCS


def next_state(state: GameState, char: str) -> GameState:
    """The reference team's game layer, with the framework's enum on both sides."""
    return GameState(game_layer.next_state(state.value, char))


def reference_layer(team: Team) -> GameLayer:
    return GameLayer(team, next_state=game_layer.next_state)

# One letter a state, like the columns of docs/client.md's table (E741: "O" is one of them).
O, PRE, SET, IN, H = (GameState.OUT_OF_PLAY, GameState.PRE_SET_PLAY,  # noqa: E741
                      GameState.SET_PLAY, GameState.IN_PLAY, GameState.HALT)
STATES = (O, PRE, SET, IN, H)

# Written by hand from the rules (docs/client.md): the next state from (out of play, pre set
# play, set play, in play, halt).
EXPECTED = {
    "H": (H, H, H, H, H),
    "S": (O, O, O, O, O),
    " ": (IN, SET, SET, IN, IN),
    "s": (IN, IN, IN, IN, IN),
    "1": (O, O, O, O, O), "2": (O, O, O, O, O), "o": (O, O, O, O, O), "O": (O, O, O, O, O),
    "a": (O, O, O, O, O),
    "h": (H, H, H, H, H),
    "z": (O, O, O, O, O),
    "c": (O, PRE, SET, IN, O),
    "k": (PRE,) * 5, "K": (PRE,) * 5, "p": (PRE,) * 5, "P": (PRE,) * 5,
    "f": (SET,) * 5, "F": (SET,) * 5, "i": (SET,) * 5, "I": (SET,) * 5,
    "t": (H,) * 5, "T": (H,) * 5,
    "g": (O,) * 5, "G": (O,) * 5,
    "d": STATES, "D": STATES, "y": STATES, "Y": STATES, "r": STATES, "R": STATES,
}


def test_the_hand_table_covers_every_legacy_character():
    assert set(EXPECTED) == set(LEGACY_COMMANDS)


@pytest.mark.parametrize("char", sorted(EXPECTED))
@pytest.mark.parametrize("index", range(5))
def test_transition_cell(char, index):
    assert next_state(STATES[index], char) is EXPECTED[char][index]


def test_the_docs_table_says_the_same():
    text = DOCS.joinpath("client.md").read_text()
    names = {"out": O, "pre": PRE, "set": SET, "in": IN, "halt": H}
    rows = 0
    for line in text.splitlines():
        match = re.match(r"\| `(.)` \|([^|]*)\|([^|]*)\|([^|]*)\|([^|]*)\|([^|]*)\|", line)
        if not match:
            continue
        rows += 1
        char = match.group(1)
        cells = [cell.strip() for cell in match.groups()[1:]]
        for index, cell in enumerate(cells):
            expected = STATES[index] if cell == "=" else names[cell]
            assert EXPECTED[char][index] is expected, (char, index, cell)
    assert rows == len(LEGACY_COMMANDS)


def test_a_kickoff_for_us_then_normal_start_is_our_set_play_until_the_ball_moves():
    game = reference_layer(Team.BLUE)
    game.on_referee("S", 1.0, (0.0, 0.0))
    info = game.on_referee("K", 2.0, (0.0, 0.0))
    assert info.state is PRE and info.set_play is SetPlay.KICKOFF and info.set_play_ours
    info = game.on_referee(" ", 3.0, (0.0, 0.0))
    assert info.state is SET and info.our_set_play and info.since_s == 3.0
    assert game.on_ball(3.5, (0.03, 0.0)).state is SET      # 30 mm: not yet
    info = game.on_ball(3.6, (0.06, 0.0))                    # 60 mm >= 50 mm: in play
    assert info.state is IN and info.set_play is SetPlay.NONE


def test_their_free_kick_times_out_into_play():
    game = reference_layer(Team.BLUE)
    info = game.on_referee("f", 10.0, (1.0, 1.0))
    assert info.state is SET and info.their_set_play
    assert game.on_ball(19.9, (1.0, 1.0)).state is SET
    assert game.on_ball(20.0, (1.0, 1.0)).state is IN       # 10 s later


def test_goals_count_for_the_right_team_and_can_be_cancelled():
    game = reference_layer(Team.YELLOW)
    game.on_referee("g", 1.0)          # yellow scored: that's us
    game.on_referee("G", 2.0)
    game.on_referee("G", 3.0)
    info = game.on_referee("D", 4.0)
    assert (info.our_score, info.their_score) == (1, 1)
    assert info.state is O


def test_an_unknown_character_changes_nothing():
    game = reference_layer(Team.BLUE)
    before = game.on_referee("s", 1.0)
    assert game.on_referee("X", 2.0) == before and game.unknown_commands == 1


def test_the_layer_asks_the_teams_next_state_with_strings_and_uses_its_answer():
    calls = []

    def recording(state: str, char: str) -> str:
        calls.append((state, char))
        return {"K": "pre_set_play", " ": "set_play"}.get(char, "out_of_play")

    game = GameLayer(Team.BLUE, next_state=recording)
    game.on_referee("S", 1.0, (0.0, 0.0))
    info = game.on_referee("K", 2.0, (0.0, 0.0))
    assert info.state is PRE and info.set_play is SetPlay.KICKOFF and info.our_set_play
    info = game.on_referee(" ", 3.0, (0.0, 0.0))
    assert info.state is SET and info.set_play is SetPlay.KICKOFF   # the prepared set play
    assert game.on_ball(3.6, (0.06, 0.0)).state is IN                # the framework's part
    game.on_referee("X", 4.0)                                        # not asked: unknown
    assert calls == [("halt", "S"), ("out_of_play", "K"), ("pre_set_play", " ")]


def test_a_set_play_is_announced_only_while_the_team_says_set_play():
    game = GameLayer(Team.BLUE, next_state=lambda state, char: "out_of_play")
    info = game.on_referee("F", 1.0, (0.0, 0.0))
    assert info.state is O and info.set_play is SetPlay.NONE and info.set_play_ours is None


def test_without_a_game_section_the_simple_stand_in_never_prepares_a_set_play():
    game = GameLayer(Team.BLUE)
    assert game.next_state is simple_game_state
    visited = {game.on_referee(char, float(i)).state for i, char in enumerate(LEGACY_COMMANDS)}
    assert visited == {O, IN, H}
    assert [simple_game_state("in_play", c) for c in "HhtT s"] == ["halt"] * 4 + ["in_play"] * 2
    # it is not the exercise: a kick-off is "out of play", a card stops the game
    assert simple_game_state("pre_set_play", "K") == "out_of_play"
    assert simple_game_state("in_play", "y") == "out_of_play"


@pytest.mark.parametrize("broken", [
    lambda state, char: 1 / 0,
    lambda state, char: "playing",
    lambda state, char: None,
])
def test_a_broken_next_state_keeps_the_state_and_is_reported(broken):
    reports = []
    game = GameLayer(Team.BLUE, next_state=broken, on_fault=reports.append)
    info = game.on_referee("S", 1.0)
    assert info.state is H and info.last_command == "S"
    game.on_referee(" ", 2.0)
    assert game.faults == 2 and len(reports) == 2
    assert "'halt'" in reports[0] and "Fix next_state" in reports[0]
