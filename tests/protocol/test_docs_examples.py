"""Every example in docs/protocol.md decodes, and re-encodes to a message that decodes the same."""

import re

import pytest

from framework.protocol import messages as msg
from tests.paths import DOCS

DOC = DOCS / "protocol.md"
EXAMPLES = re.findall(r"```sexp (client|server)\n(.*?)\n```", DOC.read_text(), re.S)


def test_the_protocol_page_has_an_example_of_every_message():
    heads = {(side, re.match(r"\((\w+)", text).group(1)) for side, text in EXAMPLES}
    for head in msg.CLIENT_MESSAGES:
        assert ("client", head) in heads, f"docs/protocol.md has no example of ({head} ...)"
    for head in msg.SERVER_MESSAGES:
        assert ("server", head) in heads, f"docs/protocol.md has no example of ({head} ...)"
    inner = {m.group(1) for _, text in EXAMPLES for m in re.finditer(r"\((\w+) ", text)}
    assert set(msg.INNER_MESSAGES) <= inner


@pytest.mark.parametrize("side,text", EXAMPLES, ids=[t[:40] for _, t in EXAMPLES])
def test_each_example_is_a_valid_message(side, text):
    decode = msg.decode_client if side == "client" else msg.decode_server
    message = decode(text.encode())
    assert decode(message.encode()) == message
