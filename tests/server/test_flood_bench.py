"""``kickoff bench server --fuzz N`` (issue 16): the flood bench runs and reports every figure."""

from framework.server.bench import FLOOD_FIGURES, bench_flood


def test_a_small_flood_bench_reports_every_figure_and_no_harm():
    result = bench_flood(3000, runs=1, burners=0)
    run = result["runs"][0]
    assert run["datagrams"] == 3000
    assert set(FLOOD_FIGURES) <= set(run) and set(result["median"]) >= {
        "radio_per_second", "see_per_second", "sessions_lost", "foreign_commands"}
    assert run["sessions_lost"] == 0 and run["foreign_commands"] == 0
    assert run["uncaught_exceptions"] == 0
    assert run["player_events"][0][0] == "connected"
    assert sum(run["rejected"].values()) > 0  # the flood did reach the server
