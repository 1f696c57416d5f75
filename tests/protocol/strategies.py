"""Hypothesis strategies producing every message of the client protocol."""

from hypothesis import strategies as st

from framework.protocol import messages as msg
from framework.world.state import Team

finite = st.floats(min_value=-1e7, max_value=1e7, allow_nan=False, allow_infinity=False)
non_negative = st.floats(min_value=0, max_value=1e5, allow_nan=False, allow_infinity=False)
numbers = st.integers(1, msg.MAX_ROBOT_NUMBER)
teams = st.sampled_from(list(Team))
names = st.from_regex(msg.NAME_PATTERN, fullmatch=True)
points = st.tuples(finite, finite)
enum_names = st.from_regex(r"[A-Z][A-Z0-9_]{0,20}", fullmatch=True)

passes = st.builds(msg.Pass, receiver=numbers, wait_s=non_negative, wait_mm=points,
                   target_mm=points, sender=numbers)
roles = st.builds(msg.Role, sender=numbers, role_id=st.integers(0, msg.ROLE_ID_MAX))
referee_boxes = st.builds(msg.RefereeBox, num=st.integers(0, 127))
referee_states = st.builds(msg.RefereeState, stage=enum_names, command=enum_names,
                           counter=st.integers(0, 2**32 - 1), blue_score=st.integers(0, 255),
                           yellow_score=st.integers(0, 255), time_left_s=finite,
                           positive_half=teams)

inits = st.one_of(
    st.builds(msg.Init, version=st.sampled_from(msg.PROTOCOL_VERSIONS), number=numbers,
              team=teams, name=names),
    st.builds(msg.Init, version=st.just(2), number=numbers, team=teams, name=names,
              key=st.from_regex(msg.KEY_PATTERN, fullmatch=True)))
coms = st.builds(msg.Com, vel_mmps=non_negative, dir_deg=finite, omega_degps=finite,
                 kick_mode=st.integers(0, 1), kick_power=st.integers(0, 15),
                 dribble_mode=st.integers(0, 3))
says = st.builds(msg.Say, message=st.one_of(passes, roles))
draw_shapes = st.one_of(
    st.tuples(st.just("line"), finite, finite, finite, finite),
    st.tuples(st.just("circle"), finite, finite, non_negative),
    st.tuples(st.just("point"), finite, finite),
    st.tuples(st.just("text"), finite, finite,
              st.from_regex(r'[ !#-\[\]-~]{1,40}', fullmatch=True)))
draws = st.builds(msg.Draw, shapes=st.lists(draw_shapes, max_size=6).map(tuple))
client_messages = st.one_of(inits, st.just(msg.Bye()), coms, says, draws)

balls = st.one_of(
    st.builds(msg.SeenBall, x_mm=finite, y_mm=finite),
    st.builds(msg.SeenBall, x_mm=finite, y_mm=finite, vx_mmps=finite, vy_mmps=finite))
robots = st.one_of(
    st.builds(msg.SeenRobot, team=teams, number=numbers, x_mm=finite, y_mm=finite,
              dir_deg=finite),
    st.builds(msg.SeenRobot, team=teams, number=numbers, x_mm=finite, y_mm=finite,
              dir_deg=finite, vx_mmps=finite, vy_mmps=finite, omega_degps=finite))
sees = st.builds(msg.See, time_s=finite, ball=st.one_of(st.none(), balls),
                 robots=st.lists(robots, max_size=12).map(tuple))
hears = st.one_of(
    st.builds(msg.Hear, time_s=finite, sender=numbers, message=st.one_of(passes, roles)),
    st.builds(msg.Hear, time_s=finite, sender=st.just(msg.REFEREE_ID),
              message=st.one_of(referee_boxes, referee_states)))
geometries = st.builds(msg.Geometry, *([non_negative] * 10), robots_per_team=numbers)
errors = st.builds(msg.Error, code=st.from_regex(msg.ERROR_CODE_PATTERN, fullmatch=True),
                   text=st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=60))
init_replies = st.builds(msg.InitReply, version=st.sampled_from(msg.PROTOCOL_VERSIONS),
                         number=numbers)
server_messages = st.one_of(init_replies, sees, hears, geometries, errors)
