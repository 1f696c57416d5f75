# Kickoff, your copy of the course: `make demo` plays, `make test` runs your tests, `make check`
# runs every exercise's public checks. Each creates .venv on first use and reuses it after.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DURATION ?= 60

.PHONY: demo test check clean

$(STAMP): pyproject.toml setup.py
	@PYTHON='$(PYTHON)' bash tools/system-packages.sh demo
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	rm -f firmware/_kfw.*.so
	$(PY) -m pip install --quiet -e '.[student]'
	touch $(STAMP)

# Your team (exercises/) against the baseline: a match of DURATION simulated seconds.
demo: $(STAMP)
	$(VENV)/bin/kickoff match --blue exercises --yellow baseline --duration $(DURATION) --out match-out

# Your tests: tests/ (an example to copy, and a check that the course still plays).
test: $(STAMP)
	$(PY) -m pytest -q tests

# Every exercise's public checks on your files in exercises/ (or: kickoff check turn).
check: $(STAMP)
	$(VENV)/bin/kickoff check

clean:
	rm -rf $(VENV) build *.egg-info match-out check-pictures
