#!/usr/bin/env bash
# The project's two commands (see README.md):
#   ./dev.sh demo   set up .venv, build the FMUs, run the default scenario (results + plots in results/)
#   ./dev.sh test   set up .venv, lint, build the C fixtures, run the whole test suite (every scenario too)
#   ./dev.sh lock   re-resolve requirements/lock.txt (the tested versions) from pyproject.toml's ranges
set -euo pipefail
cd "$(dirname "$0")"

python_for_venv() {
  for candidate in "${PYTHON:-}" python3.11 python3 python; do
    [ -n "$candidate" ] || continue
    if command -v "$candidate" >/dev/null 2>&1 &&
       "$candidate" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' 2>/dev/null; then
      echo "$candidate"; return 0
    fi
  done
  echo "error: Python 3.11 or newer is needed (set PYTHON=/path/to/python3.11)" >&2
  return 1
}

# .venv holds exactly the tested set, requirements/lock.txt. The stamp records a hash of the lock, of
# pyproject.toml and of the Python version: when any changes, .venv is rebuilt from scratch (so nothing
# left from an older set survives).
install_stamp() {
  cat requirements/lock.txt pyproject.toml | "$1" -c \
    'import hashlib, sys, platform; print(hashlib.sha256(sys.stdin.buffer.read()).hexdigest(), platform.python_version())'
}

setup() {
  py=$(python_for_venv)
  stamp=.venv/.biouuv-installed
  want=$(install_stamp "$py")
  if [ -x .venv/bin/python ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    return 0
  fi
  if [ -e .venv ]; then
    echo "requirements/lock.txt, pyproject.toml or the Python version changed: rebuilding .venv"
    rm -rf .venv
  fi
  echo "creating .venv with $py and the tested versions of requirements/lock.txt"
  "$py" -m venv .venv
  .venv/bin/python -m pip install -q -c requirements/lock.txt pip setuptools
  .venv/bin/python -m pip install -q -c requirements/lock.txt --no-build-isolation -e '.[test]'
  .venv/bin/python tools/lock.py --check
  echo "$want" > "$stamp"
}

case "${1:-}" in
  demo)
    setup
    .venv/bin/biouuv build
    .venv/bin/biouuv run "${2:-scenarios/vcuuv_tracking.yaml}"
    ;;
  test)
    setup
    .venv/bin/ruff check .
    .venv/bin/ruff format --check .
    .venv/bin/python tools/build_c_fmus.py --out build/fixtures >/dev/null
    # one pytest-xdist worker per core (BIOUUV_TEST_WORKERS=0 runs in this process)
    .venv/bin/python -m pytest -q -n "${BIOUUV_TEST_WORKERS:-auto}" "${@:2}"
    ;;
  lock)
    "$(python_for_venv)" tools/lock.py --refresh
    echo "now run ./dev.sh test (it rebuilds .venv from the new lock) and commit requirements/lock.txt if it passes"
    ;;
  *)
    echo "usage: ./dev.sh demo [SCENARIO] | test [PYTEST ARGS] | lock" >&2
    exit 2
    ;;
esac
