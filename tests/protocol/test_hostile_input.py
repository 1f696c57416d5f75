"""Every decoder raises a typed InputError for every input, never anything else (issue 16, 1).

Hypothesis builds inputs from the grammar of each format and fills them with hostile values:
integers of thousands of digits (Python refuses to convert more than 4300 digits to an int, with
a plain ValueError), NaN, infinities and overflowing exponents, lists nested past the limit,
quoted strings, and bytes that are not UTF-8 (or not ASCII). Valid messages of every type have
one of their atoms swapped for a hostile one, so the values reach every field's reader. For the
protobuf formats, valid packets get hostile numbers, non-UTF-8 strings and deeply nested groups.
"""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from framework.protocol import messages as msg
from framework.protocol.errors import InputError
from framework.protocol.proto import ssl_referee_pb2 as referee_pb
from framework.protocol.proto import ssl_vision_pb2 as vision_pb
from framework.protocol.referee import LegacyRefereePacket, decode_referee
from framework.protocol.sexp import MAX_DEPTH, Atom, SList, dumps, parse
from framework.protocol.vision import decode_wrapper
from tests.protocol import strategies as s

HUGE_DIGITS = 4301  # one more than CPython's int-from-text limit

WORDS = ("init", "version", "number", "blue", "yellow", "global2", "Myname", "bye", "com",
         "say", "pass", "role", "draw", "line", "circle", "point", "text", "see", "RS", "b",
         "p", "y", "hear", "refereebox", "referee", "stage", "command", "counter", "score",
         "time-left", "positive-half", "geometry", "field", "goal", "defense", "center",
         "boundary", "robots", "error", "bad-message", "0x010203", "3", "1", "2", "99", "0")

hostile_numbers = st.one_of(
    st.integers(HUGE_DIGITS, 7000).map(lambda n: "9" * n),
    st.integers(HUGE_DIGITS, 7000).map(lambda n: "-1" + "0" * n),
    st.integers(HUGE_DIGITS, 7000).map(lambda n: "+" + "0" * n + "1"),  # small, many digits
    st.integers(20, 400).map(lambda n: "7" * n),
    st.sampled_from(["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e999", "-1e999",
                     "1e-999", "0x" + "F" * 200, "1" * 300 + "." + "5" * 300, "1e99999999999",
                     "4" * 200 + "e-180", "-0", "+0", "1.", ".5", "0x", "00003"]),
    st.integers(-2**70, 2**70).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)
hostile_atoms = st.one_of(
    hostile_numbers,
    st.sampled_from(WORDS + (",", '""', '"a b"', '"\\""', '"x"', "()", "(())", "(b)")),
    st.text(st.characters(min_codepoint=33, max_codepoint=126,
                          blacklist_characters='()",\\'), min_size=1, max_size=12),
)


def _sexp(depth: int):
    """S-expression text from the grammar, nested up to ``depth`` lists."""
    if depth == 0:
        return hostile_atoms
    lists = st.lists(_sexp(depth - 1), max_size=6).map(lambda items: f"({' '.join(items)})")
    return st.one_of(hostile_atoms, lists)


grammar_texts = st.tuples(st.sampled_from(WORDS), st.lists(_sexp(3), max_size=6)).map(
    lambda parts: f"({parts[0]} {' '.join(parts[1])})")
too_deep = st.integers(MAX_DEPTH, MAX_DEPTH + 40).map(
    lambda n: "(com " * n + "1" + ")" * n)


def _atoms(node, path=()):
    if isinstance(node, Atom):
        yield path
    else:
        for index, item in enumerate(node.items):
            yield from _atoms(item, path + (index,))


def _replace(node, path, text):
    if not path:
        return text
    items = [dumps(item) if not isinstance(item, str) else item for item in node.items]
    index = path[0]
    items[index] = _replace(node.items[index], path[1:], text)
    return f"({' '.join(items)})"


@st.composite
def mutated_messages(draw):
    """A valid message with one or two of its atoms replaced by hostile text."""
    message = draw(st.one_of(s.client_messages, s.server_messages))
    text = message.encode().decode("ascii")
    for _ in range(draw(st.integers(1, 2))):
        tree = parse(text)
        paths = list(_atoms(tree))
        path = draw(st.sampled_from(paths))
        text = _replace(tree, path, draw(hostile_atoms))
    return text


