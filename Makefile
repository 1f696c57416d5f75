# Kickoff — two commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test system system-demo proto bench clean

# The install also compiles the C firmware's Python binding (setup.py, firmware/build_ffi.py).
FIRMWARE_SOURCES := setup.py firmware/build_ffi.py $(wildcard firmware/include/*.h firmware/src/*.c firmware/sim/*.[ch])

# The system packages (tools/system-packages.sh: installs them as root, else says what to run).
# Building .venv needs a C compiler (and Debian's Python its venv module and headers); the tests
# need more: the ARM cross compiler, bubblewrap, Chromium, setpriv and prlimit.
system-demo:
	@PYTHON='$(PYTHON)' bash tools/system-packages.sh demo

system: system-demo
	@PYTHON='$(PYTHON)' bash tools/system-packages.sh test

$(STAMP): pyproject.toml $(FIRMWARE_SOURCES) | system-demo
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	rm -f firmware/_kfw.*.so
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The main job: the reference team against the baseline, a 60 s match through the whole stack.
demo: $(STAMP)
	$(VENV)/bin/kickoff match --blue solutions --yellow baseline --duration 60 --out match-out

test: system $(STAMP)
	$(MAKE) -C firmware test
	$(MAKE) lint
	$(PY) -m pytest -q

# The linters, configured in pyproject.toml: ruff, mypy (strict on framework.student's modules)
# and the import contracts (tests/test_lint.py and tests/test_layers.py hold them under pytest).
.PHONY: lint
lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m mypy
	$(VENV)/bin/lint-imports

# Regenerate the protobuf Python modules from framework/protocol/proto/*.proto.
proto: $(STAMP)
	$(PY) -m framework.protocol.proto.generate

bench: $(STAMP)
	$(VENV)/bin/kickoff bench server

clean:
	rm -rf $(VENV) build *.egg-info
