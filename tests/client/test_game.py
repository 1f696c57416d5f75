"""The game layer: every legacy referee character in every state, cell by cell, and set plays."""

import re

import pytest

from framework.client.game import GameLayer, GameState, SetPlay, next_state
from framework.protocol.referee import LEGACY_COMMANDS
from framework.world.state import Team
from tests.paths import DOCS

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
    game = GameLayer(Team.BLUE)
    game.on_referee("S", 1.0, (0.0, 0.0))
    info = game.on_referee("K", 2.0, (0.0, 0.0))
    assert info.state is PRE and info.set_play is SetPlay.KICKOFF and info.set_play_ours
    info = game.on_referee(" ", 3.0, (0.0, 0.0))
    assert info.state is SET and info.our_set_play and info.since_s == 3.0
    assert game.on_ball(3.5, (0.03, 0.0)).state is SET      # 30 mm: not yet
    info = game.on_ball(3.6, (0.06, 0.0))                    # 60 mm >= 50 mm: in play
    assert info.state is IN and info.set_play is SetPlay.NONE


def test_their_free_kick_times_out_into_play():
    game = GameLayer(Team.BLUE)
    info = game.on_referee("f", 10.0, (1.0, 1.0))
    assert info.state is SET and info.their_set_play
    assert game.on_ball(19.9, (1.0, 1.0)).state is SET
    assert game.on_ball(20.0, (1.0, 1.0)).state is IN       # 10 s later


def test_goals_count_for_the_right_team_and_can_be_cancelled():
    game = GameLayer(Team.YELLOW)
    game.on_referee("g", 1.0)          # yellow scored: that's us
    game.on_referee("G", 2.0)
    game.on_referee("G", 3.0)
    info = game.on_referee("D", 4.0)
    assert (info.our_score, info.their_score) == (1, 1)
    assert info.state is O


def test_an_unknown_character_changes_nothing():
    game = GameLayer(Team.BLUE)
    before = game.on_referee("s", 1.0)
    assert game.on_referee("X", 2.0) == before and game.unknown_commands == 1
