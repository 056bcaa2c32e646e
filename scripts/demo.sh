#!/usr/bin/env bash
# The main job: sets up .venv (CPU torch first), then
#  1. the scripted speed_control agent (Proposition 11) on both environments, with task metrics;
#  2. a small benchmark (zero, random, scripted, a short PPO) through the same evaluation loop,
#     written to runs/demo/benchmark.md (the standard benchmark is a separate, longer command).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
export MPLBACKEND=Agg
for env_id in ReleqPlanarBody-v0 ReleqSatellite-v0; do
  releq evaluate --agent scripted --env "$env_id" --episodes 3 --seed 0
done
releq benchmark --config experiments/configs/smoke.yaml --out runs/demo
echo
cat runs/demo/benchmark.md
