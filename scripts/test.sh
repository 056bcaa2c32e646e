#!/usr/bin/env bash
# The test command: sets up .venv (CPU torch first) and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
export MPLBACKEND=Agg SDL_VIDEODRIVER=dummy
python -m pytest -q -n 2 "$@"
