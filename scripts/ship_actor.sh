#!/usr/bin/env bash
# Copy a finished training run's actor into the package and evaluate it into its metadata.
# Usage: scripts/ship_actor.sh <variant> [run_dir]   e.g. scripts/ship_actor.sh php_row
set -euo pipefail
cd "$(dirname "$0")/.."
variant="$1"
run="${2:-runs/${variant}__seed1}"
cp "$run/actor.pt" "bvr_nodes/models/${variant}.pt"
cp "$run/actor.json" "bvr_nodes/models/${variant}.json"
mkdir -p docs/training
cp "$run/progress.csv" "docs/training/${variant}_progress.csv"
.venv/bin/bvr-eval-actor "bvr_nodes/models/${variant}.pt" --out docs/eval --write-metadata
