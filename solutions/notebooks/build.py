"""Write the nbgrader source notebooks of the mathematical exercises (run from the repository).

``python solutions/notebooks/build.py`` rewrites ``kicking.ipynb``, ``safety.ipynb``,
``danger.ipynb``, ``planning.ipynb`` and ``roles.ipynb`` next to this file. They are nbgrader
*source* notebooks: solution cells hold ``### BEGIN SOLUTION`` / ``### END SOLUTION``, test cells
are autograded and locked, and one task cell per notebook holds the points of the exercise's
``.py`` part (graded by ``kickoff grade``; the instructor enters that score there as a manual
grade). Student versions come from ``nbgrader generate_assignment``. Expected values in the test
cells are worked by hand from the paper's numbers, never taken from the solution cells.

Every notebook draws its pictures with matplotlib (Agg, no window needed) from the student's own
functions, saves them as PNG files beside the notebook and shows them below the cell. The numbers
the notebooks start from (field, robot, the paper's parameters, the role table) are read here
from their one home in the repository, so a notebook cannot drift from the framework.
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))  # the repository: solutions/ is not an installed package

from framework.client.role_table import TABLE_FILE  # noqa: E402
from framework.world.field import field_by_name  # noqa: E402
from framework.world.robot import robot_by_name  # noqa: E402
from solutions.paper_parameters import (  # noqa: E402
    danger_parameters,
    planning_parameters,
    reflective_kick_parameters,
)

FIELD = field_by_name("ssl2010")
ROBOT_RADIUS = robot_by_name().body.radius_m
KICK = reflective_kick_parameters()
DANGER_PARAMETERS = danger_parameters()
PLANNING = planning_parameters()


def solution(grade_id: str, source: str):
    cell = new_code_cell(source)
    cell.metadata["nbgrader"] = {"grade": False, "solution": True, "locked": False,
                                 "task": False, "grade_id": grade_id, "schema_version": 3}
    return cell


def tests(grade_id: str, points: float, source: str):
    cell = new_code_cell(source)
    cell.metadata["nbgrader"] = {"grade": True, "solution": False, "locked": True,
                                 "task": False, "points": points, "grade_id": grade_id,
                                 "schema_version": 3}
    return cell


def task(grade_id: str, points: float, text: str):
    cell = new_markdown_cell(text)
    cell.metadata["nbgrader"] = {"grade": False, "solution": False, "locked": True,
                                 "task": True, "points": points, "grade_id": grade_id,
                                 "schema_version": 3}
    return cell


def plain(source: str):
    return new_code_cell(source)


def graded_elsewhere(exercise: str, module: str, points: float, how: str):
    """The task cell that holds the points of the exercise's ``.py`` part."""
    return task("scenario_score", points,
                f"**Graded from your `{module}`** ({how}): `kickoff grade --exercise {exercise}` "
                f"gives that part its points and your instructor enters them here. Try it "
                f"yourself with `kickoff check {exercise}`. Nothing to write in this cell.")


def pictures() -> str:
    """The code cell every notebook draws with: the field, and ``show`` (save, then display)."""
    f = FIELD
    return (
        "import matplotlib\n"
        "matplotlib.use('Agg')  # headless: pictures are drawn without a window, also on the "
        "grader\n"
        "from matplotlib.figure import Figure\n"
        "from matplotlib.patches import Arc, Circle, Polygon, Rectangle\n"
        "from IPython.display import Image, display\n\n"
        "# The 2010 field (framework/world/fields.toml, [ssl2010]) in m. We defend the goal at "
        "x < 0.\n"
        f"HALF_LENGTH, HALF_WIDTH = {f.half_length_m!r}, {f.half_width_m!r}\n"
        f"GOAL_WIDTH, GOAL_DEPTH = {f.goal_width_m!r}, {f.goal_depth_m!r}\n"
        f"CENTRE_RADIUS = {f.center_circle_radius_m!r}\n"
        f"DEFENSE_RADIUS, DEFENSE_STRETCH = {f.defense_radius_m!r}, {f.defense_stretch_m!r}\n\n\n"
        "def draw_field(axes):\n"
        "    \"\"\"Draw the field lines, the centre circle, both defense areas and both "
        "goals.\"\"\"\n"
        "    line = {'color': 'tab:gray', 'lw': 1}\n"
        "    axes.add_patch(Rectangle((-HALF_LENGTH, -HALF_WIDTH), 2 * HALF_LENGTH, "
        "2 * HALF_WIDTH,\n"
        "                             fill=False, **line))\n"
        "    axes.plot([0, 0], [-HALF_WIDTH, HALF_WIDTH], **line)\n"
        "    axes.add_patch(Circle((0, 0), CENTRE_RADIUS, fill=False, **line))\n"
        "    half_stretch, size = DEFENSE_STRETCH / 2, 2 * DEFENSE_RADIUS\n"
        "    for side in (-1, 1):  # -1: our goal, +1: the opponent's\n"
        "        x = side * HALF_LENGTH\n"
        "        front = x - side * DEFENSE_RADIUS\n"
        "        axes.plot([front, front], [-half_stretch, half_stretch], **line)\n"
        "        upper, lower = ((0, 90), (270, 360)) if side < 0 else ((90, 180), (180, 270))\n"
        "        for y, (start, end) in ((half_stretch, upper), (-half_stretch, lower)):\n"
        "            axes.add_patch(Arc((x, y), size, size, theta1=start, theta2=end, **line))\n"
        "        back = x + side * GOAL_DEPTH\n"
        "        axes.plot([x, back, back, x], [GOAL_WIDTH / 2, GOAL_WIDTH / 2, -GOAL_WIDTH / 2,\n"
        "                                       -GOAL_WIDTH / 2], color='black', lw=2)\n"
        "    axes.set_aspect('equal')\n"
        "    axes.set_xlabel('x (m)')\n"
        "    axes.set_ylabel('y (m)')\n\n\n"
        "def show(figure, name):\n"
        "    \"\"\"Save ``figure`` as the PNG file ``name`` beside this notebook and show it here."
        "\"\"\"\n"
        "    figure.savefig(name, dpi=80, bbox_inches='tight')\n"
        "    display(Image(filename=name))")


