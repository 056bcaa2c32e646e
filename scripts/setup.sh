#!/usr/bin/env bash
# Creates .venv (if missing) and installs releq_gym with every extra.
# torch is installed first, pinned to the CPU build 2.13.0: any unpinned torch
# requirement would otherwise pull a multi-GB CUDA build on CPU-only machines.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
if ! python -c "import torch" 2>/dev/null; then
  python -m pip install --quiet "torch==2.13.0"
fi
python -m pip install --quiet -e ".[all]"
python -c "import releq_gym, torch; print('releq_gym', releq_gym.__version__, '| torch', torch.__version__)"
