#!/usr/bin/env bash
# The system packages Kickoff needs, in one place for the Makefile and CI (Debian names).
#
#   tools/system-packages.sh [test|demo]     (default: test)
#
# demo: what building .venv needs (`make demo`): a C compiler for the firmware's Python binding
#       and, for Debian's own Python, its venv module and headers.
# test: that, plus what `make test` needs (the list below).
#
# Everything present: exits 0 and says nothing. Something missing, as root: installs it with
# apt-get (again and again harmless). Missing otherwise: says what and the command to run, exits 1.
# $PYTHON is the interpreter that makes .venv (the Makefile passes its own; default python3).
set -euo pipefail

purpose=${1:-test}
case "$purpose" in
  test|demo) ;;
  *) echo "usage: $0 [test|demo]" >&2; exit 2 ;;
esac
python=${PYTHON:-python3}

have() { command -v "$1" >/dev/null 2>&1; }

missing=()   # Debian packages, each once
reasons=()   # why, one line each
need() {     # need PACKAGE WHY
  local package
  for package in "${missing[@]}"; do
    [ "$package" = "$1" ] && return 0
  done
  missing+=("$1")
  reasons+=("  $1: $2")
}

newlib_present() {
  [ -e /usr/lib/arm-none-eabi/newlib ] && return 0
  # Elsewhere than Debian: the cross compiler says where its C library is, if it has one.
  have arm-none-eabi-gcc || return 1
  local libc
  libc=$(arm-none-eabi-gcc -print-file-name=libc.a 2>/dev/null) || return 1
  [ "${libc#/}" != "$libc" ] && [ -e "$libc" ]
}

chromium_present() {  # as the GUI tests find it (KICKOFF_CHROMIUM, then PATH)
  if [ -n "${KICKOFF_CHROMIUM:-}" ]; then
    [ -x "$KICKOFF_CHROMIUM" ] || have "$KICKOFF_CHROMIUM"
    return
  fi
  have chromium || have chromium-browser || have google-chrome || have chrome
}

check() {
  missing=()
  reasons=()
  have gcc || need gcc "compiles the firmware's Python binding and its C tests"
  have make || need make "runs the Makefiles"
  if ! have "$python"; then
    if [ "$python" = python3 ]; then
      need python3 "Python 3.11, for everything"
      need python3-venv "python3 -m venv (.venv)"
      need python3-dev "Python.h, for the firmware's Python binding"
    fi
  else
    # Debian's own Python leaves out ensurepip (python3-venv) and its headers (python3-dev).
    case "$(readlink -f "$(command -v "$python")")" in
      /usr/bin/*)
        "$python" -c "import ensurepip" >/dev/null 2>&1 ||
          need python3-venv "python3 -m venv (.venv)"
        "$python" -c "import os, sys, sysconfig
sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()['include'], 'Python.h')))" ||
          need python3-dev "Python.h, for the firmware's Python binding"
        ;;
    esac
  fi
  [ "$purpose" = test ] || return 0
  # The Cortex-M4F cross compiler and its C library: `make -C firmware test` builds the image.
  have arm-none-eabi-gcc || need gcc-arm-none-eabi "arm-none-eabi-gcc, the robot's compiler"
  newlib_present || need libnewlib-arm-none-eabi "newlib, the robot's C library"
  # The grader's sandbox (framework/grading/sandbox.py).
  have bwrap || need bubblewrap "bwrap, the grader's sandbox"
  # The GUI's browser tests drive Debian's Chromium with Playwright (no browser download).
  chromium_present || need chromium "the GUI's browser tests"
  # setpriv and prlimit: the sandbox as root, and the tests of --nice/--rt-priority/--lock-memory.
  { have setpriv && have prlimit; } || need util-linux "setpriv and prlimit"
}

check
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  {
    echo "Kickoff needs these system packages (make $purpose), which are missing:"
    printf '%s\n' "${reasons[@]}"
    if have apt-get; then
      echo "Install them with:"
      echo "  sudo apt-get install -y ${missing[*]}"
    else
      echo "Install them with your system's package manager (the names above are Debian's)."
    fi
  } >&2
  exit 1
fi

if ! have apt-get; then
  { echo "Kickoff needs these system packages (make $purpose), which are missing:"
    printf '%s\n' "${reasons[@]}"
    echo "There is no apt-get here: install them with your system's package manager."; } >&2
  exit 1
fi
echo "Installing the missing system packages: ${missing[*]}" >&2
log=$(mktemp)
trap 'rm -f "$log"' EXIT
if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"; } \
     >"$log" 2>&1; then
  cat "$log" >&2
  echo "apt-get failed (above)." >&2
  exit 1
fi
check
if [ ${#missing[@]} -gt 0 ]; then
  { echo "Still missing after apt-get install:"; printf '%s\n' "${reasons[@]}"; } >&2
  exit 1
fi
