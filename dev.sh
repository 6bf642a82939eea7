#!/usr/bin/env bash
# The project's two commands (see README.md):
#   ./dev.sh demo   set up .venv, build the FMUs, run the default scenario (results + plots in results/)
#   ./dev.sh test   set up .venv, lint, build the C fixtures, run the whole test suite (every scenario too)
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

setup() {
  if [ ! -x .venv/bin/python ]; then
    py=$(python_for_venv)
    echo "creating .venv with $py"
    "$py" -m venv .venv
  fi
  # reinstall only when the project's metadata changed
  stamp=.venv/.biouuv-installed
  if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    .venv/bin/python -m pip install -q --upgrade pip
    .venv/bin/python -m pip install -q -e '.[test]'
    touch "$stamp"
  fi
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
    .venv/bin/python -m pytest -q "${@:2}"
    ;;
  *)
    echo "usage: ./dev.sh demo [SCENARIO] | test [PYTEST ARGS]" >&2
    exit 2
    ;;
esac
