"""Fuzzing the server's receive paths: 100,000 generated datagrams, none may do harm.

Hypothesis draws 1,000 batches of 100 datagrams: valid messages of every type, the same with
flipped bytes, cuts and splices, and raw bytes, sent from an honest client, from a second client
with a session, and from a stranger. Vision and referee inputs get their share. Afterwards:
nothing raised, every rejection was counted, nobody but the honest client changed its robot, and
no output went to an address that has not spoken to the server.
"""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from framework.protocol import messages as msg
from framework.server.core import ServerConfig, ServerCore
from framework.world.state import Team
from tests.protocol import strategies as s

HONEST = ("127.0.0.1", 41001)
SECOND = ("127.0.0.1", 41002)
STRANGER = ("127.0.0.1", 41003)
BATCHES = 1000
BATCH_SIZE = 100


SOURCES = ("second", "stranger", "vision", "referee", "legacy")


def mutate(rng, pool):
    """One datagram derived from the pool of valid encodings: kept, flipped, cut, spliced, raw."""
    base = rng.choice(pool)
    kind = rng.random()
    if kind < 0.2:
        return base
    if kind < 0.45:
        index = rng.randrange(len(base))
        return base[:index] + bytes([rng.randrange(256)]) + base[index + 1:]
    if kind < 0.65:
        return base[:rng.randrange(len(base) + 1)]
    if kind < 0.85:
        other = rng.choice(pool)
        return base[:rng.randrange(len(base) + 1)] + other[rng.randrange(len(other) + 1):]
    if kind < 0.995:
        return rng.randbytes(rng.randrange(65))
    return b"(com (" + b"9" * rng.randrange(8000, 70000) + b" 0 0))"


# Hypothesis draws the valid messages and a seed; the batch of 100 datagrams is derived from them
# (drawing 100 structured values per example directly would make the run take minutes).
batch = st.tuples(st.lists(st.one_of(s.client_messages, s.server_messages), min_size=1,
                           max_size=8),
                  st.integers(0, 2**32 - 1))


def derive(messages, seed):
    import random
    rng = random.Random(seed)
    pool = [message.encode() for message in messages]
    return [(rng.choice(SOURCES), mutate(rng, pool)) for _ in range(BATCH_SIZE)]


counted = {"datagrams": 0}


@settings(max_examples=BATCHES, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(batch)
def test_no_datagram_can_crash_the_server_or_command_anothers_robot(drawn):
    datagrams = derive(*drawn)
    core = ServerCore(ServerConfig())
    core.on_datagram(HONEST, msg.Init(1, 1, Team.BLUE, "honest").encode(), 0.0)
    core.on_datagram(HONEST, b"(com (1234 10 20 1 2 3))", 0.0)
    core.on_datagram(SECOND, msg.Init(2, 2, Team.BLUE, "second").encode(), 0.0)
    honest_command = core.command_for(Team.BLUE, 1)
    known = {HONEST, SECOND, STRANGER}
    for index, (where, data) in enumerate(datagrams):
        now = index * 0.001
        if where == "vision":
            core.on_vision(data, now)
            outputs = []
        elif where in ("referee", "legacy"):
            outputs = core.on_referee(data, now, legacy=where == "legacy")
        else:
            outputs = core.on_datagram(SECOND if where == "second" else STRANGER, data, now)
        for address, payload in outputs:
            assert address in known and isinstance(payload, bytes)
        counted["datagrams"] += 1
    assert core.command_for(Team.BLUE, 1) == honest_command
    assert core.sessions.owner(Team.BLUE, 1).address == HONEST
    for session in core.sessions:
        assert session.address in (HONEST, SECOND, STRANGER)
    handled = core.counters["client.datagrams"] + core.counters["vision.packets"] + \
        core.counters["referee.packets"]
    assert handled == BATCH_SIZE + 3
    core.on_frame(1.0)
    core.radio_packets(1.0)


def test_the_fuzzer_sent_at_least_100000_datagrams():
    # Runs after the fuzz test in file order; on its own (-k) it has nothing to check.
    if counted["datagrams"]:
        assert counted["datagrams"] >= BATCHES * BATCH_SIZE