non_ascii = st.binary(min_size=1, max_size=4).filter(lambda b: any(x > 127 for x in b))


@st.composite
def with_bad_bytes(draw, texts):
    """A text with bytes that are not ASCII (and mostly not UTF-8) spliced in."""
    data = draw(texts).encode("ascii")
    at = draw(st.integers(0, len(data)))
    return data[:at] + draw(non_ascii) + data[at:]


def _decodes_or_refuses(decode, data) -> None:
    try:
        decode(data)
    except InputError as error:
        assert error.reason and isinstance(error.reason, str)
        assert error.position is None or 0 <= error.position <= max(len(data), 1 << 20)


HOSTILE = settings(max_examples=600, deadline=None, database=None,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                          HealthCheck.filter_too_much,
                                          HealthCheck.large_base_example])


@HOSTILE
@given(st.one_of(grammar_texts, mutated_messages(), too_deep))
def test_client_and_server_decoders_raise_only_input_errors_for_hostile_text(text):
    data = text.encode("ascii")
    for decode in (msg.decode_client, msg.decode_server):
        _decodes_or_refuses(decode, data)
        _decodes_or_refuses(decode, text)


@HOSTILE
@given(st.one_of(with_bad_bytes(grammar_texts), with_bad_bytes(mutated_messages())))
def test_bytes_that_are_not_ascii_raise_only_input_errors(data):
    for decode in (msg.decode_client, msg.decode_server):
        _decodes_or_refuses(decode, data)


def test_an_integer_of_4301_digits_is_refused_with_the_field_it_was_in():
    huge = "9" * HUGE_DIGITS
    cases = [
        (f"(init (version 1) (number {huge}) (blue) (global2) (Myname x))", "RoboNum"),
        (f"(init (version {huge}) (number 1) (blue) (global2) (Myname x))", "VerNum"),
        (f"(com (100 0 0 {huge} 0 0))", "KM"),
        (f"(com (100 0 0 0 {huge} 0))", "KP"),
        (f"(com (100 0 0 0 0 {huge}))", "DM"),
        (f"(say (pass 3 {huge} 3 (0 , 0) (1 , 1) 1))", "receiver"),
    ]
    for text, field in cases:
        try:
            msg.decode_client(text.encode())
        except msg.MessageError as error:
            assert field in error.reason and f"{HUGE_DIGITS} digits" in error.reason
            assert error.position == text.index(huge)
        else:
            raise AssertionError(f"{text[:40]}... was accepted")
    server = f"(hear 1 {huge} (role 1 0x000001))"
    try:
        msg.decode_server(server.encode())
    except msg.MessageError as error:
        assert "IDNum" in error.reason
    else:
        raise AssertionError("hear with a huge IDNum was accepted")


# --- the protobuf formats ------------------------------------------------------------------

floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32),
                   st.sampled_from([float("nan"), float("inf"), -float("inf"), 3.4e38]))
doubles = st.floats(allow_nan=True, allow_infinity=True)
bad_utf8 = st.binary(max_size=8).map(lambda b: b + b"\xff\xfe\xc3")


def _deep_group(depth: int, number: int) -> bytes:
    start, end = bytes([number << 3 | 3]), bytes([number << 3 | 4])
    return start * depth + end * depth


