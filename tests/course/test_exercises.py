"""The exercise generator: regions stripped, runnable defaults, marker errors, exercises/
current."""

from __future__ import annotations

import importlib
import math
import textwrap
from pathlib import Path

import pytest

from framework.course.exercises import (
    EXERCISES_DIR,
    GENERATED_HEADERS,
    SOLUTIONS_DIR,
    ExerciseError,
    check_up_to_date,
    generate,
    header_line,
    strip_solutions,
)


def strip(source: str) -> str:
    return strip_solutions(textwrap.dedent(source), "solutions/demo.py", "demo.py")


def run_stub(text: str) -> dict:
    namespace: dict = {}
    exec(compile(text, "exercise", "exec"), namespace)
    return namespace


def test_region_is_replaced_at_its_indentation_by_a_default_from_the_annotation():
    text = strip('''
        def speed(x: float) -> float:
            """Doc."""
            # BEGIN SOLUTION
            y = x * 2
            return y
            # END SOLUTION
    ''')
    lines = text.splitlines()
    assert lines[0] == header_line("demo.py")
    assert "y = x * 2" not in text and "return y" not in text
    assert "    # YOUR CODE HERE" in lines and "    return 0.0" in lines
    assert run_stub(text)["speed"](3.0) == 0.0


def test_explicit_default_lines_win_and_are_copied_as_code():
    text = strip('''
        def pick(values: list[int]) -> int:
            # BEGIN SOLUTION
            # DEFAULT: first = values[0]
            # DEFAULT: return first
            return max(values)
            # END SOLUTION
    ''')
    assert "max(values)" not in text
    assert run_stub(text)["pick"]([4, 9, 1]) == 4


def test_region_in_the_middle_of_a_function_becomes_pass():
    text = strip('''
        def count(n: int) -> int:
            total = 0
            for k in range(n):
                # BEGIN SOLUTION
                total += k
                # END SOLUTION
            return total
    ''')
    assert run_stub(text)["count"](5) == 0
    assert "    pass" in text  # the loop's body would be empty without it


def test_a_region_beside_other_code_of_its_block_gets_no_pass():
    # The stray "pass" a student met in BallGetterRole.play: code follows in the same block, so
    # the stub needs nothing where the region was.
    text = strip('''
        def count(n: int) -> int:
            total = n
            # BEGIN SOLUTION
            total += 1
            # END SOLUTION
            return total
    ''')
    assert "pass" not in text
    assert run_stub(text)["count"](5) == 5


def test_defaults_for_aliases_optionals_tuples_and_local_dataclasses():
    text = strip('''
        from dataclasses import dataclass
        Point = tuple[float, float]

        @dataclass(frozen=True)
        class Choice:
            index: int
            target: Point
            safety: float
            note: str = "x"

        def a() -> Point:
            # BEGIN SOLUTION
            return (1.0, 2.0)
            # END SOLUTION

        def b() -> Point | None:
            # BEGIN SOLUTION
            return (1.0, 2.0)
            # END SOLUTION

        def c() -> Choice:
            # BEGIN SOLUTION
            return Choice(3, (1.0, 1.0), 2.0)
            # END SOLUTION

        def d() -> tuple[int, ...]:
            # BEGIN SOLUTION
            return (1, 2)
            # END SOLUTION

        def e() -> bool:
            # BEGIN SOLUTION
            return True
            # END SOLUTION
    ''')
    ns = run_stub(text)
    assert ns["a"]() == (0.0, 0.0)
    assert ns["b"]() is None
    assert ns["c"]() == ns["Choice"](0, (0.0, 0.0), 0.0)
    assert ns["d"]() == ()
    assert ns["e"]() is False


def test_robot_command_default_is_the_stop_command():
    text = strip('''
        from framework.world.state import RobotCommand

        def tick(world) -> RobotCommand:
            # BEGIN SOLUTION
            return RobotCommand(speed_mps=1.0)
            # END SOLUTION
    ''')
    command = run_stub(text)["tick"](None)
    assert command.speed_mps == 0.0 and command.kick_mode == 0 and command.omega_radps == 0.0