KICKING = [
    new_markdown_cell(
        "# Reflective kick (Eq. 15, section 6.2)\n\n"
        "A ball rolls towards our robot at speed v. Angles are measured from r, the direction "
        "from the robot back to where the ball comes from: the robot's front points at theta, "
        "and the ball must leave at phi (phi = 0 sends it straight back). The ball leaves with "
        "normal speed `e2 v cos(theta) + a` and tangential speed `e1 v sin(theta)` "
        f"(e1 = {KICK.tangential_restitution}, e2 = {KICK.normal_restitution}, "
        f"a = {KICK.kick_speed_mps:g} m/s), so it goes to "
        "`theta + atan2(e1 v sin theta, e2 v cos theta + a)`. We want that to be phi: solve "
        "`g(theta) = theta + atan2(...) - phi = 0` with Newton's method."),
    plain("import math\n"
          f"E1, E2, A = {KICK.tangential_restitution!r}, {KICK.normal_restitution!r}, "
          f"{KICK.kick_speed_mps!r}"),
    solution("residual",
             "def eq15_residual(theta, phi, v):\n"
             "    \"\"\"g(theta) of Eq. 15 in rad: how far the ball misses phi.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    return theta + math.atan2(E1 * v * math.sin(theta),\n"
             "                              E2 * v * math.cos(theta) + A) - phi\n"
             "    ### END SOLUTION"),
    tests("residual_tests", 2,
          "# theta = 0.3, phi = 0.5, v = 2: 0.3 + atan2(0.384176, 2.649629) - 0.5 = -0.056011\n"
          "assert abs(eq15_residual(0.3, 0.5, 2.0) - (-0.0560109)) < 1e-6\n"
          "assert eq15_residual(0.0, 0.0, 3.0) == 0.0"),
    solution("newton",
             "def solve(phi, v, theta=None, steps=50):\n"
             "    \"\"\"theta (rad) with g(theta) = 0, by Newton's method (slope by central "
             "difference).\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    theta = phi if theta is None else theta\n"
             "    for _ in range(steps):\n"
             "        h = 1e-7\n"
             "        slope = (eq15_residual(theta + h, phi, v) "
             "- eq15_residual(theta - h, phi, v)) / (2 * h)\n"
             "        step = eq15_residual(theta, phi, v) / slope\n"
             "        theta -= step\n"
             "        if abs(step) < 1e-12:\n"
             "            break\n"
             "    return theta\n"
             "    ### END SOLUTION"),
    tests("newton_tests", 3,
          "theta = solve(0.8, 2.0)\n"
          "assert abs(eq15_residual(theta, 0.8, 2.0)) < 1e-9\n"
          "assert abs(solve(0.7, 0.0) - 0.7) < 1e-9   # a ball at rest: theta = phi"),
    new_markdown_cell(
        "## Pictures of your code\n\n"
        "The cells below draw with your functions: first g(theta) for three ball speeds (your "
        "Newton's method looks for where a curve crosses 0), then a reflective kick on the "
        "field, with the robot turned to your `solve` and the ball leaving where your "
        "`eq15_residual` says it goes. If the red arrow misses the goal, one of them is wrong."),
    plain(pictures()),
    plain("thetas = [i / 100 for i in range(-100, 101)]\n"
          "figure = Figure(figsize=(5, 3))\n"
          "axes = figure.add_subplot()\n"
          "for v in (0.5, 2.0, 5.0):\n"
          "    axes.plot(thetas, [eq15_residual(t, 0.0, v) for t in thetas], "
          "label=f'v = {v} m/s')\n"
          "axes.axhline(0, color='gray', lw=0.5)\n"
          "axes.set_xlabel('theta (rad)')\n"
          "axes.set_ylabel('g(theta) for phi = 0 (rad)')\n"
          "axes.legend()\n"
          "show(figure, 'eq15.png')"),
    plain("# A pass from a teammate reaches our robot; it kicks the ball on into the "
          "opponent's goal.\n"
          "teammate, robot, target, v = (2.5, 1.5), (1.5, -0.3), (HALF_LENGTH, 0.0), 2.0\n"
          "r = math.atan2(teammate[1] - robot[1], teammate[0] - robot[0])  # where the ball comes "
          "from\n"
          "phi = math.remainder(math.atan2(target[1] - robot[1], target[0] - robot[0]) - r, "
          "math.tau)\n"
          "theta = solve(phi, v)\n"
          "leaves = r + phi + eq15_residual(theta, phi, v)  # the direction the ball really takes\n"
          "figure = Figure(figsize=(7, 5))\n"
          "axes = figure.add_subplot()\n"
          "draw_field(axes)\n"
          "axes.annotate('', xy=robot, xytext=teammate,\n"
          "              arrowprops={'arrowstyle': '->', 'color': 'tab:blue', 'lw': 2})\n"
          "axes.plot([], [], color='tab:blue', label=f'the pass, v = {v} m/s')\n"
          "axes.plot([robot[0], target[0]], [robot[1], target[1]], '--', color='gray',\n"
          "          label=f'wanted: phi = {phi:.3f} rad from r')\n"
          f"axes.add_patch(Circle(robot, {ROBOT_RADIUS!r}, color='tab:orange'))\n"
          "axes.plot([robot[0], robot[0] + 0.3 * math.cos(r + theta)],\n"
          "          [robot[1], robot[1] + 0.3 * math.sin(r + theta)], color='tab:orange', lw=3,\n"
          "          label=f'front of the robot: theta = {theta:.3f} rad (your solve)')\n"
          "axes.annotate('', xy=(robot[0] + 1.8 * math.cos(leaves), robot[1] + 1.8 * "
          "math.sin(leaves)),\n"
          "              xytext=robot, arrowprops={'arrowstyle': '->', 'color': 'tab:red', "
          "'lw': 2})\n"
          "axes.plot([], [], color='tab:red', label='where the ball goes (your eq15_residual)')\n"
          "axes.set_xlim(0.0, 3.4)\n"
          "axes.set_ylim(-1.2, 2.1)\n"
          "axes.legend(loc='lower left', fontsize=8)\n"
          "axes.set_title('reflective kick')\n"
          "show(figure, 'kick.png')"),
    graded_elsewhere("kicking", "kicking.py", 4, "its public and hidden checks"),
]