@st.composite
def hostile_vision(draw):
    packet = vision_pb.SSL_WrapperPacket()
    detection = packet.detection
    detection.frame_number = draw(st.integers(0, 2**32 - 1))
    detection.t_capture = draw(doubles)
    detection.t_sent = draw(doubles)
    detection.camera_id = draw(st.integers(0, 2**32 - 1))
    for _ in range(draw(st.integers(0, 3))):
        detection.balls.add(confidence=draw(floats), x=draw(floats), y=draw(floats),
                            pixel_x=0, pixel_y=0)
    for _ in range(draw(st.integers(0, 3))):
        robot = detection.robots_blue.add(confidence=draw(floats), x=draw(floats),
                                          y=draw(floats), pixel_x=0, pixel_y=0,
                                          robot_id=draw(st.integers(0, 2**32 - 1)))
        if draw(st.booleans()):
            robot.orientation = draw(floats)
    if draw(st.booleans()):
        size = packet.geometry.field
        size.field_length = draw(st.integers(-2**31, 2**31 - 1))
        size.field_width = draw(st.integers(-2**31, 2**31 - 1))
        size.goal_width = draw(st.integers(-2**31, 2**31 - 1))
        size.goal_depth = draw(st.integers(-2**31, 2**31 - 1))
        size.boundary_width = draw(st.integers(-2**31, 2**31 - 1))
        line = size.field_lines.add(thickness=draw(floats))
        line.p1.x, line.p1.y, line.p2.x, line.p2.y = (draw(floats) for _ in range(4))
        calib = packet.geometry.calib.add(camera_id=1, focal_length=draw(floats),
                                          principal_point_x=0, principal_point_y=0,
                                          distortion=0, q0=0, q1=0, q2=0, q3=0, tx=0, ty=0,
                                          tz=draw(floats))
        del calib
    data = packet.SerializePartialToString()
    if packet.HasField("geometry"):
        # a line name that is not UTF-8: field_lines (6) -> name (1), spliced into geometry
        name = draw(bad_utf8)
        line_bytes = b"\x0a" + bytes([len(name)]) + name
        field_bytes = b"\x32" + bytes([len(line_bytes)]) + line_bytes
        data += b"\x12" + bytes([len(field_bytes) + 2]) + b"\x0a" + bytes([len(field_bytes)]) \
            + field_bytes
    tail = draw(st.sampled_from([b"", _deep_group(draw(st.integers(50, 300)), 15),
                                 b"\x0a" * 200, b"\x7a\xff\xff\xff\xff\x0f"]))
    return data + tail


@HOSTILE
@given(hostile_vision())
def test_vision_decoder_raises_only_vision_errors_for_hostile_packets(data):
    _decodes_or_refuses(decode_wrapper, data)


@st.composite
def hostile_referee(draw):
    message = referee_pb.Referee()
    message.packet_timestamp = draw(st.integers(0, 2**64 - 1))
    message.stage = draw(st.sampled_from(list(referee_pb.Referee.Stage.values())))
    message.command = draw(st.sampled_from(list(referee_pb.Referee.Command.values())))
    message.command_counter = draw(st.integers(0, 2**32 - 1))
    message.command_timestamp = draw(st.integers(0, 2**64 - 1))
    message.stage_time_left = draw(st.integers(-2**63, 2**63 - 1))
    for team in (message.yellow, message.blue):
        team.name = ""
        for name in ("score", "red_cards", "yellow_cards", "timeouts", "goalkeeper"):
            setattr(team, name, draw(st.integers(0, 2**32 - 1)))
        team.timeout_time = draw(st.integers(0, 2**32 - 1))
        team.yellow_card_times.extend(draw(st.lists(st.integers(0, 2**32 - 1), max_size=3)))
    if draw(st.booleans()):
        message.designated_position.x = draw(floats)
        message.designated_position.y = draw(floats)
    data = message.SerializeToString()
    # a status message (field 20) and a source identifier (field 18) that are not UTF-8
    for number in (18, 20):
        text = draw(bad_utf8)
        data += _length_field(number, text)
    tail = draw(st.sampled_from([b"", _deep_group(draw(st.integers(50, 300)), 15)]))
    return data + tail


def _length_field(number: int, body: bytes) -> bytes:
    tag = number << 3 | 2
    tag_bytes = bytes([tag & 0x7F | 0x80, tag >> 7]) if tag > 127 else bytes([tag])
    return tag_bytes + bytes([len(body)]) + body


@HOSTILE
@given(hostile_referee())
def test_referee_decoders_raise_only_referee_errors_for_hostile_packets(data):
    _decodes_or_refuses(decode_referee, data)
    _decodes_or_refuses(LegacyRefereePacket.decode, data[:6])


def test_the_grammar_reaches_lists_and_atoms():
    # The strategies above must produce what they claim: a check that cannot pass vacuously.
    tree = parse("(com (1 2 3))")
    assert isinstance(tree, SList) and list(_atoms(tree)) == [(0,), (1, 0), (1, 1), (1, 2)]
    assert _replace(tree, (1, 2), "9" * 5) == "(com (1 2 99999))"


def test_leading_zeros_do_not_count_towards_the_digits():
    zeros = "0" * 4400  # more digits than int() takes from text, all but one of them zeros
    com = msg.decode_client(f"(com (100 0 0 +{zeros}1 -00 3))".encode())
    assert com.options == (1, 0, 3)
