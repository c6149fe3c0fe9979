#!/usr/bin/env bash
# Sets up .venv (Python >= 3.12; every dependency at its pinned version from
# requirements.lock, compiled from pyproject.toml; the project itself in
# editable mode) and runs the main job or the test suite.
#   bash tools/bootstrap.sh main   # plan + validate the default grasp scenario
#   bash tools/bootstrap.sh test   # ruff check, ruff format --check, pytest
set -euo pipefail
cd "$(dirname "$0")/.."
what="${1:-main}"
shift || true

is_py312() { "$@" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 12) else 1)' 2>/dev/null; }

find_python() {
  local c
  if [ -n "${PYTHON:-}" ] && is_py312 "$PYTHON"; then echo "$PYTHON"; return; fi
  for c in python3.13 python3.12 python3 python; do
    if command -v "$c" >/dev/null 2>&1 && is_py312 "$c"; then command -v "$c"; return; fi
  done
  # pyenv installs that are not the active version (a bare python3.12 shim fails then).
  local root="${PYENV_ROOT:-$HOME/.pyenv}"
  for c in "$root"/versions/3.1[2-9]*/bin/python3 /usr/local/bin/python3.1[2-9] /usr/bin/python3.1[2-9]; do
    if [ -x "$c" ] && is_py312 "$c"; then echo "$c"; return; fi
  done
  return 1
}

if [ ! -x .venv/bin/python ] || ! is_py312 .venv/bin/python; then
  if ! py="$(find_python)"; then
    echo "error: drake_vmc needs Python >= 3.12 (Drake >= 1.58 ships wheels for 3.12+ only)." >&2
    echo "Install one, e.g. 'pyenv install 3.12' or 'apt-get install python3.12 python3.12-venv'," >&2
    echo "or point PYTHON=/path/to/python3.12 at it, then run this command again." >&2
    exit 1
  fi
  echo "Creating .venv with $("$py" --version) ($py)"
  rm -rf .venv
  "$py" -m venv .venv
fi

stamp=.venv/.drake_vmc_installed
want="$(cat pyproject.toml requirements.lock | sha256sum | cut -c1-16)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  # The locked versions of everything, then the project without resolving
  # its dependencies again.
  .venv/bin/python -m pip install --quiet -r requirements.lock
  .venv/bin/python -m pip install --quiet --no-deps -e .
  echo "$want" > "$stamp"
fi

case "$what" in
  main)
    mkdir -p out
    exec .venv/bin/drake-vmc grasp --scenario drake_vmc/scenarios/default.yaml \
      --html out/main_grasp.html "$@"
    ;;
  test)
    .venv/bin/ruff check .
    .venv/bin/ruff format --check .
    exec .venv/bin/python -m pytest "$@"
    ;;
  *)
    echo "usage: bash tools/bootstrap.sh {main|test} [args...]" >&2
    exit 2
    ;;
esac