SAFETY = [
    new_markdown_cell(
        "# Value of safety (Eq. 16, section 6.3)\n\n"
        "For a ball course P -> Q and obstacles O_n: A_n is the distance from P to the foot of "
        "the perpendicular from O_n, B_n the obstacle's distance from the course. "
        "alpha = min over obstacles with the foot on the segment of B_n / A_n."),
    solution("alpha",
             "import math\n\n"
             "def value_of_safety(p, q, obstacles):\n"
             "    \"\"\"Eq. 16: min B_n / A_n over obstacles whose foot lies on P-Q; inf if "
             "none.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    dx, dy = q[0] - p[0], q[1] - p[1]\n"
             "    length = math.hypot(dx, dy)\n"
             "    best = math.inf\n"
             "    for ox, oy in obstacles:\n"
             "        a = ((ox - p[0]) * dx + (oy - p[1]) * dy) / length\n"
             "        b = abs((ox - p[0]) * dy - (oy - p[1]) * dx) / length\n"
             "        if 0.0 <= a <= length:\n"
             "            best = min(best, b / max(a, 1e-3))\n"
             "    return best\n"
             "    ### END SOLUTION"),
    tests("alpha_tests", 3,
          "# (1, 0.5): 0.5/1; (0.5, 0.1): 0.1/0.5 = 0.2; (-1, 0.1) is behind P\n"
          "assert abs(value_of_safety((0, 0), (2, 0), [(1, 0.5), (0.5, 0.1), (-1, 0.1)]) - 0.2) "
          "< 1e-12\n"
          "assert value_of_safety((0, 0), (1, 0), [(3, 0.2)]) == math.inf"),
    new_markdown_cell(
        "## A picture of your code\n\n"
        "Our robot at P can shoot at three points of the goal or pass to a teammate. Each "
        "course is labelled with the alpha your `value_of_safety` gives it; the safest one is "
        "drawn thick. The opponent behind P must not count."),
    plain(pictures()),
    plain("kicker = (1.2, 0.6)\n"
          "opponents = [(2.9, 0.05), (2.2, 0.3), (2.0, -0.6), (0.5, 0.8)]\n"
          "courses = {'goal, right': (HALF_LENGTH, -0.25), 'goal, centre': (HALF_LENGTH, 0.0),\n"
          "           'goal, left': (HALF_LENGTH, 0.25), 'pass': (2.0, 1.5)}\n"
          "alphas = {name: value_of_safety(kicker, q, opponents) for name, q in courses.items()}\n"
          "safest = max(alphas, key=alphas.get)\n"
          "figure = Figure(figsize=(6, 5))\n"
          "axes = figure.add_subplot()\n"
          "draw_field(axes)\n"
          "colours = ['tab:blue', 'tab:green', 'tab:purple', 'tab:brown']\n"
          "for (name, q), colour in zip(courses.items(), colours):\n"
          "    width = 3 if name == safest else 1\n"
          "    axes.annotate('', xy=q, xytext=kicker,\n"
          "                  arrowprops={'arrowstyle': '->', 'color': colour, 'lw': width})\n"
          "    axes.plot([], [], color=colour, lw=width,\n"
          "              label=f'{name}: alpha = {alphas[name]:.3f}')\n"
          "axes.scatter(*zip(*opponents), s=150, color='tab:red', label='opponents')\n"
          "axes.plot(*kicker, 'o', color='tab:orange', label='P, our robot')\n"
          "axes.set_xlim(0.0, 3.4)\n"
          "axes.set_ylim(-1.4, 2.1)\n"
          "axes.legend(loc='lower left', fontsize=8)\n"
          "axes.set_title('value of safety of four courses')\n"
          "show(figure, 'safety.png')"),
    graded_elsewhere("safety", "safety.py", 2, "its public and hidden checks"),
]

_GOAL_STEP = FIELD.goal_width_m / (DANGER_PARAMETERS.goal_points - 1)
DANGER = [
    new_markdown_cell(
        "# Value of danger (Eqs. 17-20, section 6.3)\n\n"
        f"Table 4: a = {DANGER_PARAMETERS.goalkeeper_acceleration_mps2} m/s^2, "
        f"t_delay = {DANGER_PARAMETERS.time_delay_s} s, "
        f"v_bmax = {DANGER_PARAMETERS.shoot_speed_mps:g} m/s, "
        f"v_bpass = {DANGER_PARAMETERS.pass_speed_mps:g} m/s. "
        "r_D = a t_D^2 / 2 with t_D = |goalkeeper - ball| / v_bmax - t_delay (0 if t_D <= 0); "
        "alpha_i = p / |ball - g_i| with p = 1 m, for the nine points g_i of our goal mouth."),
    plain("import math\n"
          f"A, T_DELAY, V_SHOT, P = {DANGER_PARAMETERS.goalkeeper_acceleration_mps2!r}, "
          f"{DANGER_PARAMETERS.time_delay_s!r}, {DANGER_PARAMETERS.shoot_speed_mps!r}, "
          f"{DANGER_PARAMETERS.direct_weight!r}\n"
          f"GOAL = [(-{FIELD.half_length_m!r}, -{FIELD.goal_width_m / 2!r} + {_GOAL_STEP!r} * i) "
          f"for i in range({DANGER_PARAMETERS.goal_points})]"),
    solution("reach",
             "def direct_reach(goalkeeper, ball):\n"
             "    \"\"\"r_D of Eq. 17 in m.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    t = math.dist(goalkeeper, ball) / V_SHOT - T_DELAY\n"
             "    return 0.0 if t <= 0 else A * t * t / 2\n"
             "    ### END SOLUTION\n\n"
             "def direct_values(ball):\n"
             "    \"\"\"alpha_0 .. alpha_8 of Eq. 19 (no goalkeeper).\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    return [P / math.dist(ball, g) for g in GOAL]\n"
             "    ### END SOLUTION"),
    tests("reach_tests", 2,
          "# 2.9 m: t_D = 0.141 s, r_D = 2.627 * 0.141^2 / 2 = 0.0261135 m\n"
          "assert abs(direct_reach((-2.9, 0), (0, 0)) - 0.0261135) < 1e-6\n"
          "assert direct_reach((-2.9, 0), (-2.0, 0)) == 0.0"),
    tests("values_tests", 2,
          "values = direct_values((-1.5, 0.0))\n"
          "assert len(values) == 9 and abs(values[4] - 1 / 1.525) < 1e-9\n"
          "assert abs(values[0] - 1 / math.hypot(1.525, 0.35)) < 1e-9"),
    new_markdown_cell(
        "## Pictures of your code\n\n"
        "First a map of our half: the colour at a point is the largest alpha_i your "
        "`direct_values` gives a ball there (bright = dangerous). Then one ball: the nine shot "
        "lines coloured by their alpha_i, and beside it your `direct_reach` against the "
        "goalkeeper's distance to the ball (a 10 m/s shot leaves it very little time)."),
    plain(pictures()),
    plain("import numpy as np\n"
          "xs, ys = np.meshgrid(np.linspace(-3.0, 0.0, 61), np.linspace(-2.0, 2.0, 81))\n"
          "danger = np.vectorize(lambda x, y: max(direct_values((x, y))))(xs, ys)\n"
          "figure = Figure(figsize=(5, 5))\n"
          "axes = figure.add_subplot()\n"
          "image = axes.pcolormesh(xs, ys, np.minimum(danger, 3), shading='auto')\n"
          "figure.colorbar(image, ax=axes, label='max alpha_i (cut at 3)')\n"
          "draw_field(axes)\n"
          "axes.scatter(*zip(*GOAL), s=8, color='white', label='g_0 .. g_8')\n"
          "axes.set_xlim(-HALF_LENGTH - 0.3, 0.3)\n"
          "axes.set_ylim(-HALF_WIDTH - 0.1, HALF_WIDTH + 0.1)\n"
          "axes.legend(loc='upper right', fontsize=8)\n"
          "axes.set_title('value of danger of a ball here')\n"
          "show(figure, 'danger.png')"),
    plain("ball, goalkeeper = (-1.4, 0.9), (-2.9, 0.15)\n"
          "values = direct_values(ball)\n"
          "low, high = min(values), max(values)\n"
          "colour = matplotlib.colormaps['viridis']\n"
          "figure = Figure(figsize=(10, 4))\n"
          "axes, curve = figure.subplots(1, 2)\n"
          "draw_field(axes)\n"
          "for g, alpha in zip(GOAL, values):\n"
          "    axes.plot([ball[0], g[0]], [ball[1], g[1]], lw=1.5,\n"
          "              color=colour((alpha - low) / (high - low) if high > low else 0.5))\n"
          f"axes.add_patch(Circle(goalkeeper, {ROBOT_RADIUS!r}, color='tab:orange', "
          "label='goalkeeper'))\n"
          "axes.plot(*ball, 'o', color='tab:red', label='ball')\n"
          "axes.set_xlim(-3.4, -0.8)\n"
          "axes.set_ylim(-0.9, 1.5)\n"
          "axes.legend(loc='lower right', fontsize=8)\n"
          "axes.set_title(f'alpha_i from {low:.3f} (dark) to {high:.3f} (bright)')\n"
          "distances = [i / 20 for i in range(121)]\n"
          "curve.plot(distances, [direct_reach((0.0, 0.0), (d, 0.0)) for d in distances])\n"
          "curve.set_xlabel('|goalkeeper - ball| (m)')\n"
          "curve.set_ylabel('r_D (m)')\n"
          "curve.set_title('how far the goalkeeper gets before the shot')\n"
          "show(figure, 'shot.png')"),
    graded_elsewhere("danger", "danger.py", 2, "its public and hidden checks"),
]