def test_solution_imports_are_rewritten_to_the_exercise_package():
    text = strip('''
        from solutions.paper_parameters import x
        import solutions.safety
        ENTRY = "solutions.roles:AttackerRole"
        OTHER = "my_solutions.thing"
    ''')
    assert "from exercises.paper_parameters import x" in text
    assert "import exercises.safety" in text
    assert '"exercises.roles:AttackerRole"' in text
    assert '"my_solutions.thing"' in text


@pytest.mark.parametrize("source, line, words", [
    ("def f() -> int:\n    # BEGIN SOLUTION\n    # BEGIN SOLUTION\n    return 1\n"
     "    # END SOLUTION\n", 3, "nested"),
    ("def f() -> int:\n    # BEGIN SOLUTION\n    return 1\n", 2, "never closed"),
    ("def f() -> int:\n    return 1\n    # END SOLUTION\n", 3, "without a BEGIN"),
    ("def f() -> int:\n    x = 'BEGIN SOLUTION'\n    return 1\n", 2, "marker comment"),
    ("class Thing:\n    pass\n\ndef f() -> Thing:\n    # BEGIN SOLUTION\n    return Thing()\n"
     "    # END SOLUTION\n", 5, "DEFAULT"),
    ("def f():\n    # BEGIN SOLUTION\n    return 1\n    # END SOLUTION\n", 2,
     "no return annotation"),
    ("def f() -> int:\n    # BEGIN SOLUTION\n    # DEFAULT: return (\n    return 1\n"
     "    # END SOLUTION\n", 2, "does not parse"),
])
def test_bad_markers_are_rejected_with_file_and_line(source, line, words):
    with pytest.raises(ExerciseError) as error:
        strip_solutions(source, "solutions/bad.py")
    assert error.value.path == "solutions/bad.py"
    assert error.value.line == line
    assert words in str(error.value)
    assert str(error.value).startswith(f"solutions/bad.py:{line}: ")


def test_a_stub_that_leaves_a_name_unset_is_reported_with_its_line():
    warnings: list[str] = []
    text = strip_solutions(textwrap.dedent('''
        def f(n: int) -> int:
            for k in range(n):
                # BEGIN SOLUTION
                value = k
                # END SOLUTION
                print(value)
            return 0
    '''), "solutions/demo.py", warnings=warnings)
    assert warnings and warnings[0].startswith("solutions/demo.py:4:") and "value" in warnings[0]
    assert "# YOUR CODE HERE: set value" in text


def test_generation_error_leaves_the_old_output_in_place(tmp_path: Path):
    solutions, out = tmp_path / "solutions", tmp_path / "exercises"
    solutions.mkdir()
    out.mkdir()
    (out / "old.py").write_text("x = 1\n")
    (solutions / "bad.py").write_text("def f() -> int:\n    # BEGIN SOLUTION\n    return 1\n")
    with pytest.raises(ExerciseError):
        generate(solutions, out)
    assert (out / "old.py").read_text() == "x = 1\n"


def test_committed_exercises_are_exactly_what_the_generator_writes():
    differences = check_up_to_date(SOLUTIONS_DIR, EXERCISES_DIR)
    assert differences == [], ("exercises/ is out of date; run `kickoff exercises` and commit: "
                               + "; ".join(differences))


def test_every_generated_file_says_it_is_generated():
    for path in EXERCISES_DIR.rglob("*"):
        if path.is_file() and "__pycache__" not in path.parts:
            first = path.read_text(encoding="utf-8").splitlines()[0]
            assert first in GENERATED_HEADERS, path


def test_generated_kicking_and_safety_stubs_import_and_return_harmless_values():
    kicking = importlib.import_module("exercises.kicking")
    safety = importlib.import_module("exercises.safety")
    assert kicking.eq15_residual(0.3, 0.5, 2.0) == 0.0
    solution = kicking.solve_reflective_kick(0.5, 2.0)
    assert solution.converged is False and math.isfinite(solution.theta_rad)
    assert kicking.reflect_ball((-1.0, 0.0), 0.0) is None
    assert safety.value_of_safety((0, 0), (1, 0), [(0.5, 0.1)]) == 0.0
    choice = safety.best_course((0, 0), [(1, 0), (0, 1)], [])
    assert choice.index == 0
