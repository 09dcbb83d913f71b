#!/usr/bin/env bash
# Create (or reuse) .venv and install bvr_nodes with its pinned dependencies.
# Usage: scripts/setup_venv.sh [requirements file]   (default requirements.txt)
set -euo pipefail
cd "$(dirname "$0")/.."
req="${1:-requirements.txt}"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
  .venv/bin/pip install -q --upgrade pip
fi
# Install only when the pins changed since the last install (a stamp keeps reruns fast).
stamp=".venv/.bvr_installed_$(cat requirements*.txt setup.py | sha1sum | cut -c1-12)_$(basename "$req")"
if [ ! -f "$stamp" ]; then
  .venv/bin/pip install -q -r "$req"
  .venv/bin/pip install -q --no-deps -e .
  touch "$stamp"
fi