_GROWN = 2 * ROBOT_RADIUS + PLANNING.safety_margin_m
PLANNING_CELLS = [
    new_markdown_cell(
        "# Move to a point around obstacles (Fig. 16, section 6.3)\n\n"
        "The path planner of the paper, step by step (the letters are Fig. 16's panels):\n\n"
        "* (a) Grow every obstacle (another robot) by our own radius and a margin: then our "
        "robot is a point, and a path is a polyline that must stay outside the grown circles. "
        "Each grown circle also has its AABB (axis-aligned bounding box), a square a little "
        "bigger than the circle (`box_corners`, given).\n"
        "* (b) **Step A** (`first_obstacle`): can we drive straight to the target? If not, "
        "which obstacle does the straight line meet first?\n"
        "* (c) **Step B** (`go_around`): follow that obstacle's box corner by corner until the "
        "target is no longer hidden behind it, once counter-clockwise and once clockwise.\n"
        "* (d), (g) Steps A and B alternate from every corner until the target is reached "
        "(`find_paths`); every choice of side gives one path.\n"
        "* (e), (h) **The visibility test** (`shortcut`): drop each waypoint that the previous "
        "kept one can already see past.\n"
        "* (f) Choose the shortest path (`plan`).\n\n"
        "Points are `(x, y)` tuples in m; an obstacle is a pair `(centre, radius)` after growing. "
        "In this notebook the start and the target lie outside every grown circle and boxes do "
        "not overlap (in `planning.py` overlapping boxes are merged, and a start inside a grown "
        "circle may leave it)."),
    plain("import math\n"
          f"ROBOT_RADIUS = {ROBOT_RADIUS!r}   # m, every robot (ours too): 175 mm diameter\n"
          f"SAFETY_MARGIN = {PLANNING.safety_margin_m!r}   # m, extra room for tracking noise\n"
          f"CLEARANCE = {PLANNING.corner_clearance_m!r}   # m, a box sticks out this far beyond "
          "its circle\n"
          f"GROWN_RADIUS = 2 * ROBOT_RADIUS + SAFETY_MARGIN   # {_GROWN:.3f} m\n\n\n"
          "def inflate(centres):\n"
          "    \"\"\"Fig. 16(a): the grown obstacles (centre, radius) of robots at "
          "``centres``.\"\"\"\n"
          "    return [(tuple(centre), GROWN_RADIUS) for centre in centres]\n\n\n"
          "def box_corners(obstacle):\n"
          "    \"\"\"The obstacle's AABB, CLEARANCE bigger than its circle: four corners, "
          "counter-clockwise\n"
          "    from the lower left (x0, y0), (x1, y0), (x1, y1), (x0, y1).\"\"\"\n"
          "    (x, y), radius = obstacle\n"
          "    h = radius + CLEARANCE\n"
          "    return [(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)]\n\n\n"
          "def path_length(path):\n"
          "    \"\"\"Length in m of the polyline through the points of ``path``.\"\"\"\n"
          "    return sum(math.dist(a, b) for a, b in zip(path, path[1:]))"),
    solution("entry",
             "def entry(start, end, obstacle):\n"
             "    \"\"\"Where the segment start-end first enters the obstacle's circle: the "
             "fraction t in\n"
             "    [0, 1] of the way (0 if start is inside), or None if it stays outside "
             "(touching is outside).\n\n"
             "    Hint: put start + t (end - start) into |point - centre|^2 = radius^2 and solve "
             "for t.\n"
             "    \"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    (cx, cy), radius = obstacle\n"
             "    dx, dy = end[0] - start[0], end[1] - start[1]\n"
             "    fx, fy = start[0] - cx, start[1] - cy\n"
             "    a = dx * dx + dy * dy\n"
             "    b = fx * dx + fy * dy\n"
             "    c = fx * fx + fy * fy - radius * radius\n"
             "    if c < 0:\n"
             "        return 0.0\n"
             "    discriminant = b * b - a * c\n"
             "    if a == 0 or discriminant <= 1e-12 * a:\n"
             "        return None  # no length, a miss, or only grazing the circle\n"
             "    t_in = (-b - math.sqrt(discriminant)) / a\n"
             "    t_out = (-b + math.sqrt(discriminant)) / a\n"
             "    if t_out <= 0 or t_in >= 1:\n"
             "        return None  # the circle is behind the start or beyond the end\n"
             "    return max(t_in, 0.0)\n"
             "    ### END SOLUTION\n\n\n"
             "def is_clear(start, end, obstacles):\n"
             "    \"\"\"The visibility test of one segment: True if it enters none of the "
             "obstacles.\"\"\"\n"
             "    return all(entry(start, end, obstacle) is None for obstacle in obstacles)"),
    tests("entry_tests", 2,
          "# (0, 0) -> (2, 0) and a circle of radius 0.5 around (1, 0): it enters at x = 0.5, "
          "t = 0.25\n"
          "assert abs(entry((0, 0), (2, 0), ((1, 0), 0.5)) - 0.25) < 1e-12\n"
          "# centre (1, 0.3): x = 1 - sqrt(0.5^2 - 0.3^2) = 0.6, t = 0.3\n"
          "assert abs(entry((0, 0), (2, 0), ((1, 0.3), 0.5)) - 0.3) < 1e-12\n"
          "assert entry((0, 0), (2, 0), ((1, 0.5), 0.5)) is None     # touches it only\n"
          "assert entry((0, 0), (2, 0), ((-1, 0), 0.5)) is None      # behind the start\n"
          "assert entry((0, 0), (0.4, 0), ((1, 0), 0.5)) is None     # ends before x = 0.5\n"
          "assert entry((1.2, 0), (2, 0), ((1, 0), 0.5)) == 0.0      # starts inside\n"
          "assert is_clear((0, 0), (2, 0), [((1, 0.6), 0.5)])\n"
          "assert not is_clear((0, 0), (2, 0), [((1, 0.4), 0.5)])"),
    solution("step_a",
             "def first_obstacle(start, end, obstacles):\n"
             "    \"\"\"Step A: the index of the obstacle the segment start-end enters first "
             "(smallest t),\n"
             "    or None if the straight line is free.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    first, first_t = None, math.inf\n"
             "    for index, obstacle in enumerate(obstacles):\n"
             "        t = entry(start, end, obstacle)\n"
             "        if t is not None and t < first_t:\n"
             "            first, first_t = index, t\n"
             "    return first\n"
             "    ### END SOLUTION"),
    tests("step_a_tests", 1,
          "# three circles on the line, entered at x = 1.3, 0.8 - sqrt(0.2^2 - 0.1^2) = 0.627 "
          "and 1.027:\n"
          "# the second one in the list is met first; the last one is off the line\n"
          "obstacles = [((1.5, 0.0), 0.2), ((0.8, 0.1), 0.2), ((1.2, -0.1), 0.2), ((1.0, 1.0), "
          "0.2)]\n"
          "assert first_obstacle((0, 0), (2, 0), obstacles) == 1\n"
          "assert first_obstacle((0, 0), (2, 0), obstacles[3:]) is None"),
    solution("step_b",
             "def go_around(start, target, obstacle, turn):\n"
             "    \"\"\"Step B: the corners of the obstacle's box to drive to, in order, until "
             "the target is in\n"
             "    view (the segment corner-target enters the obstacle no more); None if it never "
             "is.\n\n"
             "    The walk starts at the end of the box edge that faces ``start`` (the edge "
             "whose outside\n"
             "    ``start`` is on: compare |dx| and |dy| of start - centre) and goes "
             "counter-clockwise for\n"
             "    ``turn=+1``, clockwise for ``turn=-1``.\n"
             "    \"\"\"\n"
             "    corners = box_corners(obstacle)\n"
             "    ### BEGIN SOLUTION\n"
             "    (cx, cy), _ = obstacle\n"
             "    dx, dy = start[0] - cx, start[1] - cy\n"
             "    if abs(dx) >= abs(dy):\n"
             "        edge = 1 if dx > 0 else 3   # right edge: corners 1 -> 2, left edge: 3 -> 0\n"
             "    else:\n"
             "        edge = 2 if dy > 0 else 0   # top edge: corners 2 -> 3, bottom edge: 0 -> 1\n"
             "    index = (edge + 1) % 4 if turn > 0 else edge\n"
             "    route = []\n"
             "    for _ in range(4):\n"
             "        route.append(corners[index])\n"
             "        if entry(corners[index], target, obstacle) is None:\n"
             "            return route\n"
             "        index = (index + turn) % 4\n"
             "    return None\n"
             "    ### END SOLUTION"),
    tests("step_b_tests", 2,
          f"# one robot at (0, 0): grown radius {_GROWN:.3f} m, its box reaches "
          f"{_GROWN + PLANNING.corner_clearance_m:.3f} m. From (-1, 0) we face\n"
          "# the left edge. Counter-clockwise: (-0.2, -0.2) still has (1, 0) behind the circle\n"
          "# (the line passes 0.164 m from the centre), (0.2, -0.2) sees it (0.243 m).\n"
          "def near(route, expected):\n"
          "    return route is not None and len(route) == len(expected) and all(\n"
          "        math.dist(a, b) < 1e-9 for a, b in zip(route, expected))\n\n"
          "robot = inflate([(0.0, 0.0)])[0]\n"
          "assert near(go_around((-1, 0), (1, 0), robot, +1), [(-0.2, -0.2), (0.2, -0.2)])\n"
          "assert near(go_around((-1, 0), (1, 0), robot, -1), [(-0.2, 0.2), (0.2, 0.2)])\n"
          "# from above (0, 1) to below (0.1, -1): the top edge, then round the right side\n"
          "assert near(go_around((0, 1), (0.1, -1), robot, -1), [(0.2, 0.2), (0.2, -0.2)])"),
    solution("search",
             "def find_paths(start, target, obstacles, depth=4):\n"
             "    \"\"\"Fig. 16(d, g): every path (a list of points from start to target) that "
             "steps A and B\n"
             "    find, before the visibility test. ``depth`` is how many more detours a path "
             "may take.\n\n"
             "    Step A from start; if an obstacle is in the way, step B both ways round it, "
             "and from\n"
             "    there the same again: to each corner in turn (another obstacle may be in the "
             "way), then\n"
             "    on to the target. Only segments that passed step A end up in a path.\n"
             "    \"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    blocker = first_obstacle(start, target, obstacles)\n"
             "    if blocker is None:\n"
             "        return [[start, target]]\n"
             "    if depth == 0:\n"
             "        return []\n"
             "    paths = []\n"
             "    for turn in (+1, -1):\n"
             "        corners = go_around(start, target, obstacles[blocker], turn)\n"
             "        if corners is None:\n"
             "            continue\n"
             "        legs = [[start]]\n"
             "        for corner in corners:\n"
             "            legs = [leg + rest[1:] for leg in legs\n"
             "                    for rest in find_paths(leg[-1], corner, obstacles, depth - 1)]\n"
             "        for leg in legs:\n"
             "            paths += [leg + rest[1:] for rest in find_paths(leg[-1], target, "
             "obstacles,\n"
             "                                                            depth - 1)]\n"
             "    return paths\n"
             "    ### END SOLUTION"),
    tests("search_tests", 2,
          "# one robot at (0, 0) between (-1, 0) and (1, 0): one path below it, one above\n"
          "def same(path, expected):\n"
          "    return len(path) == len(expected) and all(math.dist(a, b) < 1e-9\n"
          "                                              for a, b in zip(path, expected))\n\n"
          "paths = find_paths((-1, 0), (1, 0), inflate([(0.0, 0.0)]))\n"
          "below = [(-1, 0), (-0.2, -0.2), (0.2, -0.2), (1, 0)]\n"
          "above = [(-1, 0), (-0.2, 0.2), (0.2, 0.2), (1, 0)]\n"
          "assert len(paths) == 2\n"
          "assert any(same(p, below) for p in paths) and any(same(p, above) for p in paths)\n"
          "assert find_paths((-1, 0), (1, 0), inflate([(0.0, 1.0)])) == [[(-1, 0), (1, 0)]]"),
    solution("visibility",
             "def shortcut(path, obstacles):\n"
             "    \"\"\"Fig. 16(e): the visibility test on a path. From each kept point jump to "
             "the farthest\n"
             "    later point in plain view (``is_clear``); the first and last points always "
             "stay.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    kept, i = [path[0]], 0\n"
             "    while i < len(path) - 1:\n"
             "        j = len(path) - 1\n"
             "        while j > i + 1 and not is_clear(path[i], path[j], obstacles):\n"
             "            j -= 1\n"
             "        kept.append(path[j])\n"
             "        i = j\n"
             "    return kept\n"
             "    ### END SOLUTION"),
    tests("visibility_tests", 2,
          "assert shortcut([(0, 0), (1, 1), (2, 0)], []) == [(0, 0), (2, 0)]\n"
          "robot = inflate([(1.0, 0.0)])\n"
          "assert shortcut([(0, 0), (1, 1), (2, 0)], robot) == [(0, 0), (1, 1), (2, 0)]\n"
          "# from (-1, -0.25) the corner (0.2, -0.2) is in view: the line passes 0.25 / "
          "|(1.2, 0.05)|\n"
          "# = 0.208 m > 0.195 m from the robot at (0, 0), so (-0.2, -0.2) is dropped\n"
          "path = [(-1, -0.25), (-0.2, -0.2), (0.2, -0.2), (1, 0)]\n"
          "assert shortcut(path, inflate([(0.0, 0.0)])) == [(-1, -0.25), (0.2, -0.2), (1, 0)]"),
    solution("plan",
             "def plan(start, target, obstacles):\n"
             "    \"\"\"Fig. 16(f): the shortest of the paths found, after the visibility test; "
             "None if none.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    paths = [shortcut(path, obstacles) for path in find_paths(start, target, "
             "obstacles)]\n"
             "    return min(paths, key=path_length) if paths else None\n"
             "    ### END SOLUTION"),
    tests("plan_tests", 2,
          "# the blocked straight line (-1, 0) -> (1, 0): 2 |(0.8, 0.2)| + 0.4 = 2.0492423 m\n"
          "robot = inflate([(0.0, 0.0)])\n"
          "assert abs(path_length(plan((-1, 0), (1, 0), robot)) - 2.0492423) < 1e-6\n"
          "# from (-1, -0.25): below, shortened, |(1.2, 0.05)| + |(0.8, 0.2)| = 2.0256623 m "
          "(above: 2.1425 m)\n"
          "assert abs(path_length(plan((-1, -0.25), (1, 0), robot)) - 2.0256623) < 1e-6\n"
          "assert plan((0, 1), (2, 1), robot) == [(0, 1), (2, 1)]   # a free line stays "
          "straight"),
    tests("crossing_tests", 2,
          "# Fig. 16(g): five robots. No path may enter a grown circle: the distance from each "
          "centre\n"
          "# to each segment (worked out here, without your entry) is at least the radius.\n"
          "def distance_to_segment(point, a, b):\n"
          "    dx, dy = b[0] - a[0], b[1] - a[1]\n"
          "    t = ((point[0] - a[0]) * dx + (point[1] - a[1]) * dy) / (dx * dx + dy * dy)\n"
          "    t = min(max(t, 0.0), 1.0)\n"
          "    return math.dist(point, (a[0] + t * dx, a[1] + t * dy))\n\n"
          "start, target = (-2.0, -0.1), (2.0, 0.3)\n"
          "obstacles = inflate([(-0.9, 0.0), (0.0, 0.25), (0.1, -0.3), (1.0, 0.1), (1.0, 0.8)])\n"
          "paths = [shortcut(path, obstacles) for path in find_paths(start, target, obstacles)]\n"
          "best = plan(start, target, obstacles)\n"
          "assert len(paths) >= 2 and best is not None\n"
          "for path in paths + [best]:\n"
          "    assert path[0] == start and path[-1] == target\n"
          "    for a, b in zip(path, path[1:]):\n"
          "        for centre, radius in obstacles:\n"
          "            assert distance_to_segment(centre, a, b) >= radius - 1e-9, (a, b, centre)\n"
          "assert all(path_length(best) <= path_length(path) + 1e-12 for path in paths)\n"
          "assert path_length(best) > math.dist(start, target)"),
    new_markdown_cell(
        "## A picture of your code\n\n"
        "Five robots (red) with their grown circles and boxes (dotted). Grey: every path your "
        "`find_paths` found, after your `shortcut`; blue: your `plan`. A grey or blue line "
        "through a pale red circle is a collision: check `entry` on that segment."),
    plain(pictures()),
    plain("start, target = (-2.0, -0.1), (2.0, 0.3)\n"
          "robots = [(-0.9, 0.0), (0.0, 0.25), (0.1, -0.3), (1.0, 0.1), (1.0, 0.8)]\n"
          "obstacles = inflate(robots)\n"
          "candidates = [shortcut(path, obstacles) for path in find_paths(start, target, "
          "obstacles)]\n"
          "best = plan(start, target, obstacles)\n"
          "figure = Figure(figsize=(8, 5))\n"
          "axes = figure.add_subplot()\n"
          "draw_field(axes)\n"
          "for obstacle in obstacles:\n"
          "    centre, radius = obstacle\n"
          "    axes.add_patch(Circle(centre, radius, color='tab:red', alpha=0.15))\n"
          "    axes.add_patch(Circle(centre, ROBOT_RADIUS, color='tab:red'))\n"
          "    axes.add_patch(Polygon(box_corners(obstacle), closed=True, fill=False, ls=':',\n"
          "                           color='tab:red'))\n"
          "for path in candidates:\n"
          "    axes.plot(*zip(*path), color='tab:gray', lw=1)\n"
          "if best:\n"
          "    axes.plot(*zip(*best), color='tab:blue', lw=3, label=f'plan: {path_length(best):.3f}"
          " m')\n"
          "axes.plot(*start, 'o', color='tab:blue', label='start')\n"
          "axes.plot(*target, '*', color='tab:green', ms=14, label='target')\n"
          "axes.set_xlim(-2.4, 2.4)\n"
          "axes.set_ylim(-1.3, 1.5)\n"
          "axes.legend(loc='lower right', fontsize=8)\n"
          "axes.set_title(f'{len(candidates)} paths found, the shortest in blue')\n"
          "show(figure, 'paths.png')"),
    graded_elsewhere("move_to", "planning.py", 4,
                     "scenarios in the simulator, where your `plan_path` drives a robot"),
]


