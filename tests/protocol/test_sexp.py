"""The generic S-expression reader/writer: awkward strings, positions, limits."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from framework.protocol.errors import SexpError
from framework.protocol.sexp import (
    MAX_DEPTH,
    MAX_TEXT_LENGTH,
    Atom,
    Quoted,
    SList,
    Symbol,
    dumps,
    format_float,
    parse,
)

# Strings that must read and write back to the same tree (text compared after one normalisation).
AWKWARD = [
    "(bye)",
    "(  bye  )",
    "(\tbye\r\n)",
    "(a (b (c (d))))",
    "(())",
    "(pass 3 2 3.0 (1000 , 500) (2000 , 0) 4)",
    "(pass 3 2 3.0 (1000,500) (2000 ,0) 4)",
    '(error x "with \\"quotes\\" and \\\\ backslash")',
    '(say "")',
    "(x -0.5 +3 1e-3 .5 0xAABCDD)",
    "(a(b)c)",
    "(%$#@! ~`'| ;;)",
]


@pytest.mark.parametrize("text", AWKWARD)
def test_awkward_strings_round_trip(text):
    tree = parse(text)
    canonical = dumps(tree)
    assert parse(canonical) == parse(dumps(parse(canonical)))
    assert dumps(parse(canonical)) == canonical


def test_commas_are_separate_atoms_with_or_without_spaces():
    spaced = parse("(p (1 , 2))")
    tight = parse("(p (1,2))")
    assert [a.text for a in spaced[1].items] == ["1", ",", "2"]
    assert [a.text for a in tight[1].items] == ["1", ",", "2"]


def test_positions_point_at_the_start_of_each_node():
    tree = parse('(init (version 1) "q")')
    assert tree.position == 0
    assert tree[0] == Atom("init", 1)
    assert tree[1].position == 6
    assert tree[1][1] == Atom("1", 15)
    assert tree[2] == Atom("q", 18, quoted=True)


MALFORMED = [
    ("", 0, "empty message"),
    ("   ", 0, "empty message"),
    ("bye", 0, "must be a list"),
    ("(bye", 0, "not closed"),
    ("(a (b)", 0, "not closed"),
    ("(bye))", 5, "after the end"),
    (")", 0, "without a matching"),
    ("(bye) (bye)", 6, "after the end"),
    ('(say "abc)', 5, "unterminated"),
    ('(say "a\nb")', 5, "unterminated"),
    ("(a\x00)", 2, "control character 0x00"),
    ("(a\x7f)", 2, "control character 0x7F"),
    (b"(caf\xc3\xa9)", 4, "0xC3 is not ASCII"),
    ("(caf\u00e9)", 4, "not ASCII"),
    ("(" * (MAX_DEPTH + 1) + ")" * (MAX_DEPTH + 1), MAX_DEPTH, "nested deeper"),
    ("(" + "a " * MAX_TEXT_LENGTH + ")", MAX_TEXT_LENGTH, "limit is"),
]


@pytest.mark.parametrize("text,position,reason", MALFORMED)
def test_malformed_text_is_refused_with_its_position(text, position, reason):
    with pytest.raises(SexpError) as caught:
        parse(text)
    assert caught.value.position == position
    assert reason in caught.value.reason


def test_deepest_allowed_nesting_parses():
    text = "(" * MAX_DEPTH + ")" * MAX_DEPTH
    assert isinstance(parse(text), SList)


def test_writer_refuses_what_it_cannot_write():
    with pytest.raises(ValueError):
        dumps([Symbol("a b")])
    with pytest.raises(ValueError):
        dumps([float("nan")])
    with pytest.raises(TypeError):
        dumps([True])
    with pytest.raises(ValueError):
        dumps([Quoted("line\nbreak")])


def test_floats_are_written_exactly_and_compactly():
    assert format_float(3.0) == "3"
    assert format_float(-0.0) == "0"
    assert format_float(1234.5) == "1234.5"
    assert float(format_float(0.1 + 0.2)) == 0.1 + 0.2
    assert float(format_float(1e-300)) == 1e-300


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_every_finite_float_reads_back_exactly(value):
    assert float(format_float(value)) == value


_bare = st.text(alphabet=st.characters(min_codepoint=33, max_codepoint=126,
                                       blacklist_characters='()",'), min_size=1, max_size=8)
_quoted = st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=126), max_size=8)
_trees = st.recursive(
    st.one_of(_bare.map(Symbol), _quoted.map(Quoted), st.integers(-10**6, 10**6)),
    lambda children: st.lists(children, max_size=5), max_leaves=20)


@given(st.lists(_trees, max_size=5))
def test_any_tree_written_then_read_gives_the_same_text(tree):
    text = dumps(tree)
    assert dumps(parse(text)) == text


@given(st.binary(max_size=200))
def test_random_bytes_raise_only_sexp_errors(data):
    try:
        parse(data)
    except SexpError:
        pass
