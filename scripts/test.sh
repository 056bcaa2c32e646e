#!/usr/bin/env bash
# The test command: sets up .venv (CPU torch first), then lint, format check, type check, and the
# whole test suite (the bad-input battery in tests/bad_input/ included).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
export MPLBACKEND=Agg SDL_VIDEODRIVER=dummy
echo "== ruff check"; ruff check .
echo "== ruff format --check"; ruff format --check .
echo "== mypy"; mypy
echo "== pytest"
python -m pytest -q -n 2 "$@"