def role_table_cell() -> str:
    """The given cell with the role table (framework/client/role_table.toml) as Python data."""
    with TABLE_FILE.open("rb") as handle:
        table = tomllib.load(handle)
    conditions = table["conditions"]
    relations = ("neither", "ours", "theirs", "both")
    lines = [
        "import math",
        f"FIELD_LENGTH = {FIELD.length_m!r}   # m, the 2010 field",
        "# The conditions and Table 2, from framework/client/role_table.toml:",
        f"POSSESSED, NEAR, MIDDLE = {conditions['possessed_m']!r}, {conditions['near_m']!r}, "
        f"{conditions['middle_m']!r}   # m, distance classes",
        f"AREA_ENDS = {conditions['area_ends']!r}   # where areas 0-4 end, share of the length",
        f"BY_RANK = {table['by_rank']['roles']!r}   # roles outside In play, by rank",
        f"RELATIONS = {relations!r}",
        "# TABLE[rank, distance]: one string per relation (in RELATIONS' order), the symbols of "
        "areas 0-5",
        "TABLE = {",
    ]
    for row in table["row"]:
        key = f"({row['rank']}, {row['distance']!r}):"
        first, second, third, fourth = (repr(" ".join(row[relation])) for relation in relations)
        lines.append(f"    {key:<17} ({first}, {second},")
        lines.append(f"    {'':<17}  {third}, {fourth}),")
    lines.append("}")
    return "\n".join(lines)


