"""The league's standings as files: ``standings.csv``, ``ratings.png`` and ``index.html``.

The page is static (open it from the disk, no server): the table, the plot of every rating with
its uncertainty over the rounds, and every match with its score and the command that replays
it in the GUI (``kickoff replay OUT/matches/<id>/match.log``; the file itself is linked).
"""

from __future__ import annotations

import csv
import html
import io
from pathlib import Path

from framework.grading.storage import write_atomic

COLUMNS = ("rank", "name", "mu", "sigma", "ordinal", "points", "played", "won", "drawn", "lost",
           "goals_for", "goals_against", "goal_difference", "fouls", "faults", "forfeits")


def standings_csv(doc: dict) -> str:
    """One row per entrant, best first (the columns of :data:`COLUMNS`)."""
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(COLUMNS)
    for rank, row in enumerate(doc["standings"], 1):
        writer.writerow([rank] + [row[column] for column in COLUMNS[1:]])
    return stream.getvalue()


def plot_ratings(doc: dict, path: Path) -> None:
    """Every entrant's rating mu over the rounds with a band of +-1 sigma (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    figure, axes = plt.subplots(figsize=(9, 5.5), dpi=100)
    for row in doc["standings"]:
        history = row["history"]
        rounds = list(range(len(history)))
        mu = [m for m, _ in history]
        sigma = [s for _, s in history]
        line, = axes.plot(rounds, mu, marker="o", markersize=3, label=row["name"])
        axes.fill_between(rounds, [m - s for m, s in zip(mu, sigma)],
                          [m + s for m, s in zip(mu, sigma)], color=line.get_color(),
                          alpha=0.12)
    from matplotlib.ticker import MaxNLocator

    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes.set_xlabel("after round (0: before the first)")
    axes.set_ylabel("rating mu (band: +-1 sigma)")
    axes.set_title(f"League ratings (OpenSkill Plackett-Luce), {doc['format']}, "
                   f"{doc['rounds']} rounds")
    axes.grid(alpha=0.3)
    axes.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def page(doc: dict) -> str:
    """The standings page (HTML)."""
    e = html.escape
    options = doc["options"]
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>League standings</title>",
        "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
        "td.l,th.l{text-align:left}code{background:#f4f4f4;padding:1px 4px}</style>",
        "</head><body><h1>League standings</h1>",
        f"<p>{e(doc['format'])}, {doc['rounds']} rounds, {len(doc['matches'])} matches of "
        f"{options['duration_s']:g} s with {options['robots']} robots a side, league seed "
        f"{options['seed']}. Ratings: OpenSkill Plackett-Luce (mu starts at 25, sigma at "
        f"8.33); the table is ranked by the conservative rating mu - 3 sigma. Points: win 3, "
        f"draw 1.</p>",
        "<table><tr><th>#</th><th class='l'>team</th><th>mu</th><th>sigma</th>"
        "<th>mu-3&sigma;</th><th>pts</th><th>P</th><th>W</th><th>D</th><th>L</th>"
        "<th>goals</th><th>diff</th><th>fouls</th><th>faults</th></tr>",
    ]
    for rank, row in enumerate(doc["standings"], 1):
        parts.append(
            f"<tr><td>{rank}</td><td class='l'>{e(row['name'])}</td><td>{row['mu']:.2f}</td>"
            f"<td>{row['sigma']:.2f}</td><td>{row['ordinal']:.2f}</td><td>{row['points']}</td>"
            f"<td>{row['played']}</td><td>{row['won']}</td><td>{row['drawn']}</td>"
            f"<td>{row['lost']}</td><td>{row['goals_for']}:{row['goals_against']}</td>"
            f"<td>{row['goal_difference']:+d}</td><td>{row['fouls']}</td>"
            f"<td>{row['faults']}</td></tr>")
    parts.append("</table>")
    if doc.get("excluded"):
        parts.append("<h2>Left out (the team does not load)</h2><ul>")
        for name, problem in sorted(doc["excluded"].items()):
            parts.append(f"<li>{e(name)}: <pre>{e(problem)}</pre></li>")
        parts.append("</ul>")
    parts.append("<h2>Ratings over the rounds</h2><img src='ratings.png' alt='ratings'>")
    parts.append("<h2>Matches</h2><p>Watch one in the GUI with the command beside it (run it "
                 "in this folder).</p>")
    current = None
    for match in doc["matches"]:
        if match["round"] != current:
            if current is not None:
                parts.append("</table>")
            current = match["round"]
            bye = doc["byes"][current - 1] if current - 1 < len(doc["byes"]) else None
            parts.append(f"<h3>Round {current}</h3>"
                         + (f"<p>{e(bye)} sits out.</p>" if bye else "")
                         + "<table><tr><th class='l'>blue</th><th>score</th>"
                         "<th class='l'>yellow</th><th>fouls</th><th>faults</th><th>seed</th>"
                         "<th class='l'>replay</th></tr>")
        note = f" (forfeit by {match['forfeit']})" if match["forfeit"] else ""
        log = match["log"]
        parts.append(
            f"<tr><td class='l'>{e(match['blue'])}</td><td>{match['score']['blue']} : "
            f"{match['score']['yellow']}{e(note)}</td><td class='l'>{e(match['yellow'])}</td>"
            f"<td>{match['fouls']['blue']} : {match['fouls']['yellow']}</td>"
            f"<td>{match['faults']['blue']} : {match['faults']['yellow']}</td>"
            f"<td>{match['seed']}</td><td class='l'><a href='{e(log)}'>match.log</a> "
            f"<code>kickoff replay {e(log)}</code></td></tr>")
    if current is not None:
        parts.append("</table>")
    parts.append("<p>Also: <a href='standings.csv'>standings.csv</a>, "
                 "<a href='league.json'>league.json</a>.</p></body></html>")
    return "\n".join(parts) + "\n"


def write_all(doc: dict, out: Path) -> None:
    """``standings.csv``, ``ratings.png`` and ``index.html`` in ``out``."""
    write_atomic(out / "standings.csv", standings_csv(doc))
    plot_ratings(doc, out / "ratings.png")
    write_atomic(out / "index.html", page(doc))
