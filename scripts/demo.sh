#!/usr/bin/env bash
# The main job: sets up .venv (CPU torch first), then
#  1. the scripted speed_control agent (Proposition 11) on every releq environment, with task metrics;
#  2. the packaged smoke benchmark (zero, random, scripted, a short PPO) through the same evaluation loop,
#     written to runs/demo/benchmark.md (the standard benchmark is a separate, longer command).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
export MPLBACKEND=Agg
for env_id in $(python -c "import releq_gym; print(' '.join(releq_gym.env_ids()))"); do
  releq evaluate --agent scripted --env "$env_id" --episodes 3 --seed 0
done
releq benchmark --config smoke --out runs/demo
echo
cat runs/demo/benchmark.md