ROLES = [
    new_markdown_cell(
        "# Role assignment (Tables 2 and 3, Fig. 15, section 6.1)\n\n"
        "In \"In play\" each robot looks its role up in the role table by four conditions:\n\n"
        "* **area** 0-5 of the ball (Fig. 15): six bands across the field from our goal line "
        "(0) to theirs (5). With `f = (x + L/2) / L` the share of the field length from our "
        "goal line, the area is the first i with `f < AREA_ENDS[i]`, else 5 (a ball beyond a "
        "goal line is in the end band);\n"
        "* **distance** class of the robot's own distance d to the ball: `possessed` if "
        "d <= POSSESSED, `near` if d <= NEAR, `middle` if d <= MIDDLE, else `far`;\n"
        "* **relation**: which team is near the ball (a team is near when one of its robots is "
        "within NEAR): `neither`, `ours`, `theirs` or `both`;\n"
        "* **rank**: the robot's place when our field players are sorted by distance to the "
        "ball (0 = nearest; a tie goes to the lower RoboNum, so every client gets the same "
        "ranks).\n\n"
        "Ranks beyond the table's last rank use its last rank. Outside \"In play\" the role is "
        "`BY_RANK[rank]` (the last entry for higher ranks). The goalkeeper always plays `GK` and "
        "is left out of the ranks, but it is one of our robots for the relation. Symbols "
        "(Table 3): AT1/AT2 attackers, BG ball getter, PC pass cutter, PW1/PW2 pass waiters, GD "
        "goal defender."),
    plain(role_table_cell()),
    solution("area_distance",
             "def ball_area(ball_x):\n"
             "    \"\"\"The area 0-5 of a ball at x = ball_x (m, our goal line at -FIELD_LENGTH / "
             "2).\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    share = (ball_x + FIELD_LENGTH / 2) / FIELD_LENGTH\n"
             "    for area, end in enumerate(AREA_ENDS):\n"
             "        if share < end:\n"
             "            return area\n"
             "    return len(AREA_ENDS)\n"
             "    ### END SOLUTION\n\n\n"
             "def distance_class(distance):\n"
             "    \"\"\"'possessed', 'near', 'middle' or 'far' for a robot ``distance`` m from the "
             "ball.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    if distance <= POSSESSED:\n"
             "        return 'possessed'\n"
             "    if distance <= NEAR:\n"
             "        return 'near'\n"
             "    return 'middle' if distance <= MIDDLE else 'far'\n"
             "    ### END SOLUTION"),
    tests("area_distance_tests", 2,
          "# f = (x + 3.025) / 6.05: x = -1.0 gives 0.3347 (area 2), x = 1.0 gives 0.6653 "
          "(area 3)\n"
          "assert [ball_area(x) for x in (-3.0, -1.0, 0.0, 1.0, 2.1, 3.0)] == [0, 2, 3, 3, 5, 5]\n"
          "assert ball_area(-4.0) == 0 and ball_area(3.5) == 5   # beyond a goal line\n"
          "assert [distance_class(d) for d in (0.13, 0.131, 0.5, 1.5, 1.51)] == [\n"
          "    'possessed', 'near', 'near', 'middle', 'far']"),
    solution("relation_rank",
             "def relation(our_distances, their_distances):\n"
             "    \"\"\"'neither', 'ours', 'theirs' or 'both': which team has a robot within "
             "NEAR of the ball.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    ours = any(d <= NEAR for d in our_distances)\n"
             "    theirs = any(d <= NEAR for d in their_distances)\n"
             "    return RELATIONS[ours + 2 * theirs]\n"
             "    ### END SOLUTION\n\n\n"
             "def rank(number, distances):\n"
             "    \"\"\"The rank of robot ``number`` among ``distances``, pairs (RoboNum, distance "
             "in m): how\n"
             "    many robots are nearer to the ball, a tie going to the lower RoboNum.\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    mine = dict(distances)[number]\n"
             "    return sum(1 for n, d in distances if (d, n) < (mine, number))\n"
             "    ### END SOLUTION"),
    tests("relation_rank_tests", 2,
          "assert relation([0.4, 2.0], [0.6]) == 'ours' and relation([0.6], [0.5]) == 'theirs'\n"
          "assert relation([0.5], [0.5]) == 'both' and relation([], [3.0]) == 'neither'\n"
          "distances = [(1, 1.0), (2, 0.5), (3, 1.0)]   # robots 1 and 3 tie: 1 goes first\n"
          "assert [rank(n, distances) for n in (1, 2, 3)] == [1, 0, 2]"),
    solution("lookup",
             "def lookup(rank_, relation_, distance, area):\n"
             "    \"\"\"The symbol of Table 2 for these conditions (ranks beyond the table use its "
             "last rank).\"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    last = max(r for r, _ in TABLE)\n"
             "    row = TABLE[min(rank_, last), distance]\n"
             "    return row[RELATIONS.index(relation_)].split()[area]\n"
             "    ### END SOLUTION"),
    tests("lookup_tests", 1,
          "# Table 2, the paper's ranks 1-5 are our 0-4. Rank 2 (ours 1), near, both teams far,\n"
          "# area 0: PC; rank 1 (ours 0), near, opponent team near, area 3: BG\n"
          "assert lookup(1, 'neither', 'near', 0) == 'PC'\n"
          "assert lookup(0, 'theirs', 'near', 3) == 'BG'\n"
          "# rank 7 reads the last rank, 4: near, both far, area 1 is PW2 (rank 3 there: PW1)\n"
          "assert lookup(7, 'neither', 'near', 1) == 'PW2' and lookup(3, 'neither', 'near', 1) "
          "== 'PW1'"),
    solution("choose",
             "def choose_role(number, in_play, ball, our_robots, their_robots, goalkeeper=None):\n"
             "    \"\"\"The role symbol of our robot ``number``.\n\n"
             "    ``our_robots``: {RoboNum: (x, y)} of all our robots seen (the goalkeeper too); "
             "``their_robots``:\n"
             "    a list of (x, y); ``ball``: (x, y), m, we attack +x; ``goalkeeper``: its "
             "RoboNum or None.\n"
             "    \"\"\"\n"
             "    ### BEGIN SOLUTION\n"
             "    if number == goalkeeper:\n"
             "        return 'GK'\n"
             "    distances = {n: math.dist(xy, ball) for n, xy in our_robots.items()}\n"
             "    place = rank(number, [(n, d) for n, d in distances.items() if n != "
             "goalkeeper])\n"
             "    if not in_play:\n"
             "        return BY_RANK[min(place, len(BY_RANK) - 1)]\n"
             "    theirs = [math.dist(xy, ball) for xy in their_robots]\n"
             "    return lookup(place, relation(distances.values(), theirs),\n"
             "                  distance_class(distances[number]), ball_area(ball[0]))\n"
             "    ### END SOLUTION"),
    tests("choose_tests", 2,
          "# The ball at (1.0, 0.2) is in area 3. Our robot 2 is 0.094 m from it (possessed), "
          "an opponent\n"
          "# 0.36 m (near): both teams are near. Ranks without the goalkeeper 1: robot 2 (0.094 "
          "m) 0,\n"
          "# robot 3 (1.063 m, middle) 1, robot 5 (1.562 m, far) 2, robot 4 (2.154 m, far) 3.\n"
          "# Table 2, both teams near, area 3: rank 1 possessed AT1, rank 2 middle AT2, rank 3 "
          "far GD,\n"
          "# rank 4 far GD. Outside In play: BY_RANK = AT1, AT2, GD, GD.\n"
          "ball = (1.0, 0.2)\n"
          "ours = {1: (-2.9, 0.0), 2: (0.95, 0.28), 3: (0.2, -0.5), 4: (-1.0, 1.0), 5: (2.0, "
          "-1.0)}\n"
          "theirs = [(1.3, 0.4), (2.8, 0.0)]\n"
          "roles = {n: choose_role(n, True, ball, ours, theirs, goalkeeper=1) for n in ours}\n"
          "assert roles == {1: 'GK', 2: 'AT1', 3: 'AT2', 4: 'GD', 5: 'GD'}, roles\n"
          "roles = {n: choose_role(n, False, ball, ours, theirs, goalkeeper=1) for n in ours}\n"
          "assert roles == {1: 'GK', 2: 'AT1', 3: 'AT2', 4: 'GD', 5: 'GD'}, roles\n"
          "# far from the ball, nobody near: robot 2 at 1.12 m is middle, rank 0, area 3: BG\n"
          "assert choose_role(2, True, (1.0, 0.2), {2: (0.0, 0.7)}, [(3.0, 2.0)]) == 'BG'\n"
          "# Near our goal (area 0) the goalkeeper is nearest to the ball (0.3 m): it makes our "
          "team near\n"
          "# ('ours') but has no rank. Robot 2 (1.044 m, middle) is rank 0: BG; robot 3 (1.3 m, "
          "middle)\n"
          "# rank 1: Table 2, rank 2, my team is near, area 0: AT2.\n"
          "ours = {1: (-2.8, 0.0), 2: (-1.5, 0.3), 3: (-1.3, -0.5)}\n"
          "roles = {n: choose_role(n, True, (-2.5, 0.0), ours, [(0.0, 0.0)], goalkeeper=1) for n "
          "in ours}\n"
          "assert roles == {1: 'GK', 2: 'BG', 3: 'AT2'}, roles"),
    new_markdown_cell(
        "## A picture of your code\n\n"
        "The field coloured by the area your `ball_area` gives a ball there (Fig. 15), the ball "
        "with a circle of radius NEAR, and each of our robots (blue) labelled with the role "
        "your `choose_role` gives it in \"In play\"; the opponents are red."),
    plain(pictures()),
    plain("import numpy as np\n"
          "ball = (1.0, 0.2)\n"
          "ours = {1: (-2.9, 0.0), 2: (0.95, 0.28), 3: (0.2, -0.5), 4: (-1.0, 1.0), 5: (2.0, "
          "-1.0)}\n"
          "theirs = [(1.3, 0.4), (2.8, 0.0), (-0.5, -1.2)]\n"
          "xs = np.linspace(-HALF_LENGTH, HALF_LENGTH, 243)\n"
          "areas = np.array([[ball_area(x) for x in xs]] * 2)\n"
          "figure = Figure(figsize=(8, 5.5))\n"
          "axes = figure.add_subplot()\n"
          "# two rows of cells centred at -/+ HALF_WIDTH / 2: together they span the field's "
          "width\n"
          "image = axes.pcolormesh(xs, [-HALF_WIDTH / 2, HALF_WIDTH / 2], areas, "
          "shading='nearest',\n"
          "                        cmap='Pastel1', vmin=0, vmax=8)\n"
          "draw_field(axes)\n"
          "for area in range(6):\n"
          "    inside = xs[areas[0] == area]\n"
          "    if inside.size:\n"
          "        axes.text(inside.mean(), HALF_WIDTH - 0.25, f'area {area}', ha='center')\n"
          "axes.add_patch(Circle(ball, NEAR, fill=False, ls='--', color='tab:orange'))\n"
          "axes.plot(*ball, 'o', color='tab:orange', label='ball, and NEAR around it')\n"
          "for number, xy in ours.items():\n"
          "    role = choose_role(number, True, ball, ours, theirs, goalkeeper=1)\n"
          f"    axes.add_patch(Circle(xy, {ROBOT_RADIUS!r}, color='tab:blue'))\n"
          "    axes.annotate(f'{number}: {role}', xy, xytext=(6, 6), textcoords='offset points')\n"
          "axes.scatter(*zip(*theirs), s=60, color='tab:red', label='opponents')\n"
          "axes.legend(loc='lower left', fontsize=8)\n"
          "axes.set_title('areas (Fig. 15) and roles in In play')\n"
          "show(figure, 'roles.png')"),
    graded_elsewhere("roles", "role_assignment.py", 2, "its public and hidden checks"),
]

NOTEBOOKS = {"kicking": KICKING, "safety": SAFETY, "danger": DANGER, "planning": PLANNING_CELLS,
             "roles": ROLES}
"""Every source notebook: its file name (without ``.ipynb``) and its cells."""


def write_all() -> list[Path]:
    """Write every source notebook; return their paths."""
    written = []
    for name, cells in NOTEBOOKS.items():
        notebook = new_notebook(cells=cells)
        for number, cell in enumerate(notebook.cells):
            cell.id = f"{name}-{number}"  # stable ids: rebuilding gives the same file
        notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                           "language": "python"}
        path = HERE / f"{name}.ipynb"
        nbformat.validate(notebook)
        path.write_text(nbformat.writes(notebook) + "\n", encoding="utf-8")
        written.append(path)
    return written


if __name__ == "__main__":
    for path in write_all():
        print(path)
